"""OFFBOARD end to end with the real mavsdk offboard plugin, the way MAVSDK's offboard example
flies: arm, set an initial setpoint, start offboard, fly to a NED position, stop, land."""

from __future__ import annotations

from mavsdk.asyncio.plugins.offboard import OffboardAsync, PositionNedYaw
from mavsdk.asyncio.plugins.telemetry import FlightMode

from sitl_stub import Fleet, grid_specs
from tests.stub.mavsdk_helpers import bounded, first, ground_station

SPEED_FACTOR = 5.0


async def test_mavsdk_offboard_position_ned_flight(udp_ports) -> None:
    port = udp_ports(1)[0]
    async with Fleet(grid_specs(1, base_port=port), speed_factor=SPEED_FACTOR) as fleet:
        async with ground_station([port]) as (_, drones):
            d = drones[1]
            offboard = OffboardAsync(d.system)
            await bounded(d.action.arm())
            await bounded(offboard.set_position_ned(PositionNedYaw(0.0, 0.0, 0.0, 0.0)))
            await bounded(offboard.start())
            await first(d.telemetry.subscribe_flight_mode, lambda m: m == FlightMode.OFFBOARD, 3, "OFFBOARD")
            await bounded(offboard.set_position_ned(PositionNedYaw(10.0, 5.0, -6.0, 90.0)))
            # 11.6 m at up to MPC_XY_VEL_MAX / 3 m/s up: ~6 simulated s.
            pv = await first(
                d.telemetry.subscribe_position_velocity_ned,
                lambda p: abs(p.position.north_m - 10.0) < 0.3 and abs(p.position.east_m - 5.0) < 0.3
                and abs(p.position.down_m + 6.0) < 0.3,
                10, "the NED setpoint reached")
            truth = fleet.state(1)
            assert abs(truth.y_m - pv.position.north_m) < 0.5 and abs(truth.x_m - pv.position.east_m) < 0.5
            assert abs(truth.relative_alt_m - 6.0) < 0.3
            assert await bounded(offboard.is_active())
            await bounded(offboard.stop())
            await first(d.telemetry.subscribe_flight_mode, lambda m: m == FlightMode.HOLD, 3, "HOLD after stop")
            await bounded(d.action.land())
            await first(d.telemetry.subscribe_armed, lambda armed: not armed, 20, "landed and disarmed")
            assert abs(fleet.state(1).y_m - 10.0) < 0.5  # landed where offboard left it
