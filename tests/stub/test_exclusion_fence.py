"""Exclusion polygons in the stub's fence, as PX4 main's navigator enforces them (geofence.cpp,
navigator_main.cpp): the vehicle's own position is checked (no prediction), a vehicle inside an
exclusion polygon is in breach and does what GF_ACTION says; an area that home violates is
discarded at load with PX4's STATUSTEXT. Driven by a raw goto through the real MAVSDK geofence
and action plugins over UDP loopback, outside any controller."""

from __future__ import annotations

import asyncio

import pytest
from mavsdk.asyncio.plugins.geofence import GeofenceAsync
from mavsdk.plugins.geofence import FenceType, GeofenceData, Point, Polygon
from mavsdk.plugins.telemetry import FlightMode

from sitl_stub import Fleet, grid_specs
from tests.stub.mavsdk_helpers import Drone, bounded, distance_m, first, ground_station, offset_deg

HOME = (47.397742, 8.545594, 488.0)
pytestmark = [pytest.mark.timeout(180)]


def _polygon(corners_ne: list[tuple[float, float]], kind: FenceType) -> Polygon:
    return Polygon(points=[Point(*offset_deg(HOME[0], HOME[1], n, e)) for n, e in corners_ne], fence_type=kind)


AREA = _polygon([(-60, -60), (60, -60), (60, 60), (-60, 60)], FenceType.INCLUSION)
# a building 10-30 m north of home, 10 m either side of the line north
BUILDING = _polygon([(10, -10), (30, -10), (30, 10), (10, 10)], FenceType.EXCLUSION)


async def _take_off(drone: Drone, alt_m: float = 5.0) -> None:
    await bounded(drone.action.set_takeoff_altitude(alt_m))
    await bounded(drone.action.arm())
    await bounded(drone.action.takeoff())
    await first(drone.telemetry.subscribe_position, lambda p: p.relative_altitude_m > alt_m - 0.5, 60,
                "at take-off altitude")


async def _north_m(drone: Drone) -> float:
    pos = await first(drone.telemetry.subscribe_position, lambda _p: True, 5, "a position")
    sign = 1.0 if pos.latitude_deg >= HOME[0] else -1.0
    return sign * distance_m(HOME[0], HOME[1], pos.latitude_deg, HOME[1])


@pytest.mark.parametrize(("gf_action", "mode"), [(2, FlightMode.HOLD), (3, FlightMode.RETURN_TO_LAUNCH)])
async def test_a_goto_through_an_exclusion_polygon_breaches_on_entry_and_gf_action_reacts(
        udp_ports, gf_action, mode) -> None:  # type: ignore[no-untyped-def]
    (port,) = udp_ports(1)
    specs = grid_specs(1, base_port=port, home=HOME, params={"GF_ACTION": gf_action})
    async with Fleet(specs, speed_factor=5.0), ground_station([port]) as (_, drones):
        drone = drones[1]
        await bounded(GeofenceAsync(drone.system).upload_geofence(GeofenceData(polygons=[AREA, BUILDING], circles=[])))
        await _take_off(drone)
        assert await _north_m(drone) < 2.0
        target = offset_deg(HOME[0], HOME[1], 50.0, 0.0)  # straight through the building
        said = asyncio.create_task(first(drone.telemetry.subscribe_status_text,
                                         lambda t: "Geofence violation" in t.text, 60, "the breach's STATUSTEXT"))
        await asyncio.sleep(0.5)
        await bounded(drone.action.goto_location(target[0], target[1], HOME[2] + 5.0, 0.0))
        await said
        await first(drone.telemetry.subscribe_flight_mode, lambda m: m == mode, 10, f"GF_ACTION {gf_action}: {mode}")
        if mode == FlightMode.HOLD:
            # breached at the wall (its own position, no prediction), held a braking distance in
            await first(drone.telemetry.subscribe_velocity_ned, lambda v: abs(v.north_m_s) < 0.2, 30, "stopped")
            assert 10.0 <= await _north_m(drone) < 20.0
        else:
            await first(drone.telemetry.subscribe_landed_state, lambda s: s.name == "ON_GROUND", 120, "landed at home")
            assert abs(await _north_m(drone)) < 3.0


async def test_an_exclusion_polygon_holding_home_is_discarded_with_px4s_message(udp_ports) -> None:  # type: ignore[no-untyped-def]
    (port,) = udp_ports(1)
    async with Fleet(grid_specs(1, base_port=port, home=HOME), speed_factor=5.0) as fleet, \
            ground_station([port]) as (_, drones):
        drone = drones[1]
        over_home = _polygon([(-5, -5), (5, -5), (5, 5), (-5, 5)], FenceType.EXCLUSION)
        said = asyncio.create_task(first(drone.telemetry.subscribe_status_text,
                                         lambda t: t.text == "Geofence invalid, doesn't contain Home position", 20,
                                         "the discarded area's STATUSTEXT"))
        await asyncio.sleep(0.5)  # subscribed before the upload
        await bounded(GeofenceAsync(drone.system).upload_geofence(
            GeofenceData(polygons=[AREA, over_home, BUILDING], circles=[])))
        await said
        areas = fleet.vehicle(1).commander.nav.geofence.areas
        assert [a.inclusion for a in areas] == [True, False]  # the area and the building stay
        assert not fleet.vehicle(1).commander.nav.geofence.inside_areas(0.0, 20.0)  # east, north
        await _take_off(drone)  # up inside the discarded polygon: no breach
        assert not fleet.vehicle(1).commander.nav.geofence.breached
        assert len((await bounded(GeofenceAsync(drone.system).download_geofence())).polygons) == 3  # all kept
