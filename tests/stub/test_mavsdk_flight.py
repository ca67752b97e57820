"""One vehicle flown end to end by the real mavsdk asyncio API: the Proof's first point."""

from __future__ import annotations

import asyncio
import time

import pytest
from mavsdk.asyncio.plugins.telemetry import FlightMode, LandedState

from sitl_stub.pytest_plugin import StubFactory
from tests.stub.mavsdk_helpers import Stopwatch, bounded, distance_m, first, ground_station, offset_deg

HOME = (47.397742, 8.545594, 488.0)


def wall_limit_s(sim_s: float, speed_factor: float) -> float:
    """A wait limit for a manoeuvre expected to take `sim_s` simulated seconds: 50 % margin
    plus MAVSDK's own reporting latency (1 Hz HEARTBEAT / EXTENDED_SYS_STATE)."""
    return 1.5 * sim_s / speed_factor + 3.0


async def fly_one(px4_stub: StubFactory, speed_factor: float) -> None:
    fleet = px4_stub(speed_factor=speed_factor, home=HOME)
    async with ground_station(fleet.ports) as (_, drones):
        d = drones[1]
        tel, act = d.telemetry, d.action
        watch = Stopwatch()

        # --- read telemetry ---------------------------------------------------------
        # Each subscription yields at its message's rate (1 Hz for most): read them side by side.
        pos, home, battery, mode, armed, in_air, landed, healthy = await asyncio.gather(
            first(tel.subscribe_position, lambda p: True, 3, "a position"),
            first(tel.subscribe_home, lambda h: True, 5, "home position"),
            first(tel.subscribe_battery, lambda b: True, 3, "battery"),
            first(tel.subscribe_flight_mode, lambda m: True, 3, "mode"),
            first(tel.subscribe_armed, lambda a: True, 3, "armed"),
            first(tel.subscribe_in_air, lambda a: True, 3, "in_air"),
            first(tel.subscribe_landed_state, lambda s: True, 3, "landed"),
            first(tel.subscribe_health_all_ok, lambda ok: ok, 3, "health_all_ok"),
        )
        assert distance_m(pos.latitude_deg, pos.longitude_deg, HOME[0], HOME[1]) < 0.1
        assert abs(pos.absolute_altitude_m - HOME[2]) < 0.1
        assert distance_m(home.latitude_deg, home.longitude_deg, HOME[0], HOME[1]) < 0.1
        assert battery.remaining_percent == pytest.approx(100.0, abs=1.0)
        assert 16.0 < battery.voltage_v < 17.0
        assert mode == FlightMode.HOLD
        assert armed is False and in_air is False
        assert landed == LandedState.ON_GROUND
        assert healthy is True

        watch.mark('# --- params')
        # --- params through the Action plugin ---------------------------------------
        await bounded(act.set_takeoff_altitude(10.0))
        assert await bounded(act.get_takeoff_altitude()) == pytest.approx(10.0)
        await bounded(act.set_return_to_launch_altitude(15.0))
        assert await bounded(act.get_return_to_launch_altitude()) == pytest.approx(15.0)

        watch.mark('# --- arm,')
        # --- arm, take off to 10 m --------------------------------------------------
        await bounded(act.arm())
        await first(tel.subscribe_armed, lambda a: a, 3, "armed")
        await bounded(act.takeoff())
        climb_sim_s = 10.0 / 1.5 + 2.0  # MPC_TKO_SPEED
        await first(tel.subscribe_landed_state, lambda s: s == LandedState.TAKING_OFF, 3, "taking off")
        pos = await first(
            tel.subscribe_position, lambda p: p.relative_altitude_m > 9.8,
            wall_limit_s(climb_sim_s, speed_factor), "10 m",
        )
        await first(tel.subscribe_flight_mode, lambda m: m == FlightMode.HOLD, 3, "HOLD after takeoff")
        await first(tel.subscribe_landed_state, lambda s: s == LandedState.IN_AIR, 3, "in air")
        assert await first(tel.subscribe_in_air, lambda a: True, 3, "in_air")
        assert fleet.state(1).relative_alt_m == pytest.approx(10.0, abs=0.05)

        watch.mark('# --- goto')
        # --- goto 50 m away, arrive within 1 m, hold within 0.25 m ------------------
        target = offset_deg(home.latitude_deg, home.longitude_deg, north_m=30.0, east_m=40.0)
        await bounded(act.goto_location(target[0], target[1], home.absolute_altitude_m + 10.0, 90.0))
        leg_sim_s = 50.0 / 5.0 + 5.0  # MPC_XY_CRUISE plus accelerating and braking
        await first(
            tel.subscribe_position,
            lambda p: distance_m(p.latitude_deg, p.longitude_deg, *target) < 1.0
            and abs(p.absolute_altitude_m - home.absolute_altitude_m - 10.0) < 1.0,
            wall_limit_s(leg_sim_s, speed_factor),
            "arrival within 1 m",
        )
        await first(tel.subscribe_velocity_ned, lambda v: abs(v.north_m_s) + abs(v.east_m_s) < 0.05, 5, "stopped")
        anchor = await first(tel.subscribe_position, lambda p: True, 2, "anchor")
        # 20 simulated s with 5 s of wall time at least, and at most 10 (in real time PX4's hold is
        # judged the same over 10 s as over 20, and the suite is the shorter by 10 s)
        hold_end_s = time.monotonic() + min(max(20.0 / speed_factor, 5.0), 10.0)
        worst_m = 0.0
        async for p in tel.subscribe_position():
            off_m = distance_m(p.latitude_deg, p.longitude_deg, anchor.latitude_deg, anchor.longitude_deg)
            worst_m = max(worst_m, off_m)
            if time.monotonic() > hold_end_s:
                break
        assert worst_m < 0.25
        assert distance_m(anchor.latitude_deg, anchor.longitude_deg, *target) < 1.0

        watch.mark('# --- RTL')
        # --- RTL: lands within 1 m of home and disarms ------------------------------
        await bounded(act.return_to_launch())
        await first(tel.subscribe_flight_mode, lambda m: m == FlightMode.RETURN_TO_LAUNCH, 3, "RTL mode")
        rtl_sim_s = (15.0 - 10.0) / 3.0 + 50.0 / 5.0 + 5.0 + 10.0 / 1.5 + 5.0 / 0.7 + 2.0 + 5.0
        await first(tel.subscribe_armed, lambda a: not a, wall_limit_s(rtl_sim_s, speed_factor), "auto-disarm")
        await first(tel.subscribe_landed_state, lambda s: s == LandedState.ON_GROUND, 3, "on ground")
        landed = await first(tel.subscribe_position, lambda p: True, 2, "landed position")
        assert distance_m(landed.latitude_deg, landed.longitude_deg, home.latitude_deg, home.longitude_deg) < 1.0
        assert abs(landed.relative_altitude_m) < 0.1
        truth = fleet.state(1)
        assert not truth.armed and truth.relative_alt_m == 0.0


async def test_fly_takeoff_goto_hold_rtl_at_speed_factor_10(px4_stub: StubFactory) -> None:
    await asyncio.wait_for(fly_one(px4_stub, 10.0), 60)


@pytest.mark.slow
async def test_fly_takeoff_goto_hold_rtl_in_real_time(px4_stub: StubFactory) -> None:
    await asyncio.wait_for(fly_one(px4_stub, 1.0), 150)
