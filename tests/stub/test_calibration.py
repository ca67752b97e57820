"""PREFLIGHT_CALIBRATION with PX4's calibration texts (fake clock)."""

from __future__ import annotations

from sitl_stub.wire.modes import MavResult
from tests.stub.harness import Harness

CAL = 241


def cal_texts(h: Harness) -> list[str]:
    return [t for t in h.texts() if t.startswith("[cal]")]


def test_gyro_calibration_reports_started_progress_done() -> None:
    h = Harness()
    assert h.command(CAL, 1, 0, 0, 0, 0, 0, 0) == MavResult.ACCEPTED
    assert h.command(CAL, 0, 0, 0, 0, 2, 0, 0) == MavResult.TEMPORARILY_REJECTED  # one at a time
    h.run(3.0)
    texts = cal_texts(h)
    assert texts[0] == "[cal] calibration started: 2 gyro" and texts[-1] == "[cal] calibration done: gyro"
    progress = [int(t[len("[cal] progress <"):-1]) for t in texts if t.startswith("[cal] progress")]
    assert progress == sorted(progress) and progress[-1] == 100 and len(progress) >= 5


def test_level_then_cancel_and_what_a_point_mass_cannot_do() -> None:
    h = Harness()
    assert h.command(CAL, 0, 0, 0, 0, 2, 0, 0) == MavResult.ACCEPTED
    h.run(0.5)
    assert h.command(CAL, 0, 0, 0, 0, 0, 0, 0) == MavResult.ACCEPTED
    h.run(3.0)
    texts = cal_texts(h)
    assert texts[0] == "[cal] calibration started: 2 level" and texts[-1] == "[cal] calibration cancelled"
    assert h.command(CAL, 0, 0, 0, 0, 0, 0, 1) == MavResult.UNSUPPORTED  # ESC: a point mass has none
    h.arm()
    assert h.command(CAL, 1, 0, 0, 0, 0, 0, 0) == MavResult.DENIED


def test_accelerometer_walks_the_six_sides_in_px4s_order() -> None:
    h = Harness()
    assert h.command(CAL, 0, 0, 0, 0, 1, 0, 0) == MavResult.ACCEPTED
    h.run(4.0)
    texts = cal_texts(h)
    assert texts[0] == "[cal] calibration started: 2 accel" and texts[-1] == "[cal] calibration done: accel"
    assert texts[1] == "[cal] pending: back front left right up down"
    assert "[cal] pending: up down" in texts
    detected = [t.split()[1] for t in texts if t.endswith("orientation detected")]
    assert detected == [side for side in ("back", "front", "left", "right", "up", "down") for _ in range(2)]
    progress = [int(t[len("[cal] progress <"):-1]) for t in texts if t.startswith("[cal] progress")]
    assert progress == [16, 33, 50, 66, 83, 100]
    assert h.vehicle.commander.calibration is None


def test_magnetometer_cancelled_between_sides() -> None:
    h = Harness()
    assert h.command(CAL, 0, 1, 0, 0, 0, 0, 0) == MavResult.ACCEPTED
    h.run(1.0)
    assert h.command(CAL, 0, 0, 0, 0, 0, 0, 0) == MavResult.ACCEPTED
    h.run(2.0)
    texts = cal_texts(h)
    assert texts[0] == "[cal] calibration started: 2 mag" and texts[-1] == "[cal] calibration cancelled"
    assert not any(t.startswith("[cal] calibration done") for t in texts)


def test_quick_accelerometer_calibration_is_accepted_and_silent_as_px4s() -> None:
    h = Harness()
    before = len(h.texts())
    assert h.command(CAL, 0, 0, 0, 0, 4, 0, 0) == MavResult.ACCEPTED
    h.run(1.0)
    assert cal_texts(h) == [] and len(h.texts()) == before  # do_accel_calibration_quick says nothing
    assert [h.vehicle.params[f"CAL_ACC0_{a}OFF"] for a in "XYZ"] == [0.0, 0.0, 0.0]
    h.arm()
    assert h.truth.armed  # nothing left running
