"""SET_POSITION_TARGET_LOCAL_NED's type_mask as PX4's mavlink_receiver.cpp reads it: yaw rate,
body-frame velocity rotated at arrival, and the refusals PX4 says out loud (fake clock)."""

from __future__ import annotations

import math

from sitl_stub.vehicle.offboard import OffboardTarget, decode_setpoint
from sitl_stub.wire.modes import FlightMode, Severity
from sitl_stub.wire.stream_messages import SetPositionTargetLocalNed
from tests.stub.harness import Harness
from tests.stub.test_offboard import set_offboard, stream

NAN = math.nan
# Velocity with a yaw rate, yaw ignored (x, y, z, ax, ay, az, yaw bits): a body-frame "forward and
# turn" setpoint as a MAVSDK-style client sends it.
BODY_RATE_MASK = 1 | 2 | 4 | 64 | 128 | 256 | 1024
YAW_RATE_IGNORED = BODY_RATE_MASK | 2048


def body(forward_m_s: float, right_m_s: float, down_m_s: float, yaw_rate_deg_s: float,
         mask: int = BODY_RATE_MASK, frame: int = 8) -> SetPositionTargetLocalNed:
    return SetPositionTargetLocalNed(0, 1, 1, frame, mask, NAN, NAN, NAN, forward_m_s, right_m_s, down_m_s,
                                     NAN, math.radians(yaw_rate_deg_s))


def test_decode_reads_the_yaw_rate_unless_its_bit_is_set() -> None:
    got = decode_setpoint(body(2.0, 0.0, 0.0, 30.0), heading_rad=math.pi / 2)
    assert isinstance(got, OffboardTarget)
    assert got.yaw_rad is None and got.yaw_rate_rad_s is not None
    assert abs(got.yaw_rate_rad_s - math.radians(30.0)) < 1e-9
    assert got.velocity_m_s is not None
    east, north, up = got.velocity_m_s  # heading east: forward is east
    assert abs(east - 2.0) < 1e-9 and abs(north) < 1e-9 and up == 0.0
    ignored = decode_setpoint(body(2.0, 0.0, 0.0, 30.0, mask=YAW_RATE_IGNORED), heading_rad=0.0)
    assert isinstance(ignored, OffboardTarget) and ignored.yaw_rate_rad_s is None


def test_decode_refuses_what_px4_refuses_with_its_texts() -> None:
    assert decode_setpoint(body(1, 0, 0, 0, frame=7), 0.0) == \
        "SET_POSITION_TARGET_LOCAL_NED coordinate frame 7 unsupported"
    everything_ignored = 0b111_1111_1111
    assert decode_setpoint(body(1, 0, 0, 0, mask=everything_ignored), 0.0) == "SET_POSITION_TARGET_LOCAL_NED invalid"
    force = (1 | 2 | 4 | 8 | 16 | 32 | 512)
    assert decode_setpoint(body(1, 0, 0, 0, mask=force, frame=1), 0.0) == \
        "SET_POSITION_TARGET_LOCAL_NED force not supported"


def test_forward_speed_with_a_yaw_rate_flies_a_circle_back_to_its_start() -> None:
    h = Harness(speed_factor=4.0)
    h.takeoff_to(5.0)
    stream(h, body(0.0, 0.0, 0.0, 0.0), 0.3)
    assert set_offboard(h) == 0
    start = (h.truth.x_m, h.truth.y_m)
    farthest_m = 0.0
    # 2 m/s at 45 deg/s: a circle of 2.5 m radius every 8 simulated s (2 wall s at 4x), 20 Hz stream.
    for _ in range(40):
        stream(h, body(2.0, 0.0, 0.0, 45.0), 0.05)
        farthest_m = max(farthest_m, math.hypot(h.truth.x_m - start[0], h.truth.y_m - start[1]))
    end_m = math.hypot(h.truth.x_m - start[0], h.truth.y_m - start[1])
    assert 4.0 < farthest_m < 6.0  # the diameter, not a straight 16 m line
    assert end_m < 1.5
    assert h.truth.mode == FlightMode.OFFBOARD and abs(h.truth.relative_alt_m - 5.0) < 0.1


def test_yaw_rate_bit_set_flies_straight_and_keeps_the_heading() -> None:
    h = Harness(speed_factor=4.0)
    h.takeoff_to(5.0)
    stream(h, body(0.0, 0.0, 0.0, 0.0, mask=YAW_RATE_IGNORED), 0.3)
    assert set_offboard(h) == 0
    yaw0 = h.truth.yaw_deg
    stream(h, body(2.0, 0.0, 0.0, 45.0, mask=YAW_RATE_IGNORED), 2.0)
    assert abs(h.truth.yaw_deg - yaw0) < 0.1
    assert h.truth.y_m > 12.0  # 8 simulated s north (the nose points north) at up to 2 m/s


def test_an_unsupported_frame_is_said_and_offboard_stays_denied() -> None:
    h = Harness()
    stream(h, body(1.0, 0.0, 0.0, 0.0, frame=9), 0.5)
    assert set_offboard(h) == 2
    said = [s.msg for s in h.sent if getattr(s.msg, "text", "").startswith("SET_POSITION_TARGET_LOCAL_NED")]
    assert said and said[0].severity == Severity.CRITICAL
    assert len(said) == 1  # once a second, not once per setpoint
