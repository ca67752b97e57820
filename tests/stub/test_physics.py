"""Kinematics: limits, braking, landing schedule, and independence from tick size."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sitl_stub.vehicle.physics import PHYSICS_DT_S, Kinematics, KinematicState, Limits, Setpoint, landing_speed_m_s

LIMITS = Limits(
    xy_speed_m_s=5.0,
    up_speed_m_s=3.0,
    down_speed_m_s=1.5,
    xy_accel_m_s2=3.0,
    up_accel_m_s2=4.0,
    down_accel_m_s2=3.0,
    yaw_rate_rad_s=math.radians(45.0),
)


def airborne(z_m: float = 10.0) -> Kinematics:
    return Kinematics(KinematicState(z_m=z_m, on_ground=False))


def test_accelerates_within_limit_cruises_and_stops_on_target() -> None:
    kin = airborne()
    sp = Setpoint(0.0, 100.0, 10.0, None, LIMITS)
    speeds = []
    for _ in range(int(40 / PHYSICS_DT_S)):
        before = kin.state.vy_m_s
        kin.advance(PHYSICS_DT_S, sp)
        speeds.append(kin.state.vy_m_s)
        assert abs(kin.state.vy_m_s - before) <= LIMITS.xy_accel_m_s2 * PHYSICS_DT_S + 1e-9
        assert kin.state.y_m <= 100.0 + 0.01  # no overshoot
    assert max(speeds) == pytest.approx(5.0, abs=1e-6)
    assert kin.state.y_m == pytest.approx(100.0, abs=1e-3)
    assert kin.state.ground_speed_m_s == 0.0


@settings(max_examples=30, deadline=None)
@given(st.floats(0.01, 0.2), st.floats(-80, 80), st.floats(-80, 80), st.floats(1, 40))
def test_trajectory_does_not_depend_on_tick_size(tick_s: float, x_m: float, y_m: float, z_m: float) -> None:
    """A speed factor only changes how much sim time each tick carries: the flight must be the same."""
    fine, coarse = airborne(5.0), airborne(5.0)
    sp = Setpoint(x_m, y_m, z_m, 1.0, LIMITS)
    total_s = 60.0
    for _ in range(int(total_s / PHYSICS_DT_S)):
        fine.advance(PHYSICS_DT_S, sp)
    elapsed = 0.0
    while elapsed < total_s - 1e-9:
        step = min(tick_s, total_s - elapsed)
        coarse.advance(step, sp)
        elapsed += step
    assert math.hypot(fine.state.x_m - coarse.state.x_m, fine.state.y_m - coarse.state.y_m) < 0.3
    assert coarse.state.x_m == pytest.approx(x_m, abs=0.01) and coarse.state.y_m == pytest.approx(y_m, abs=0.01)
    assert coarse.state.z_m == pytest.approx(z_m, abs=0.01)


def test_vertical_speed_limits() -> None:
    kin = Kinematics()
    sp = Setpoint(0.0, 0.0, 50.0, None, LIMITS)
    top = 0.0
    for _ in range(int(30 / PHYSICS_DT_S)):
        kin.advance(PHYSICS_DT_S, sp)
        top = max(top, kin.state.vz_m_s)
    assert top == pytest.approx(3.0, abs=1e-6) and kin.state.z_m == pytest.approx(50.0, abs=1e-3)
    sp = Setpoint(0.0, 0.0, 5.0, None, LIMITS)
    low = 0.0
    for _ in range(int(60 / PHYSICS_DT_S)):
        kin.advance(PHYSICS_DT_S, sp)
        low = min(low, kin.state.vz_m_s)
    assert low == pytest.approx(-1.5, abs=1e-6) and kin.state.z_m == pytest.approx(5.0, abs=1e-3)


def test_landing_schedule_and_touchdown() -> None:
    assert landing_speed_m_s(20.0, LIMITS) == 1.5
    assert landing_speed_m_s(2.0, LIMITS) == 0.7
    assert 0.7 < landing_speed_m_s(7.5, LIMITS) < 1.5
    kin = airborne(3.0)
    sp = Setpoint(0.0, 0.0, 0.0, None, LIMITS, land=True)
    for _ in range(int(10 / PHYSICS_DT_S)):
        kin.advance(PHYSICS_DT_S, sp)
    assert kin.state.on_ground and kin.state.z_m == 0.0


def test_motors_off_in_air_falls_to_ground() -> None:
    kin = airborne(20.0)
    kin.advance(5.0, None)
    assert kin.state.on_ground and kin.state.z_m == 0.0


def test_yaw_turns_at_limited_rate_the_short_way() -> None:
    kin = airborne()
    kin.state.yaw_rad = math.radians(170)
    sp = Setpoint(0.0, 0.0, 10.0, math.radians(-170), LIMITS)
    kin.advance(0.1, sp)
    assert kin.state.yaw_rad == pytest.approx(math.radians(174.5), abs=1e-3)
    kin.advance(2.0, sp)
    assert kin.state.yaw_rad == pytest.approx(math.radians(-170), abs=1e-3)
