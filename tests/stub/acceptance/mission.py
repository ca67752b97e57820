"""Upload a mission, fly it, follow its progress, return to launch (MAVSDK example `mission`; the
example lets MAVSDK append the RTL item, here RTL is commanded once the progress reaches the end)."""

from __future__ import annotations

from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.mission import MissionAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.mission import MissionItem, MissionPlan
from mavsdk.plugins.telemetry import FlightMode

from tests.stub.acceptance.common import connect


def waypoint(lat_deg: float, lon_deg: float, rel_alt_m: float) -> MissionItem:
    return MissionItem(lat_deg, lon_deg, rel_alt_m, 5.0, True, float("nan"), float("nan"),
                       MissionItem.CameraAction.NONE, float("nan"), float("nan"), float("nan"), float("nan"),
                       float("nan"), MissionItem.VehicleAction.NONE)


async def run(url: str) -> None:
    drone, system = await connect(url)
    try:
        action, mission, telemetry = ActionAsync(system), MissionAsync(system), TelemetryAsync(system)
        home = None
        async for home in telemetry.subscribe_home():  # noqa: B007 - the first home position
            break
        assert home is not None
        # Three waypoints about 20 m apart, north then east of home.
        north, east = 20.0 / 111_111.0, 20.0 / 75_000.0
        plan = MissionPlan([
            waypoint(home.latitude_deg + north, home.longitude_deg, 10.0),
            waypoint(home.latitude_deg + north, home.longitude_deg + east, 10.0),
            waypoint(home.latitude_deg, home.longitude_deg + east, 10.0),
        ])
        await mission.set_return_to_launch_after_mission(False)
        print("-- Uploading mission")
        await mission.upload_mission(plan)
        async for health in telemetry.subscribe_health():
            if health.is_global_position_ok and health.is_home_position_ok:
                print("-- Global position estimate OK")
                break
        print("-- Arming")
        await action.arm()
        print("-- Starting mission")
        await mission.start_mission()
        progress = []
        async for p in mission.subscribe_mission_progress():
            print(f"Mission progress: {p.current}/{p.total}")
            progress.append(p.current)
            if p.current == p.total:
                break
        assert progress[-1] == len(plan.mission_items)
        assert await mission.is_mission_finished()
        print("-- Mission finished: returning to launch")
        await action.return_to_launch()
        async for mode in telemetry.subscribe_flight_mode():
            if mode == FlightMode.RETURN_TO_LAUNCH:
                break
        async for in_air in telemetry.subscribe_in_air():
            if not in_air:
                break
        async for armed in telemetry.subscribe_armed():
            if not armed:
                break
        async for pos in telemetry.subscribe_position():
            # back on the ground at home (within a few metres)
            assert abs(pos.latitude_deg - home.latitude_deg) * 111_111.0 < 3.0
            assert abs(pos.longitude_deg - home.longitude_deg) * 75_000.0 < 3.0
            break
        print("-- Landed at home and disarmed")
    finally:
        drone.destroy()
