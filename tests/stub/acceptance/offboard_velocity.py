"""Offboard with velocity setpoints (MAVSDK example `offboard_velocity_ned`)."""

from __future__ import annotations

import asyncio

from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync, VelocityNedYaw
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

from tests.stub.acceptance.common import connect


async def run(url: str) -> None:
    drone, system = await connect(url)
    try:
        action, offboard, telemetry = ActionAsync(system), OffboardAsync(system), TelemetryAsync(system)
        print("-- Arming")
        await action.arm()
        print("-- Setting initial setpoint")
        await offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0))
        print("-- Starting offboard")
        await offboard.start()
        print("-- Go up 2 m/s")
        await offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, -2.0, 0.0))
        await asyncio.sleep(1)
        print("-- Go North 2 m/s, turn to face East")
        await offboard.set_velocity_ned(VelocityNedYaw(2.0, 0.0, 0.0, 90.0))
        await asyncio.sleep(1)
        async for pv in telemetry.subscribe_position_velocity_ned():
            assert pv.position.down_m < -3.0 and pv.velocity.north_m_s > 1.5
            break
        print("-- Stopping offboard")
        await offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 90.0))
        await offboard.stop()
        await action.land()
    finally:
        drone.destroy()
