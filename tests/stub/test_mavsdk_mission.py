"""Mission, geofence and rally protocol through the real MAVSDK plugins (mission_raw, mission,
geofence), and a mission flown in MISSION mode with its progress reported."""

from __future__ import annotations

import asyncio
import math

import pytest
from mavsdk.asyncio.plugins.geofence import GeofenceAsync
from mavsdk.asyncio.plugins.mission import MissionAsync
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
from mavsdk.plugins.geofence import Circle, FenceType, GeofenceData, Point, Polygon
from mavsdk.plugins.mission import MissionItem, MissionPlan
from mavsdk.plugins.mission_raw import MissionItem as RawItem

from sitl_stub import Fleet, grid_specs
from tests.stub.mavsdk_helpers import bounded, first, ground_station, offset_deg, wait_until

HOME = (47.397742, 8.545594, 488.0)


def raw_waypoint(seq: int, north_m: float, east_m: float, alt_m: float, mission_type: int = 0,
                 command: int = 16) -> RawItem:
    lat, lon = offset_deg(HOME[0], HOME[1], north_m, east_m)
    return RawItem(seq=seq, frame=6, command=command, current=1 if seq == 0 else 0, autocontinue=1, param1=0.0,
                   param2=0.0, param3=0.0, param4=float("nan"), x=int(round(lat * 1e7)), y=int(round(lon * 1e7)),
                   z=alt_m, mission_type=mission_type)


def plan_item(north_m: float, east_m: float, alt_m: float) -> MissionItem:
    lat, lon = offset_deg(HOME[0], HOME[1], north_m, east_m)
    return MissionItem(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=alt_m, speed_m_s=5.0,
                       is_fly_through=True, gimbal_pitch_deg=float("nan"), gimbal_yaw_deg=float("nan"),
                       camera_action=MissionItem.CameraAction.NONE, loiter_time_s=float("nan"),
                       camera_photo_interval_s=float("nan"), acceptance_radius_m=float("nan"), yaw_deg=float("nan"),
                       camera_photo_distance_m=float("nan"), vehicle_action=MissionItem.VehicleAction.NONE)


async def test_mission_raw_upload_download_clear_for_all_three_types(udp_ports) -> None:  # type: ignore[no-untyped-def]
    (port,) = udp_ports(1)
    async with Fleet(grid_specs(1, base_port=port, home=HOME), speed_factor=1.0) as fleet:
        async with ground_station([port]) as (_, drones):
            raw = MissionRawAsync(drones[1].system)
            mission = [raw_waypoint(i, 10.0 * i, 5.0, 10.0 + i) for i in range(5)]
            await bounded(raw.upload_mission(mission))
            got = await bounded(raw.download_mission())
            assert [(i.seq, i.command, i.x, i.y, i.z) for i in got] == [(i.seq, 16, i.x, i.y, i.z) for i in mission]
            store = fleet.vehicle(1).commander.nav.store
            assert len(store.lists[0]) == 5

            # Fence: one 4-vertex inclusion polygon; rally: two points.
            fence = [raw_waypoint(i, n, e, 0.0, mission_type=1, command=5001)
                     for i, (n, e) in enumerate([(-50, -50), (-50, 50), (50, 50), (50, -50)])]
            fence = [RawItem(seq=f.seq, frame=f.frame, command=f.command, current=0, autocontinue=0, param1=4.0,
                             param2=0.0, param3=0.0, param4=0.0, x=f.x, y=f.y, z=0.0, mission_type=1) for f in fence]
            await bounded(raw.upload_geofence(fence))
            assert [i.command for i in await bounded(raw.download_geofence())] == [5001] * 4
            rally = [raw_waypoint(i, 20.0 * i, 0.0, 15.0, mission_type=2, command=5100) for i in range(2)]
            await bounded(raw.upload_rally_points(rally))
            assert len(await bounded(raw.download_rallypoints())) == 2

            await bounded(raw.clear_mission())
            assert await bounded(raw.download_mission()) == []
            assert len(store.lists[1]) == 4 and len(store.lists[2]) == 2  # only the mission was cleared


async def test_geofence_plugin_upload_reaches_the_vehicle_and_clear_removes_it(udp_ports) -> None:  # type: ignore[no-untyped-def]
    (port,) = udp_ports(1)
    async with Fleet(grid_specs(1, base_port=port, home=HOME), speed_factor=1.0) as fleet:
        async with ground_station([port]) as (_, drones):
            gf = GeofenceAsync(drones[1].system)
            corners = [offset_deg(HOME[0], HOME[1], n, e) for n, e in [(-40, -40), (-40, 40), (40, 40), (40, -40)]]
            polygon = Polygon(points=[Point(lat, lon) for lat, lon in corners], fence_type=FenceType.INCLUSION)
            centre = Point(*offset_deg(HOME[0], HOME[1], 20, 20))
            no_go = Circle(point=centre, radius=5.0, fence_type=FenceType.EXCLUSION)
            await bounded(gf.upload_geofence(GeofenceData(polygons=[polygon], circles=[no_go])))
            fence = fleet.vehicle(1).commander.nav
            fence.sync()
            assert len(fence.geofence.areas) == 2
            assert fence.geofence.inside_areas(0.0, 0.0)
            assert not fence.geofence.inside_areas(60.0, 0.0)  # outside the inclusion polygon
            assert not fence.geofence.inside_areas(20.0, 20.0)  # inside the exclusion circle
            await bounded(gf.clear_geofence())
            fence.sync()
            assert fence.geofence.areas == []


@pytest.mark.slow
async def test_mission_plugin_upload_start_progress_and_finish(udp_ports) -> None:  # type: ignore[no-untyped-def]
    (port,) = udp_ports(1)
    async with Fleet(grid_specs(1, base_port=port, home=HOME), speed_factor=10.0) as fleet:
        async with ground_station([port]) as (_, drones):
            d = drones[1]
            mission = MissionAsync(d.system)
            plan = MissionPlan([plan_item(0, 0, 10), plan_item(40, 0, 10), plan_item(40, 40, 15)])
            await bounded(mission.set_return_to_launch_after_mission(False))
            await bounded(mission.upload_mission(plan))
            await first(d.telemetry.subscribe_health_all_ok, lambda ok: ok, 5, "armable")
            await bounded(d.action.arm())
            await bounded(mission.start_mission())
            seen: list[tuple[int, int]] = []

            async def progress() -> None:
                async for p in mission.subscribe_mission_progress():
                    seen.append((p.current, p.total))
                    if p.current == p.total:
                        return

            await asyncio.wait_for(progress(), 40.0)
            assert seen[-1] == (3, 3)
            assert await bounded(mission.is_mission_finished())
            # The last item counts as reached within NAV_ACC_RAD (2 m in SITL); the vehicle then flies on to
            # it and loiters there, still in MISSION mode.
            await wait_until(lambda: abs(fleet.state(1).x_m - 40.0) < 0.5 and abs(fleet.state(1).y_m - 40.0) < 0.5,
                             10.0, "arrival at the last waypoint")
            t = fleet.state(1)
            assert t.mode.name == "MISSION" and t.armed and abs(t.relative_alt_m - 15.0) < 0.5


@pytest.mark.slow
async def test_mission_plugin_progress_reaches_total_when_mavsdk_appends_rtl(udp_ports) -> None:  # type: ignore[no-untyped-def]
    """set_return_to_launch_after_mission(True): MAVSDK appends NAV_RETURN_TO_LAUNCH and counts the
    mission finished when the item before it is reached (PX4 sends no MISSION_ITEM_REACHED for the
    RTL item), so progress ends at current == total while the vehicle flies home."""
    (port,) = udp_ports(1)
    async with Fleet(grid_specs(1, base_port=port, home=HOME), speed_factor=10.0) as fleet:
        async with ground_station([port]) as (_, drones):
            d = drones[1]
            mission = MissionAsync(d.system)
            plan = MissionPlan([plan_item(0, 0, 10), plan_item(30, 0, 10)])
            await bounded(mission.set_return_to_launch_after_mission(True))
            await bounded(mission.upload_mission(plan))
            assert fleet.vehicle(1).commander.nav.store.lists[0][-1].command == 20  # NAV_RETURN_TO_LAUNCH
            await first(d.telemetry.subscribe_health_all_ok, lambda ok: ok, 5, "armable")
            await bounded(d.action.arm())
            await bounded(mission.start_mission())
            seen: list[tuple[int, int]] = []

            async def progress() -> None:
                async for p in mission.subscribe_mission_progress():
                    seen.append((p.current, p.total))
                    if p.current == p.total:
                        return

            await asyncio.wait_for(progress(), 40.0)
            assert seen[-1] == (2, 2) and all(0 <= c <= t for c, t in seen)
            assert await bounded(mission.is_mission_finished())
            await wait_until(lambda: fleet.state(1).mode.name == "RTL", 10.0, "RTL after the mission")
            await wait_until(lambda: not fleet.state(1).armed, 60.0, "landed at home and disarmed")
            t = fleet.state(1)
            assert math.hypot(t.x_m, t.y_m) < 1.0
