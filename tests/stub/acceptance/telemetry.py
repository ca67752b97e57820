"""Read the streams MAVSDK's telemetry examples read, after set_rate_position."""

from __future__ import annotations

import asyncio

from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

from tests.stub.acceptance.common import connect


async def first(stream):  # type: ignore[no-untyped-def]
    async for item in stream():
        return item


async def run(url: str) -> None:
    drone, system = await connect(url)
    try:
        telemetry = TelemetryAsync(system)
        await telemetry.set_rate_position(10.0)
        pv, odom, euler, imu, battery, mode = await asyncio.gather(
            first(telemetry.subscribe_position_velocity_ned), first(telemetry.subscribe_odometry),
            first(telemetry.subscribe_attitude_euler), first(telemetry.subscribe_imu),
            first(telemetry.subscribe_battery), first(telemetry.subscribe_flight_mode))
        print(pv, odom, euler, imu, battery, mode, sep="\n")
        assert abs(pv.position.down_m) < 0.5 and abs(odom.position_body.z_m) < 0.5
        assert abs(imu.acceleration_frd.down_m_s2 + 9.8) < 0.5  # standing still: -g on the z axis
        assert battery.remaining_percent > 90.0
    finally:
        drone.destroy()
