"""Take off and fly to a global position (MAVSDK example `goto`)."""

from __future__ import annotations

import math

from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

from tests.stub.acceptance.common import connect


async def run(url: str) -> None:
    drone, system = await connect(url)
    try:
        action, telemetry = ActionAsync(system), TelemetryAsync(system)
        home = None
        async for home in telemetry.subscribe_home():  # noqa: B007 - the first home position
            break
        assert home is not None
        await action.arm()
        await action.set_takeoff_altitude(5.0)
        await action.takeoff()
        async for pos in telemetry.subscribe_position():
            if pos.relative_altitude_m > 4.5:
                break
        target_lat, target_lon = home.latitude_deg + 20.0 / 111_111.0, home.longitude_deg
        flying_alt_m = home.absolute_altitude_m + 8.0
        print("-- Going to the target")
        await action.goto_location(target_lat, target_lon, flying_alt_m, 0.0)
        async for pos in telemetry.subscribe_position():
            north_m = (pos.latitude_deg - target_lat) * 111_111.0
            east_m = (pos.longitude_deg - target_lon) * 111_111.0 * math.cos(math.radians(target_lat))
            if math.hypot(north_m, east_m) < 1.0 and abs(pos.absolute_altitude_m - flying_alt_m) < 0.5:
                print("-- Arrived")
                break
        await action.land()
    finally:
        drone.destroy()
