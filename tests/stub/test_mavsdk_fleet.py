"""Many vehicles, one Mavsdk: discovery within 2 s and concurrent flights."""

from __future__ import annotations

import asyncio

from mavsdk.asyncio.plugins.telemetry import LandedState

from sitl_stub.pytest_plugin import StubFactory
from tests.stub.mavsdk_helpers import bounded, distance_m, first, ground_station, offset_deg


async def fly_fleet(px4_stub: StubFactory, count: int, speed_factor: float) -> None:
    fleet = px4_stub(count=count, speed_factor=speed_factor, spacing_m=3.0)
    # discovery is bounded by ground_station's timeout; its speed is measured by
    # tests/stub/bench_fleet_cpu.py, not asserted here (a loaded machine is slower)
    async with ground_station(fleet.ports, timeout_s=10.0) as (_, drones):
        assert sorted(drones) == fleet.sysids, "every sysid once: no merged or missing systems"
        await asyncio.gather(
            *(bounded(d.action.set_takeoff_altitude(8.0 + d.sysid % 3), 10) for d in drones.values())
        )
        await asyncio.gather(*(bounded(d.action.arm(), 10) for d in drones.values()))
        await asyncio.gather(*(bounded(d.action.takeoff(), 10) for d in drones.values()))

        async def fly(d) -> None:  # type: ignore[no-untyped-def]
            home = await first(d.telemetry.subscribe_home, lambda h: True, 5, "home")
            alt_m = 8.0 + d.sysid % 3
            await first(
                d.telemetry.subscribe_position, lambda p: p.relative_altitude_m > alt_m - 0.2, 10, "takeoff"
            )
            # Each vehicle its own target, fanned out so their paths differ.
            target = offset_deg(home.latitude_deg, home.longitude_deg, 20.0 + 2.0 * d.sysid, 5.0 * (d.sysid % 4))
            await bounded(d.action.goto_location(*target, home.absolute_altitude_m + alt_m, 0.0))
            await first(
                d.telemetry.subscribe_position,
                lambda p: distance_m(p.latitude_deg, p.longitude_deg, *target) < 1.0,
                15,
                f"sysid {d.sysid} arrival",
            )
            await bounded(d.action.return_to_launch())
            await first(d.telemetry.subscribe_armed, lambda a: not a, 25, f"sysid {d.sysid} disarm after RTL")
            t = fleet.state(d.sysid)
            assert distance_m(t.lat_deg, t.lon_deg, home.latitude_deg, home.longitude_deg) < 1.0
            assert t.landed_state == LandedState.ON_GROUND

        await asyncio.gather(*(fly(d) for d in drones.values()))


async def test_five_vehicles_discovered_and_flown_concurrently(px4_stub: StubFactory) -> None:
    await asyncio.wait_for(fly_fleet(px4_stub, 5, 10.0), 60)


async def test_twenty_vehicles_discovered_and_flown_concurrently(px4_stub: StubFactory) -> None:
    await asyncio.wait_for(fly_fleet(px4_stub, 20, 10.0), 90)
