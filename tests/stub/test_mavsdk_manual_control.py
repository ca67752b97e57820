"""Our own joystick program through the real mavsdk manual_control plugin: sticks fly POSCTL, and
without sticks the switch is refused and the loss is NAV_RCL_ACT, as on PX4."""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator

import pytest
from mavsdk.asyncio.plugins.manual_control import ManualControlAsync, ManualControlError
from mavsdk.asyncio.plugins.telemetry import FlightMode

from sitl_stub.pytest_plugin import StubFactory
from tests.stub.mavsdk_helpers import bounded, first, ground_station, take_off_to_hold

SPEED_FACTOR = 4.0


class Joystick:
    """Sends the current stick position at 10 Hz, as a joystick program does."""

    def __init__(self, manual: ManualControlAsync) -> None:
        self.manual = manual
        self.axes = (0.0, 0.0, 0.5, 0.0)  # x forward, y right, z throttle [0, 1], r yaw

    async def run(self) -> None:
        while True:
            await self.manual.set_manual_control_input(*self.axes)
            await asyncio.sleep(0.1)


@contextlib.asynccontextmanager
async def joystick(manual: ManualControlAsync) -> AsyncIterator[Joystick]:
    stick = Joystick(manual)
    task = asyncio.ensure_future(stick.run())
    try:
        yield stick
    finally:
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task


async def test_mavsdk_position_control_flies_the_sticks(px4_stub: StubFactory) -> None:
    stub = px4_stub(speed_factor=SPEED_FACTOR, params={"MIS_TAKEOFF_ALT": 5.0, "COM_FAIL_ACT_T": 0.0})
    async with ground_station(stub.ports) as (_, drones):
        d = drones[1]
        manual = ManualControlAsync(d.system)
        await take_off_to_hold(d)
        with pytest.raises(ManualControlError):  # armed without sticks: TEMPORARILY_REJECTED
            await bounded(manual.start_position_control())
        assert stub.state(1).mode.name == "HOLD"
        async with joystick(manual) as stick:
            await asyncio.sleep(0.3)
            await bounded(manual.start_position_control())
            await first(d.telemetry.subscribe_flight_mode, lambda m: m == FlightMode.POSCTL, 5, "POSCTL")
            start = stub.state(1)
            stick.axes = (0.0, 0.0, 1.0, 0.0)  # full throttle: climb at MPC_Z_VEL_MAX_UP
            await asyncio.sleep(1.0)
            stick.axes = (0.0, 0.0, 0.5, 0.0)
            await asyncio.sleep(0.5)
            climbed = stub.state(1)
            assert climbed.relative_alt_m > start.relative_alt_m + 4.0
            stick.axes = (1.0, 0.0, 0.5, 0.0)  # full forward; the nose points north
            await asyncio.sleep(1.0)
            stick.axes = (0.0, 0.0, 0.5, 0.0)
            await asyncio.sleep(1.0)
            moved = stub.state(1)
            assert moved.y_m - climbed.y_m > 10.0 and abs(moved.x_m - climbed.x_m) < 1.0
            assert abs(moved.relative_alt_m - climbed.relative_alt_m) < 0.5
            assert moved.mode.name == "POSCTL"
        # The joystick stopped: COM_RC_LOSS_T later NAV_RCL_ACT (2, Return) takes over.
        await first(d.telemetry.subscribe_flight_mode, lambda m: m == FlightMode.RETURN_TO_LAUNCH, 5, "RTL")
        assert stub.state(1).mode.name == "RTL"
