"""Shared helpers for tests that fly the stub with the real mavsdk package over UDP loopback.

One Mavsdk instance per test, one udpin connection per vehicle, and every await bounded by a
timeout so a broken stub fails fast instead of hanging.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import math
import time
from collections.abc import AsyncIterator, Awaitable, Callable
from dataclasses import dataclass
from typing import TypeVar

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync

T = TypeVar("T")
EARTH_RADIUS_M = 6371008.8


class Drone:
    def __init__(self, sysid: int, system: object) -> None:
        self.sysid = sysid
        self.system = system
        self.action = ActionAsync(system)
        self.telemetry = TelemetryAsync(system)
        self.param = ParamAsync(system)


@dataclass
class GroundStation:
    mavsdk: Mavsdk
    drones: dict[int, Drone]
    handles: dict[int, object]  # port -> connection handle, for remove_connection()

    def __iter__(self):  # type: ignore[no-untyped-def]
        # `async with ground_station(...) as (mavsdk, drones)` keeps working.
        return iter((self.mavsdk, self.drones))


@contextlib.asynccontextmanager
async def ground_station(
    ports: list[int], expect: int | None = None, timeout_s: float = 5.0
) -> AsyncIterator[GroundStation]:
    """A Mavsdk instance with one udpin connection per port; yields once `expect` systems are found."""
    loop = asyncio.get_running_loop()
    # MAVSDK's blocking calls run in the default executor: size it to the fleet (see the notes).
    loop.set_default_executor(concurrent.futures.ThreadPoolExecutor(max_workers=max(16, 4 * len(ports))))
    mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        handles = {}
        for port in ports:
            handles[port] = await asyncio.wait_for(mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}"), 5.0)
        wanted = len(ports) if expect is None else expect
        drones = await asyncio.wait_for(_discover(mavsdk, wanted), timeout_s)
        yield GroundStation(mavsdk, drones, handles)
    finally:
        mavsdk.destroy()


async def _discover(drone: Mavsdk, wanted: int) -> dict[int, Drone]:
    while True:
        systems = await drone.get_systems()
        found = {}
        for system in systems:
            if await system.is_connected():
                found[await system.get_system_id()] = system
        if len(found) >= wanted:
            return {sysid: Drone(sysid, system) for sysid, system in found.items()}
        await asyncio.sleep(0.05)


async def wait_until(predicate: Callable[[], bool], timeout_s: float, what: str, poll_s: float = 0.05) -> float:
    """Poll `predicate` until true; return the wall seconds it took; fail with `what` on timeout."""
    start_s = time.monotonic()
    while not predicate():
        if time.monotonic() - start_s > timeout_s:
            raise AssertionError(f"timed out after {timeout_s} s waiting for: {what}")
        await asyncio.sleep(poll_s)
    return time.monotonic() - start_s


async def first(stream: Callable[[], object], predicate: Callable[[T], bool], timeout_s: float, what: str) -> T:
    """The first item of a mavsdk subscription that satisfies `predicate`, within `timeout_s`."""

    async def scan() -> T:
        async for item in stream():  # type: ignore[attr-defined]
            if predicate(item):
                return item
        raise AssertionError(f"stream ended before: {what}")

    try:
        return await asyncio.wait_for(scan(), timeout_s)
    except TimeoutError:
        raise AssertionError(f"timed out after {timeout_s} s waiting for: {what}") from None


async def bounded(awaitable: Awaitable[T], timeout_s: float = 10.0) -> T:
    return await asyncio.wait_for(awaitable, timeout_s)


def distance_m(lat1_deg: float, lon1_deg: float, lat2_deg: float, lon2_deg: float) -> float:
    """Haversine distance: independent of the stub's own geo code."""
    p1, p2 = math.radians(lat1_deg), math.radians(lat2_deg)
    dp, dl = p2 - p1, math.radians(lon2_deg - lon1_deg)
    a = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * EARTH_RADIUS_M * math.asin(math.sqrt(a))


def offset_deg(lat_deg: float, lon_deg: float, north_m: float, east_m: float) -> tuple[float, float]:
    """A point north_m / east_m away on a sphere (again independent of the stub's geo code)."""
    dlat = math.degrees(north_m / EARTH_RADIUS_M)
    dlon = math.degrees(east_m / (EARTH_RADIUS_M * math.cos(math.radians(lat_deg))))
    return lat_deg + dlat, lon_deg + dlon


class Stopwatch:
    """Prints how long each step of a scenario took (shown by pytest on failure)."""

    def __init__(self) -> None:
        self._start_s = time.monotonic()

    def mark(self, what: str) -> None:
        print(f"[{time.monotonic() - self._start_s:7.2f} s] {what}")


async def take_off_to_hold(d: Drone) -> None:
    """Arm, take off, and wait for the HOLD that PX4 switches to once the take-off is done."""
    await bounded(d.action.arm())
    await bounded(d.action.takeoff())
    await first(d.telemetry.subscribe_flight_mode, lambda m: m == FlightMode.HOLD, 20, "takeoff done")
