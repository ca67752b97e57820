"""Upload an inclusion polygon, fly out of it, see the vehicle react as its GF_ACTION says
(MAVSDK example `geofence`, plus the flight out)."""

from __future__ import annotations

import math

from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.geofence import GeofenceAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.geofence import FenceType, GeofenceData, Point, Polygon
from mavsdk.plugins.telemetry import FlightMode

from tests.stub.acceptance.common import connect

M_PER_DEG_LAT = 111_111.0
# PX4's GF_ACTION values (geofence params): 2 Hold, 3 Return, 5 Land.
REACTION = {2: FlightMode.HOLD, 3: FlightMode.RETURN_TO_LAUNCH, 5: FlightMode.LAND}


async def run(url: str) -> None:
    drone, system = await connect(url)
    try:
        action, telemetry = ActionAsync(system), TelemetryAsync(system)
        geofence, param = GeofenceAsync(system), ParamAsync(system)
        home = None
        async for home in telemetry.subscribe_home():  # noqa: B007 - the first home position
            break
        assert home is not None
        m_per_deg_lon = M_PER_DEG_LAT * math.cos(math.radians(home.latitude_deg))
        d_lat, d_lon = 15.0 / M_PER_DEG_LAT, 15.0 / m_per_deg_lon
        corners = [(-d_lat, -d_lon), (d_lat, -d_lon), (d_lat, d_lon), (-d_lat, d_lon)]
        polygon = Polygon([Point(home.latitude_deg + a, home.longitude_deg + b) for a, b in corners],
                          FenceType.INCLUSION)
        print("-- Uploading geofence")
        await geofence.upload_geofence(GeofenceData([polygon], []))
        gf_action = await param.get_param_int("GF_ACTION")
        print(f"-- GF_ACTION is {gf_action}")
        expected_mode = REACTION[gf_action]

        await action.arm()
        await action.set_takeoff_altitude(5.0)
        await action.takeoff()
        async for pos in telemetry.subscribe_position():
            if pos.relative_altitude_m > 4.5:
                break
        print("-- Flying 40 m north: out of the fence")
        target_lat = home.latitude_deg + 40.0 / M_PER_DEG_LAT
        await action.goto_location(target_lat, home.longitude_deg, home.absolute_altitude_m + 5.0, 0.0)
        async for text in telemetry.subscribe_status_text():
            print(f"Status: {text.text}")
            if "geofence" in text.text.lower():
                break
        async for mode in telemetry.subscribe_flight_mode():
            if mode == expected_mode:
                break
        north_m = 0.0
        async for pos in telemetry.subscribe_position():
            north_m = (pos.latitude_deg - home.latitude_deg) * M_PER_DEG_LAT
            break
        print(f"-- Breach handled ({expected_mode}) {north_m:.1f} m north of home")
        # Stopped near the fence, nowhere near the target 40 m north.
        assert 15.0 <= north_m < 30.0
        await action.land()
        async for armed in telemetry.subscribe_armed():
            if not armed:
                break
    finally:
        drone.destroy()
