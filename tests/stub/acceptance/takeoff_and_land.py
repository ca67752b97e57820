"""Arm, take off, hover, land (MAVSDK example `takeoff_and_land`)."""

from __future__ import annotations

import asyncio

from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

from tests.stub.acceptance.common import connect


async def run(url: str) -> None:
    drone, system = await connect(url)
    try:
        action, telemetry = ActionAsync(system), TelemetryAsync(system)
        async for health in telemetry.subscribe_health():
            if health.is_global_position_ok and health.is_home_position_ok:
                print("-- Global position estimate OK")
                break
        print("-- Arming")
        await action.arm()
        print("-- Taking off")
        await action.takeoff()
        async for in_air in telemetry.subscribe_in_air():
            if in_air:
                break
        await asyncio.sleep(1)
        print("-- Landing")
        await action.land()
        async for armed in telemetry.subscribe_armed():
            if not armed:
                print("-- Landed and disarmed")
                break
    finally:
        drone.destroy()
