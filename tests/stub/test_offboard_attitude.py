"""SET_ATTITUDE_TARGET offboard: decoded as PX4 reads the type_mask, flown by a simple thrust and
tilt model (fake clock)."""

from __future__ import annotations

import math

import pytest

from sitl_stub.vehicle.offboard import OffboardTarget, decode_attitude
from sitl_stub.vehicle.physics import GRAVITY_M_S2, thrust_acceleration
from sitl_stub.wire.modes import FlightMode
from sitl_stub.wire.stream_messages import SetAttitudeTarget
from tests.stub.harness import Harness
from tests.stub.test_offboard import set_offboard, stream

RATES_IGNORED = 1 | 2 | 4


def attitude(roll_deg: float, pitch_deg: float, yaw_deg: float, thrust: float, mask: int = RATES_IGNORED,
             ) -> SetAttitudeTarget:
    r, p, y = (math.radians(v) / 2 for v in (roll_deg, pitch_deg, yaw_deg))
    q = (math.cos(r) * math.cos(p) * math.cos(y) + math.sin(r) * math.sin(p) * math.sin(y),
         math.sin(r) * math.cos(p) * math.cos(y) - math.cos(r) * math.sin(p) * math.sin(y),
         math.cos(r) * math.sin(p) * math.cos(y) + math.sin(r) * math.cos(p) * math.sin(y),
         math.cos(r) * math.cos(p) * math.sin(y) - math.sin(r) * math.sin(p) * math.cos(y))
    return SetAttitudeTarget(1, 1, mask, q, (0.0, 0.0, 0.0), thrust)


def test_decode_reads_the_quaternion_and_the_throttle_bit() -> None:
    got = decode_attitude(attitude(10, -5, 90, 0.7))
    assert isinstance(got, OffboardTarget) and got.attitude is not None
    assert [round(math.degrees(a), 6) for a in got.attitude[:3]] == [10.0, -5.0, 90.0] and got.attitude[3] == 0.7
    no_thrust = decode_attitude(attitude(0, 0, 0, 0.7, mask=RATES_IGNORED | 64))
    assert isinstance(no_thrust, OffboardTarget) and no_thrust.attitude is not None and no_thrust.attitude[3] == 0.0
    assert decode_attitude(attitude(0, 0, 0, 0.5, mask=128)) == "sitl_stub: body-rate setpoints not emulated"


def test_thrust_model_hover_tilt_and_direction() -> None:
    assert thrust_acceleration(0, 0, 0, 0.6, 0.6) == pytest.approx((0.0, 0.0, 0.0))
    east, north, up = thrust_acceleration(math.radians(30), 0, 0, 0.6, 0.6)  # right side down, nose north
    assert east == pytest.approx(GRAVITY_M_S2 * 0.5) and abs(north) < 1e-9 and up < 0
    east, north, _ = thrust_acceleration(0, math.radians(-20), math.pi / 2, 0.6, 0.6)  # nose down, facing east
    assert east > 3.0 and abs(north) < 1e-9


def test_attitude_offboard_hovers_rolls_east_and_a_body_rate_stream_is_refused() -> None:
    h = Harness(speed_factor=2.0)
    h.takeoff_to(10.0)
    hover = h.vehicle.params["MPC_THR_HOVER"]
    stream(h, attitude(0, 0, 0, hover), 0.3)
    assert set_offboard(h) == 0
    stream(h, attitude(0, 0, 0, hover), 1.0)
    assert abs(h.truth.relative_alt_m - 10.0) < 0.3 and h.truth.ground_speed_m_s < 0.2
    x0 = h.truth.x_m
    stream(h, attitude(20, 0, 0, hover / math.cos(math.radians(20))), 1.5)  # 3 simulated s, level flight
    assert h.truth.x_m - x0 > 5.0 and abs(h.truth.relative_alt_m - 10.0) < 0.5
    assert h.truth.mode == FlightMode.OFFBOARD
    h2 = Harness()
    stream(h2, attitude(0, 0, 0, 0.5, mask=128), 0.5)
    assert set_offboard(h2) == 2
    assert "sitl_stub: body-rate setpoints not emulated" in h2.texts()


def test_touching_down_under_thrust_is_not_landing_as_px4s_land_detector() -> None:
    # MAVSDK-Python's offboard_attitude: up at 0.7, roll +-30 at 0.6 (below hover: it sinks), 0.6
    h = Harness()
    h.arm()
    stream(h, attitude(0, 0, 0, 0.0), 0.3)
    assert set_offboard(h) == 0
    for roll_deg, thrust in ((0, 0.7), (30, 0.6), (-30, 0.6), (0, 0.6)):
        stream(h, attitude(roll_deg, 0, 0, thrust), 2.0)
    assert h.truth.relative_alt_m < 0.05 and h.truth.armed  # on the ground, throttle high: not landed
    stream(h, attitude(0, 0, 0, 0.1), 3.0)  # low throttle: landed, disarmed after COM_DISARM_LAND
    assert not h.truth.armed and "Landing detected" in h.texts()
