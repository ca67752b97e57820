"""Our own small programs for the MAVSDK-Python 3.x (gRPC) API, one per official example flow.

Run by `tests/stub/test_mavsdk3_examples.py` with an interpreter that has `mavsdk<4` (never the
test environment's mavsdk 4): `python flows.py FLOW UDP_PORT GRPC_PORT [FLOW UDP_PORT GRPC_PORT ...]`
runs the flows at once, each against its own vehicle (UDP_PORT) through its own mavsdk_server
(GRPC_PORT). Each flow makes the same API calls, in the same order, as the MAVSDK-Python example
of its name, but waits on telemetry instead of fixed sleeps, and prints one JSON object per line
of what it saw (`steps.say`: its name, the monotonic time, the step), for the test to compare
with the vehicle's true state; its last line is step "done", or step "failed" with the error.
Exit code 0 when every flow ran to its end.
"""

from __future__ import annotations

import asyncio
import math
import os
import sys
import traceback
from typing import Any

import flight_flows
import ground_flows
from steps import FLOW_NAME, connect, first, say, take_off


async def takeoff_and_land(drone: Any) -> None:
    await take_off(drone)
    top = await first(drone.telemetry.position(), lambda p: True, "position")
    say(step="hovering", relative_altitude_m=top.relative_altitude_m)
    await drone.action.land()
    await first(drone.telemetry.armed(), lambda armed: not armed, "disarmed after landing")
    say(step="landed")


async def goto(drone: Any) -> None:
    home = await first(drone.telemetry.home(), lambda h: True, "home")
    await take_off(drone)
    lat_deg, lon_deg = home.latitude_deg + 20.0 / 111_195.0, home.longitude_deg
    alt_amsl_m = home.absolute_altitude_m + 10.0
    await drone.action.goto_location(lat_deg, lon_deg, alt_amsl_m, 0.0)
    near = await first(drone.telemetry.position(),
                       lambda p: abs(p.latitude_deg - lat_deg) < 5e-6 and abs(p.absolute_altitude_m - alt_amsl_m) < 0.5,
                       "arrival")
    say(step="arrived", target=[lat_deg, lon_deg, alt_amsl_m], reported=[near.latitude_deg, near.longitude_deg])


async def mission(drone: Any) -> None:
    from mavsdk.mission import MissionItem, MissionPlan  # type: ignore[import-not-found]

    home = await first(drone.telemetry.home(), lambda h: True, "home")
    nan = float("nan")
    offsets_m = [(30.0, 0.0), (30.0, -30.0), (0.0, -30.0)]
    points = [(home.latitude_deg + north / 111_195.0,
               home.longitude_deg + east / (111_195.0 * math.cos(math.radians(home.latitude_deg))))
              for north, east in offsets_m]
    items = [MissionItem(lat, lon, 10.0, 10.0, True, nan, nan, MissionItem.CameraAction.NONE, nan, nan, nan, nan, nan,
                         MissionItem.VehicleAction.NONE) for lat, lon in points]
    await drone.mission.set_return_to_launch_after_mission(True)
    await drone.mission.upload_mission(MissionPlan(items))
    say(step="uploaded", points=points)
    await drone.action.arm()
    await drone.mission.start_mission()
    await first(drone.telemetry.in_air(), bool, "in air")
    progress = await first(drone.mission.mission_progress(), lambda p: p.current == p.total, "mission progress")
    say(step="progress", current=progress.current, total=progress.total)
    await first(drone.telemetry.in_air(), lambda in_air: not in_air, "landed after the return")
    say(step="landed")


async def offboard_position_ned(drone: Any) -> None:
    from mavsdk.offboard import PositionNedYaw  # type: ignore[import-not-found]

    await drone.action.arm()
    await drone.offboard.set_position_ned(PositionNedYaw(0.0, 0.0, 0.0, 0.0))
    await drone.offboard.start()
    for north_m, east_m, down_m, yaw_deg in [(0.0, 0.0, -5.0, 0.0), (5.0, 0.0, -5.0, 90.0), (5.0, 10.0, -5.0, 90.0)]:
        await drone.offboard.set_position_ned(PositionNedYaw(north_m, east_m, down_m, yaw_deg))
        there = await first(drone.telemetry.position_velocity_ned(),
                            lambda pv, n=north_m, e=east_m, d=down_m: math.dist(
                                (pv.position.north_m, pv.position.east_m, pv.position.down_m), (n, e, d)) < 0.3,
                            f"offboard setpoint {north_m, east_m, down_m}")
        say(step="reached", setpoint=[north_m, east_m, down_m, yaw_deg],
            reported=[there.position.north_m, there.position.east_m, there.position.down_m])
    await drone.offboard.stop()
    mode = await first(drone.telemetry.flight_mode(), lambda m: m.name != "OFFBOARD", "a mode after offboard")
    say(step="stopped", mode=mode.name)


async def telemetry(drone: Any) -> None:
    battery = await first(drone.telemetry.battery(), lambda b: True, "battery")
    gps = await first(drone.telemetry.gps_info(), lambda g: True, "gps info")
    in_air = await first(drone.telemetry.in_air(), lambda a: True, "in air")
    position = await first(drone.telemetry.position(), lambda p: True, "position")
    say(step="telemetry", battery_remaining_percent=battery.remaining_percent, num_satellites=gps.num_satellites,
        fix_type=gps.fix_type.name, in_air=in_air, latitude_deg=position.latitude_deg,
        longitude_deg=position.longitude_deg, absolute_altitude_m=position.absolute_altitude_m)


async def param_read(drone: Any) -> None:
    params = await drone.param.get_all_params()
    say(step="all", int_count=len(params.int_params), float_count=len(params.float_params),
        names=sorted([p.name for p in params.int_params] + [p.name for p in params.float_params]))
    say(step="one", SYS_AUTOSTART=await drone.param.get_param_int("SYS_AUTOSTART"),
        MPC_XY_VEL_MAX=await drone.param.get_param_float("MPC_XY_VEL_MAX"))


FLOWS = {f.__name__: f for f in (takeoff_and_land, goto, mission, offboard_position_ned, telemetry, param_read,
                                 *flight_flows.FLOWS, *ground_flows.FLOWS)}


async def run(flow: str, udp_port: int, grpc_port: int, drones: list[Any]) -> bool:
    FLOW_NAME.set(flow)  # the task's own copy of the context: every line it says carries its name
    try:
        drones.append(drone := await connect(udp_port, grpc_port))
        await FLOWS[flow](drone)
    except Exception as error:  # noqa: BLE001 - reported; the other flows go on
        say(step="failed", error=repr(error), traceback=traceback.format_exc())
        return False
    say(step="done")
    return True


async def main(args: list[str]) -> bool:
    triples = [(args[i], int(args[i + 1]), int(args[i + 2])) for i in range(0, len(args), 3)]
    # every flow keeps its connection until all have ended: a vehicle whose ground station went
    # silent would fly its data-link-loss failsafe
    drones: list[Any] = []
    ok = all(await asyncio.gather(*(run(*triple, drones) for triple in triples)))
    for drone in drones:
        drone._stop_mavsdk_server()  # the System's own way; its __del__ does the same
    return ok


if __name__ == "__main__":
    ok = asyncio.run(main(sys.argv[1:]))
    sys.stdout.flush()
    # at once: after a failed flow the interpreter's shutdown can wait on gRPC for minutes
    os._exit(0 if ok else 1)
