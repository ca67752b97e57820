"""3.x flows that fly: offboard in the body frame and by attitude, the sticks, an orbit, a failure
in the air and following a target. Each makes the calls of the MAVSDK-Python example of its name
(our own code, written from the 3.x API reference) and waits on telemetry, never on a fixed sleep,
so it takes the same simulated time at any speed factor. What it saw goes out through `say`; the
test holds it against the vehicle's true state at the same moments.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
from collections.abc import AsyncIterator
from typing import Any

from steps import first, land, north_east_m, offset_deg, say, still, take_off, turned_deg


async def _turn_through(headings: AsyncIterator[float], total_deg: float, what: str) -> float:
    """Waits until the headings have turned through total_deg either way; the turn seen."""
    turn = {"last": math.nan, "deg": 0.0}

    def far_enough(heading_deg: float) -> bool:
        if math.isfinite(turn["last"]):
            turn["deg"] += turned_deg(turn["last"], heading_deg)
        turn["last"] = heading_deg
        return abs(turn["deg"]) >= total_deg

    await first(headings, far_enough, what)
    return turn["deg"]


async def _headings(drone: Any) -> AsyncIterator[float]:
    async for heading in drone.telemetry.heading():
        yield heading.heading_deg


async def offboard_velocity_body(drone: Any) -> None:
    from mavsdk.offboard import VelocityBodyYawspeed  # type: ignore[import-not-found]

    await take_off(drone, 5.0)
    await drone.offboard.set_velocity_body(VelocityBodyYawspeed(0.0, 0.0, 0.0, 0.0))
    await drone.offboard.start()
    say(step="circling")
    # 2 m/s forward turning 45 deg/s to the right: a circle of about 2.5 m radius, once round
    await drone.offboard.set_velocity_body(VelocityBodyYawspeed(2.0, 0.0, 0.0, 45.0))
    turn_deg = await _turn_through(_headings(drone), 360.0, "one full turn")
    await drone.offboard.set_velocity_body(VelocityBodyYawspeed(0.0, 0.0, 0.0, 0.0))
    say(step="stopped", turn_deg=turn_deg)
    await drone.offboard.stop()
    await land(drone)
    say(step="landed")


class _Sticks:
    """Sends the stick position at 10 Hz, as a joystick program does: x forward, y right, z
    throttle 0..1 (0.5 holds the height in position control), r yaw."""

    def __init__(self, manual: Any) -> None:
        self.manual = manual
        self.axes = (0.0, 0.0, 0.5, 0.0)

    async def run(self) -> None:
        while True:
            await self.manual.set_manual_control_input(*self.axes)
            await asyncio.sleep(0.1)


async def manual_control(drone: Any) -> None:
    from mavsdk.manual_control import ManualControlError  # type: ignore[import-not-found]

    await take_off(drone, 5.0)
    try:  # no sticks yet: PX4 refuses position control without a manual control input
        await drone.manual_control.start_position_control()
        say(step="no_sticks", result="SUCCESS")
    except ManualControlError as error:
        say(step="no_sticks", result=error._result.result.name)
    sticks = _Sticks(drone.manual_control)
    task = asyncio.ensure_future(sticks.run())
    try:
        await asyncio.sleep(0.3)
        await drone.manual_control.start_position_control()
        await first(drone.telemetry.flight_mode(), lambda m: m.name == "POSCTL", "POSCTL")
        start = await first(drone.telemetry.position(), lambda p: True, "position")
        say(step="posctl")
        sticks.axes = (0.0, 0.0, 1.0, 0.0)  # full throttle: climb
        await first(drone.telemetry.position(),
                    lambda p: p.relative_altitude_m > start.relative_altitude_m + 3.0, "climbed 3 m")
        sticks.axes = (0.0, 0.0, 0.5, 0.0)
        await still(drone, "holding after the climb")
        high = await first(drone.telemetry.position(), lambda p: True, "position")
        say(step="climbed", relative_altitude_m=high.relative_altitude_m)
        sticks.axes = (1.0, 0.0, 0.5, 0.0)  # full forward; the nose points north
        await first(drone.telemetry.position(),
                    lambda p: north_east_m(p.latitude_deg, p.longitude_deg, high.latitude_deg,
                                           high.longitude_deg)[0] > 10.0,
                    "10 m forward")
        sticks.axes = (0.0, 0.0, 0.5, 0.0)
        await still(drone, "holding after the move")
        say(step="moved")
    finally:
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task
    # the sticks are gone: after COM_RC_LOSS_T, NAV_RCL_ACT (Return)
    await first(drone.telemetry.flight_mode(), lambda m: m.name == "RETURN_TO_LAUNCH", "return on stick loss")
    say(step="sticks_lost")


async def offboard_attitude(drone: Any) -> None:
    from mavsdk.offboard import Attitude  # type: ignore[import-not-found]

    hover = await drone.param.get_param_float("MPC_THR_HOVER")
    await take_off(drone, 8.0)
    await still(drone, "settled after takeoff", 0.05)
    await drone.offboard.set_attitude(Attitude(0.0, 0.0, 0.0, hover))
    await drone.offboard.start()
    start = await first(drone.telemetry.position(), lambda p: True, "position")
    say(step="level")
    # rolled 15 deg left with the thrust that keeps the height: the vehicle drifts west
    await drone.offboard.set_attitude(Attitude(-15.0, 0.0, 0.0, hover / math.cos(math.radians(15.0))))
    await first(drone.telemetry.position(),
                lambda p: north_east_m(p.latitude_deg, p.longitude_deg, start.latitude_deg,
                                       start.longitude_deg)[1] < -5.0,
                "5 m west")
    await drone.offboard.set_attitude(Attitude(0.0, 0.0, 0.0, hover))
    say(step="rolled")
    await drone.offboard.stop()
    await land(drone)
    say(step="landed")


async def do_orbit(drone: Any) -> None:
    from mavsdk.action import OrbitYawBehavior  # type: ignore[import-not-found]

    await take_off(drone, 5.0)
    here = await first(drone.telemetry.position(), lambda p: True, "position")
    lat_deg, lon_deg = offset_deg(here.latitude_deg, here.longitude_deg, 8.0, 0.0)
    radius_m = 4.0
    await drone.action.do_orbit(radius_m, 2.0, OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER, lat_deg, lon_deg,
                                here.absolute_altitude_m)

    def off_circle_m(p: Any) -> float:
        return abs(math.hypot(*north_east_m(p.latitude_deg, p.longitude_deg, lat_deg, lon_deg)) - radius_m)

    await first(drone.telemetry.position(), lambda p: off_circle_m(p) < 0.2, "on the circle")
    say(step="on_circle", centre=[lat_deg, lon_deg], radius_m=radius_m)

    async def bearings() -> AsyncIterator[float]:
        async for p in drone.telemetry.position():
            north_m, east_m = north_east_m(p.latitude_deg, p.longitude_deg, lat_deg, lon_deg)
            yield math.degrees(math.atan2(east_m, north_m))

    turn_deg = await _turn_through(bearings(), 360.0, "once round the centre")
    say(step="orbited", turn_deg=turn_deg)


async def failure_injection(drone: Any) -> None:
    from mavsdk.failure import FailureError, FailureType, FailureUnit  # type: ignore[import-not-found]

    await drone.param.set_param_int("SYS_FAILURE_EN", 1)
    await take_off(drone, 5.0)
    await still(drone, "hovering")
    say(step="flying")
    await drone.failure.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, 0)
    say(step="gps_off")
    await first(drone.telemetry.armed(), lambda armed: not armed, "landed and disarmed without GPS")
    say(step="landed")
    try:  # a failure the vehicle does not model
        await drone.failure.inject(FailureUnit.SENSOR_GYRO, FailureType.OFF, 0)
        say(step="gyro_off", result="SUCCESS")
    except FailureError as error:
        say(step="gyro_off", result=error._result.result.name)
    await drone.failure.inject(FailureUnit.SENSOR_GPS, FailureType.OK, 0)
    await first(drone.telemetry.health(), lambda h: h.is_global_position_ok, "GPS back")
    await take_off(drone)
    await still(drone, "hovering again")
    say(step="flying_again")
    await drone.failure.inject(FailureUnit.SYSTEM_MOTOR, FailureType.OFF, 0)
    say(step="motors_off")
    await first(drone.telemetry.armed(), lambda armed: not armed, "fallen and disarmed")
    say(step="fell")


async def follow_me(drone: Any) -> None:
    from mavsdk.follow_me import Config, TargetLocation  # type: ignore[import-not-found]

    home = await first(drone.telemetry.home(), lambda h: True, "home")
    await take_off(drone, 5.0)
    # 8 m above home, 5 m behind the target
    await drone.follow_me.set_config(Config(8.0, 5.0, 0.1, Config.FollowAltitudeMode.CONSTANT, 5.0, 180.0))
    target = {"at": offset_deg(home.latitude_deg, home.longitude_deg, 10.0, 0.0)}

    async def send_target() -> None:  # a ground station sends its position a few times a second
        while True:
            lat_deg, lon_deg = target["at"]
            await drone.follow_me.set_target_location(
                TargetLocation(lat_deg, lon_deg, home.absolute_altitude_m, 0.0, 0.0, 0.0))
            await asyncio.sleep(0.2)

    await drone.follow_me.start()
    # until the plugin has seen the mode, it refuses a target: NOT_ACTIVE
    await first(drone.telemetry.flight_mode(), lambda m: m.name == "FOLLOW_ME", "FOLLOW_ME")
    task = asyncio.ensure_future(send_target())
    try:
        for north_m in (10.0, 20.0, 30.0):  # the target walks north
            target["at"] = offset_deg(home.latitude_deg, home.longitude_deg, north_m, 0.0)
            behind = offset_deg(home.latitude_deg, home.longitude_deg, north_m - 5.0, 0.0)
            await first(drone.telemetry.position(),
                        lambda p, b=behind: math.hypot(*north_east_m(p.latitude_deg, p.longitude_deg, *b)) < 0.5
                        and abs(p.relative_altitude_m - 8.0) < 0.5,
                        f"5 m behind the target at {north_m} m north")
            await still(drone, "held behind the target")
            say(step="behind", target=list(target["at"]), home=[home.latitude_deg, home.longitude_deg])
    finally:  # no target after the stop: the plugin would refuse it (NOT_ACTIVE)
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task
    await drone.follow_me.stop()
    say(step="stopped")


FLOWS = (offboard_velocity_body, manual_control, offboard_attitude, do_orbit, failure_injection, follow_me)
