"""The steps every 3.x flow shares: say what it saw, wait on telemetry, connect, take off.

Imported by the flow modules beside it, which run with an interpreter that has `mavsdk<4`.
"""

from __future__ import annotations

import asyncio
import contextvars
import json
import math
import time
from collections.abc import AsyncIterator, Callable
from typing import Any, TypeVar

from mavsdk import System  # type: ignore[import-not-found]

T = TypeVar("T")
STEP_TIMEOUT_S = 60.0
EARTH_RADIUS_M = 6371008.8
FLOW_NAME: contextvars.ContextVar[str] = contextvars.ContextVar("flow", default="")


def say(**fields: Any) -> None:
    """One JSON line: the flow's name, the monotonic time (the test lines it up with the vehicle's
    true state, sampled on the same clock) and what the flow saw."""
    print(json.dumps({"flow": FLOW_NAME.get(), "t_s": time.monotonic(), **fields}), flush=True)


async def first(stream: AsyncIterator[T], predicate: Callable[[T], bool], what: str,
                timeout_s: float = STEP_TIMEOUT_S) -> T:
    async def scan() -> T:
        async for value in stream:
            if predicate(value):
                return value
        raise RuntimeError(f"stream ended before {what}")

    try:
        return await asyncio.wait_for(scan(), timeout_s)
    except TimeoutError:
        raise RuntimeError(f"timed out waiting for {what}") from None


async def connect(udp_port: int, grpc_port: int) -> Any:
    drone = System(port=grpc_port)
    await drone.connect(system_address=f"udpin://0.0.0.0:{udp_port}")
    await first(drone.core.connection_state(), lambda s: s.is_connected, "connected")
    await first(drone.telemetry.health(), lambda h: h.is_global_position_ok and h.is_home_position_ok, "health")
    return drone


async def take_off(drone: Any, altitude_m: float | None = None) -> None:
    if altitude_m is not None:
        await drone.action.set_takeoff_altitude(altitude_m)
    await drone.action.arm()
    await drone.action.takeoff()
    await first(drone.telemetry.in_air(), bool, "in air")
    await first(drone.telemetry.flight_mode(), lambda m: m.name == "HOLD", "hold after takeoff")


async def land(drone: Any) -> None:
    await drone.action.land()
    await first(drone.telemetry.armed(), lambda armed: not armed, "disarmed after landing")


async def still(drone: Any, what: str, below_m_s: float = 0.1) -> None:
    await first(drone.telemetry.velocity_ned(),
                lambda v: math.hypot(v.north_m_s, v.east_m_s, v.down_m_s) < below_m_s, what)


def offset_deg(lat_deg: float, lon_deg: float, north_m: float, east_m: float) -> tuple[float, float]:
    """A point north_m / east_m away on a sphere."""
    return (lat_deg + math.degrees(north_m / EARTH_RADIUS_M),
            lon_deg + math.degrees(east_m / (EARTH_RADIUS_M * math.cos(math.radians(lat_deg)))))


def north_east_m(lat_deg: float, lon_deg: float, from_lat_deg: float, from_lon_deg: float) -> tuple[float, float]:
    """How far north and east (lat_deg, lon_deg) lies from (from_lat_deg, from_lon_deg)."""
    return (math.radians(lat_deg - from_lat_deg) * EARTH_RADIUS_M,
            math.radians(lon_deg - from_lon_deg) * EARTH_RADIUS_M * math.cos(math.radians(from_lat_deg)))


def turned_deg(previous_deg: float, now_deg: float) -> float:
    """The signed turn from one heading to the next, -180..180."""
    return (now_deg - previous_deg + 180.0) % 360.0 - 180.0
