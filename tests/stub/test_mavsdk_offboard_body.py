"""Our own offboard programs through the real mavsdk offboard plugin: forward speed with a yaw rate
flies a circle (PX4 rotates each resent body setpoint by the attitude it has then), and attitude
setpoints tilt the vehicle where it drifts."""

from __future__ import annotations

import asyncio
import math

from mavsdk.asyncio.plugins.offboard import Attitude, OffboardAsync, VelocityBodyYawspeed

from sitl_stub.pytest_plugin import StubFactory
from tests.stub.mavsdk_helpers import bounded, first, ground_station, take_off_to_hold

SPEED_FACTOR = 4.0


async def test_mavsdk_velocity_body_with_yaw_rate_circles_back(px4_stub: StubFactory) -> None:
    stub = px4_stub(speed_factor=SPEED_FACTOR, params={"MIS_TAKEOFF_ALT": 5.0})
    async with ground_station(stub.ports) as (_, drones):
        d = drones[1]
        offboard = OffboardAsync(d.system)
        await take_off_to_hold(d)
        await bounded(offboard.set_velocity_body(VelocityBodyYawspeed(0.0, 0.0, 0.0, 0.0)))
        await bounded(offboard.start())
        start = stub.state(1)
        # 2 m/s forward turning 45 deg/s: a 2.5 m radius circle in 8 simulated s.
        await bounded(offboard.set_velocity_body(VelocityBodyYawspeed(2.0, 0.0, 0.0, 45.0)))
        farthest_m = 0.0
        loop = asyncio.get_running_loop()
        end_s = loop.time() + 8.0 / SPEED_FACTOR
        while loop.time() < end_s:
            t = stub.state(1)
            farthest_m = max(farthest_m, math.hypot(t.x_m - start.x_m, t.y_m - start.y_m))
            await asyncio.sleep(0.05)
        await bounded(offboard.set_velocity_body(VelocityBodyYawspeed(0.0, 0.0, 0.0, 0.0)))
        end = stub.state(1)
        assert end.mode.name == "OFFBOARD"
        assert 3.5 < farthest_m < 6.5, farthest_m  # about the diameter, not a straight 16 m line
        assert math.hypot(end.x_m - start.x_m, end.y_m - start.y_m) < 2.5
        await bounded(offboard.stop())
        await bounded(d.action.land())
        await first(d.telemetry.subscribe_armed, lambda armed: not armed, 30, "landed and disarmed")


async def test_mavsdk_offboard_attitude_tilts_the_vehicle_where_it_flies(px4_stub: StubFactory) -> None:
    stub = px4_stub(speed_factor=SPEED_FACTOR, params={"MIS_TAKEOFF_ALT": 8.0})
    hover = 0.6  # MPC_THR_HOVER of the gz_x500 airframe
    async with ground_station(stub.ports) as (_, drones):
        d = drones[1]
        offboard = OffboardAsync(d.system)
        await take_off_to_hold(d)
        await asyncio.sleep(2.0 / SPEED_FACTOR)  # settled: the attitude model keeps any climb rate it starts with
        await bounded(offboard.set_attitude(Attitude(0.0, 0.0, 0.0, hover)))
        await bounded(offboard.start())
        start = stub.state(1)
        await bounded(offboard.set_attitude(Attitude(-15.0, 0.0, 0.0, hover / math.cos(math.radians(15)))))
        await asyncio.sleep(4.0 / SPEED_FACTOR)  # 4 simulated s rolled left: drifts west
        await bounded(offboard.set_attitude(Attitude(0.0, 0.0, 0.0, hover)))
        moved = stub.state(1)
        assert moved.mode.name == "OFFBOARD"
        assert start.x_m - moved.x_m > 5.0 and abs(moved.y_m - start.y_m) < 0.5
        assert abs(moved.relative_alt_m - start.relative_alt_m) < 1.0
        await bounded(offboard.stop())
        await bounded(d.action.land())
        await first(d.telemetry.subscribe_armed, lambda armed: not armed, 40, "landed and disarmed")
