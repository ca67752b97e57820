"""core.energy: move, take-off and landing times against step-by-step integration, the battery
rule the flight shares, and what the base does with a battery."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sitl_stub.vehicle.physics import Limits, landing_speed_m_s
from swarmctl.core.energy import PX4_DEFAULTS, Airframe, Battery, Recharge, landing_percent, may_rejoin, must_leave


def _integrated_move_s(d_m: float, v: float, a: float, dt: float = 1e-4) -> float:
    """Rest to rest under a speed and an acceleration limit, braking as late as possible."""
    x = speed = t = 0.0
    while x < d_m - 1e-9:
        brake = math.sqrt(max(0.0, 2 * a * (d_m - x)))
        speed = min(v, speed + a * dt, brake)
        if speed <= 1e-12:
            speed = a * dt
        x += speed * dt
        t += dt
    return t


@settings(max_examples=25, deadline=None)
@given(st.floats(0.5, 60.0), st.floats(1.0, 12.0), st.floats(1.0, 6.0))
def test_move_time_is_the_trapezoidal_profile(d_m, v, a):
    af = Airframe(accel_m_s2=a)
    assert af.move_s(d_m, v) == pytest.approx(_integrated_move_s(d_m, v, a), rel=2e-3, abs=2e-3)


def test_no_move_takes_no_time():
    assert PX4_DEFAULTS.move_s(0.0, 5.0) == 0.0


@pytest.mark.parametrize("alt_m", [0.0, 2.0, 5.0, 7.5, 10.0, 18.0, 60.0])
def test_landing_time_follows_px4s_descent_schedule(alt_m):
    """The stub's landing schedule (PX4's MPC_LAND_ALT1/ALT2/SPEED blend) integrated in small steps."""
    lim = Limits(xy_speed_m_s=5, up_speed_m_s=3, down_speed_m_s=1.5, xy_accel_m_s2=3, up_accel_m_s2=4,
                 down_accel_m_s2=3, yaw_rate_rad_s=1)
    z, t, dt = alt_m, 0.0, 1e-3
    while z > 0:
        z -= landing_speed_m_s(z, lim) * dt
        t += dt
    assert PX4_DEFAULTS.landing_s(alt_m) - PX4_DEFAULTS.disarm_s == pytest.approx(t, abs=5e-3)


def test_takeoff_climbs_at_the_takeoff_speed():
    assert PX4_DEFAULTS.takeoff_s(12.0) == pytest.approx(12.0 / 1.5)


def test_battery_rule_leave_below_and_rejoin_at_or_above():
    assert must_leave(24.9, 25.0) and not must_leave(25.0, 25.0) and not must_leave(None, 25.0)
    assert may_rejoin(80.0, 80.0) and not may_rejoin(79.0, 80.0) and may_rejoin(None, 80.0)


def test_battery_drains_linearly_with_airborne_time_and_stops_at_empty():
    b = Battery(1200.0)
    b.drain(300.0)
    assert b.percent == pytest.approx(75.0)
    assert b.after(600.0) == pytest.approx(25.0)
    b.drain(10_000.0)
    assert b.percent == 0.0


def test_swap_gives_a_full_battery_after_swap_s_and_a_charger_charges_to_the_rejoin_level():
    assert Recharge(swap_s=90.0).ground_s(20.0, 80.0) == (90.0, 100.0)
    ground_s, pct = Recharge(charge_s=3600.0).ground_s(20.0, 80.0)
    assert (ground_s, pct) == (pytest.approx(0.6 * 3600.0), 80.0)
    assert Recharge(charge_s=3600.0).ground_s(90.0, 80.0) == (0.0, 90.0)


def test_landing_percent_is_leave_less_the_late_round_and_the_way_home():
    assert landing_percent(25.0, 1200.0, 30.0, 30.0) == pytest.approx(20.0)
