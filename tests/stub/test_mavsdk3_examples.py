"""The MAVSDK-Python 3.x (gRPC) example flows against the stub, each outcome checked against the
vehicle's true state.

Most user code is written against `mavsdk<4`, which cannot share an environment with the pinned
mavsdk 4: the flows (`mavsdk3/flows.py`, our own programs making the examples' calls) run in a
subprocess of the interpreter named by SWARMCTL_MAVSDK3_PYTHON (CI makes one from
requirements/mavsdk3.txt); without it, or when that interpreter has no mavsdk 3, they are skipped.

All of them run at once (`mavsdk3_runner.py`): one subprocess, one fleet, one vehicle and one
mavsdk_server per flow. The flows mostly wait, so together they take about as long as the longest
(the mission), not their sum. One test, not one per flow: under pytest-xdist a module-scoped run
would be repeated on every worker that drew one of its tests. Every flow's checks still run, and
the failure names each flow that failed and why.
"""

from __future__ import annotations

import math
import os
import subprocess
import traceback
from collections.abc import Callable

import pytest

from sitl_stub.services import px4_version
from sitl_stub.vehicle.param_table import PX4_PARAMS
from sitl_stub.wire.modes import LandedState
from tests.stub.mavsdk3_runner import FlowRun, Sample, distance_m, run_flows
from tests.stub.mavsdk_helpers import distance_m as geo_distance_m
from tests.stub.mavsdk_helpers import offset_deg

ENV_VAR = "SWARMCTL_MAVSDK3_PYTHON"
FLOW_TIMEOUT_S = 120.0
SPEED_FACTOR = 5.0


def mavsdk3_python() -> str | None:
    """The interpreter with mavsdk 3.x, or None (with the reason printed by the skip)."""
    python = os.environ.get(ENV_VAR)
    if not python:
        return None
    probe = subprocess.run(
        [python, "-c", "import importlib.metadata as m; print(m.version('mavsdk'))"],
        capture_output=True, text=True, timeout=30, check=False,
    )
    version = probe.stdout.strip()
    return python if probe.returncode == 0 and version.split(".")[0] == "3" else None


PYTHON = mavsdk3_python()
pytestmark = [
    pytest.mark.slow,
    # 18 mavsdk_servers and their flows start at once: beside three other xdist workers on two
    # cores that burst both bent its own orbit (a radius 0.51 m off, over its 0.5 m check) and
    # stalled a neighbour's controller bench (dispatch medians of 1.2-2.2 s) in one CI run, after
    # two clean ones; run alone it passed every time it was tried (six runs)
    pytest.mark.serial,
    pytest.mark.skipif(
        PYTHON is None,
        reason=f"{ENV_VAR} unset or its interpreter lacks mavsdk 3.x (python3 -m venv V && "
        f"V/bin/pip install -r requirements/mavsdk3.txt && export {ENV_VAR}=V/bin/python)",
    ),
]


def check_takeoff_and_land(run: FlowRun) -> None:
    top_m = max(s.truth.relative_alt_m for s in run.trace)
    assert abs(top_m - 2.5) < 0.3  # MIS_TAKEOFF_ALT
    assert abs(run.step("hovering")["relative_altitude_m"] - 2.5) < 0.3
    end = run.end.truth
    assert not end.armed and end.landed_state is LandedState.ON_GROUND and end.relative_alt_m < 0.05


def check_goto(run: FlowRun) -> None:
    lat_deg, lon_deg, alt_amsl_m = run.step("arrived")["target"]
    end = run.end.truth
    assert abs(end.lat_deg - lat_deg) < 1e-5 and abs(end.lon_deg - lon_deg) < 1e-5
    assert abs(end.alt_amsl_m - alt_amsl_m) < 0.5 and end.armed


def check_mission(run: FlowRun) -> None:
    for lat_deg, lon_deg in run.step("uploaded")["points"]:
        closest_m = min(geo_distance_m(s.truth.lat_deg, s.truth.lon_deg, lat_deg, lon_deg) for s in run.trace)
        assert closest_m < 3.0  # NAV_ACC_RAD 2 m, sampled at 50 ms of wall time
    assert max(s.truth.relative_alt_m for s in run.trace) > 9.0
    assert run.step("progress")["current"] == 3
    end = run.end.truth
    assert end.mode.name == "RTL" and end.landed_state is LandedState.ON_GROUND
    assert geo_distance_m(end.lat_deg, end.lon_deg, end.home_lat_deg, end.home_lon_deg) < 1.0


def check_offboard_position_ned(run: FlowRun) -> None:
    # the last setpoint, 5 m north and 10 m east of the vehicle's own origin at 5 m up (x_m is east, y_m north)
    reached = [s.truth for s in run.trace
               if math.hypot(s.truth.y_m - 5.0, s.truth.x_m - 10.0) < 0.3 and abs(s.truth.relative_alt_m - 5.0) < 0.3]
    assert reached and abs(reached[-1].yaw_deg - 90.0) < 5.0
    assert run.step("stopped")["mode"] == "HOLD" and run.end.truth.mode.name == "HOLD"


def check_telemetry(run: FlowRun) -> None:
    seen, truth = run.step("telemetry"), run.end.truth
    assert abs(seen["latitude_deg"] - truth.lat_deg) < 1e-6 and abs(seen["longitude_deg"] - truth.lon_deg) < 1e-6
    assert abs(seen["absolute_altitude_m"] - truth.alt_amsl_m) < 0.1
    assert abs(seen["battery_remaining_percent"] - truth.battery_percent) < 1.0
    assert seen["in_air"] is False and seen["num_satellites"] > 0 and seen["fix_type"] == "FIX_3D"


def check_param_read(run: FlowRun) -> None:
    assert run.step("all")["names"] == sorted(p.name for p in PX4_PARAMS)
    one = run.step("one")
    assert one["SYS_AUTOSTART"] == 4001 and one["MPC_XY_VEL_MAX"] == pytest.approx(12.0)


def turn_deg(headings_deg: list[float]) -> float:
    """The heading turned through, summed over the samples, either way."""
    return abs(sum((b - a + 180.0) % 360.0 - 180.0 for a, b in zip(headings_deg, headings_deg[1:], strict=False)))


def landed_disarmed(sample: Sample) -> bool:
    t = sample.truth
    return not t.armed and t.landed_state is LandedState.ON_GROUND and not t.crashed


def check_offboard_velocity_body(run: FlowRun) -> None:
    # 2 m/s forward turning 45 deg/s: a circle of 2.5 m radius, back near its start after one turn
    start, window = run.at("circling").truth, run.between("circling", "stopped")
    assert all(s.truth.mode.name == "OFFBOARD" for s in window)
    farthest_m = max(distance_m(s.truth, start) for s in window)
    assert 3.5 < farthest_m < 6.5, farthest_m  # about the diameter, not a straight 16 m line
    assert distance_m(run.at("stopped").truth, start) < 2.5
    assert turn_deg([s.truth.yaw_deg for s in window]) > 300.0
    assert landed_disarmed(run.end)


def check_manual_control(run: FlowRun) -> None:
    # no input yet: MAVSDK 3 refuses on its own (INPUT_NOT_SET), before PX4 would
    assert run.step("no_sticks")["result"] == "INPUT_NOT_SET"
    assert run.at("no_sticks").truth.mode.name == "HOLD"
    posctl, climbed, moved = (run.at(step).truth for step in ("posctl", "climbed", "moved"))
    assert climbed.relative_alt_m > posctl.relative_alt_m + 2.5 and distance_m(climbed, posctl) < 1.0
    assert moved.y_m - climbed.y_m > 9.0 and abs(moved.x_m - climbed.x_m) < 1.0  # forward: north
    assert abs(moved.relative_alt_m - climbed.relative_alt_m) < 0.5
    assert all(s.truth.mode.name == "POSCTL" for s in run.between("posctl", "moved"))
    assert run.at("sticks_lost").truth.mode.name == "RTL"  # NAV_RCL_ACT 2


def check_offboard_attitude(run: FlowRun) -> None:
    level, rolled = run.at("level").truth, run.at("rolled").truth
    assert level.x_m - rolled.x_m > 4.5 and abs(rolled.y_m - level.y_m) < 0.5  # rolled left: west
    assert abs(rolled.relative_alt_m - level.relative_alt_m) < 1.0
    assert all(s.truth.mode.name == "OFFBOARD" for s in run.between("level", "rolled"))
    assert landed_disarmed(run.end)


def check_do_orbit(run: FlowRun) -> None:
    on_circle = run.step("on_circle")
    lat_deg, lon_deg = on_circle["centre"]
    window = run.between("on_circle", "orbited")
    radii_m = [geo_distance_m(s.truth.lat_deg, s.truth.lon_deg, lat_deg, lon_deg) for s in window]
    assert max(abs(r - on_circle["radius_m"]) for r in radii_m) < 0.5, radii_m
    assert all(s.truth.mode.name == "ORBIT" for s in window)
    bearings_deg = [math.degrees(math.atan2(s.truth.lon_deg - lon_deg,
                                            (s.truth.lat_deg - lat_deg) / math.cos(math.radians(lat_deg))))
                    for s in window]
    assert turn_deg(bearings_deg) > 300.0


def check_failure_injection(run: FlowRun) -> None:
    flying = run.before("flying")
    assert flying.gps_ok and flying.truth.relative_alt_m > 4.5
    assert not any(s.gps_ok for s in run.between("gps_off", "landed")[1:])
    assert run.at("landed").truth.mode.name == "LAND" and landed_disarmed(run.at("landed"))
    assert run.step("gyro_off")["result"] == "UNSUPPORTED"  # a failure the stub does not model
    # GPS back (FailureType.OK), up again, then the motors off: it falls in HOLD, no landing
    again = run.before("flying_again")
    assert again.gps_ok and again.truth.armed and again.truth.relative_alt_m > 4.5
    falling = run.between("motors_off", "fell")
    assert all(s.truth.mode.name == "HOLD" for s in falling) and falling[-1].truth.relative_alt_m < 0.05
    assert landed_disarmed(run.at("fell"))  # disarmed by the land detector, still talking


def check_follow_me(run: FlowRun) -> None:
    behind = [line for line in run.said if line["step"] == "behind"]
    assert len(behind) == 3
    for line in behind:
        t = [s.truth for s in run.trace if s.t_s < line["t_s"]][-1]  # held there before the next step
        lat_deg, lon_deg = line["target"]
        follow_lat_deg, follow_lon_deg = offset_deg(lat_deg, lon_deg, -5.0, 0.0)  # 5 m behind, walking north
        assert geo_distance_m(t.lat_deg, t.lon_deg, follow_lat_deg, follow_lon_deg) < 1.0
        assert abs(t.relative_alt_m - 8.0) < 0.5 and abs(t.yaw_deg) < 10.0  # nose to the target
        assert t.mode.name == "FOLLOW_TARGET"
    assert run.end.params["FLW_TGT_DST"] == 5.0 and run.end.params["FLW_TGT_HT"] == 8.0


def check_calibration(run: FlowRun) -> None:
    for sensor in ("gyro", "level", "accel"):
        said = run.step(sensor)
        assert said["result"] == "SUCCESS" and said["max_progress"] >= 0.9, said
    assert {"gyro", "level", "accel"} <= {s.calibration for s in run.trace}  # each one ran on the vehicle
    assert run.end.calibration is None and not any(s.truth.armed for s in run.trace)


def check_geofence(run: FlowRun) -> None:
    said = run.step("uploaded")
    fence = run.end.fence
    assert [(command, p1) for command, p1, _, _ in fence] == [(5001, 4.0)] * 4 + [(5004, 0.0)], fence
    points = [(round(lat * 1e7), round(lon * 1e7)) for lat, lon in [*said["corners"], said["circle"][:2]]]
    assert all(abs(x - lat) <= 1 and abs(y - lon) <= 1 for (_, _, x, y), (lat, lon) in zip(fence, points, strict=True))


def check_logfile_download(run: FlowRun) -> None:
    said = run.step("entries")
    assert said["result"] in ("NO_LOGFILES", "SUCCESS") and said["count"] == 0, said
    assert said["took_s"] < 3.0  # an answer, not MAVSDK's timeout
    assert not any(s.truth.armed for s in run.trace)


def check_shell(run: FlowRun) -> None:
    ver = run.step("ver all")["reply"]
    assert px4_version.RELEASE_GIT_HASH in ver and f"MAV_SYS_ID: {run.sysid}" in ver
    shown = run.step("param show MIS_TAKEOFF_ALT")["reply"]
    assert "MIS_TAKEOFF_ALT [" in shown and f": {run.end.params['MIS_TAKEOFF_ALT']:.4f}" in shown, shown


def check_params(run: FlowRun) -> None:
    read = run.step("read")
    assert (read["EKF2_GPS_CTRL"], read["SDLOG_MODE"], read["FLW_TGT_HT"]) == (7, 1, 8.0)  # SITL's values
    said_set, end = run.step("set"), run.end.params
    assert (said_set["SDLOG_MODE"], said_set["MPC_XY_CRUISE"]) == (2, 7.5), said_set
    assert (end["SDLOG_MODE"], end["MPC_XY_CRUISE"]) == (2, 7.5), end
    for name in ("unknown_get", "unknown_set"):
        said = run.step(name)
        assert said["result"] == "DOES_NOT_EXIST" and said["took_s"] < 1.0, said  # PARAM_ERROR, not a timeout
    assert not run.end.has_unknown_param


def check_set_home(run: FlowRun) -> None:
    said = run.step("home")
    lat_deg, lon_deg, alt_amsl_m = said["target"]
    assert said["ack"] == 0  # MAV_RESULT_ACCEPTED
    home = run.end.truth
    assert abs(home.home_lat_deg - lat_deg) < 1e-6 and abs(home.home_lon_deg - lon_deg) < 1e-6
    assert abs(home.home_alt_amsl_m - alt_amsl_m) < 0.05


CHECKS: dict[str, Callable[[FlowRun], None]] = {
    "takeoff_and_land": check_takeoff_and_land,
    "goto": check_goto,
    "mission": check_mission,
    "offboard_position_ned": check_offboard_position_ned,
    "telemetry": check_telemetry,
    "param_read": check_param_read,
    "offboard_velocity_body": check_offboard_velocity_body,
    "manual_control": check_manual_control,
    "offboard_attitude": check_offboard_attitude,
    "do_orbit": check_do_orbit,
    "failure_injection": check_failure_injection,
    "follow_me": check_follow_me,
    "calibration": check_calibration,
    "geofence": check_geofence,
    "logfile_download": check_logfile_download,
    "shell": check_shell,
    "params": check_params,
    "set_home": check_set_home,
}


def test_mavsdk3_example_flows_against_the_true_state() -> None:
    assert PYTHON is not None
    run = run_flows(PYTHON, list(CHECKS), FLOW_TIMEOUT_S, SPEED_FACTOR)
    assert not run.problems, run.problems
    failed: dict[str, str] = {}
    for flow, check in CHECKS.items():
        flow_run = run.runs[flow]
        try:
            assert flow_run.ended["step"] == "done", flow_run.ended.get("traceback", flow_run.ended)
            check(flow_run)
        except AssertionError:
            failed[flow] = traceback.format_exc(limit=-1)
    assert not failed, "\n".join(f"--- {flow}:\n{why}" for flow, why in failed.items()) + run.stderr_tail
