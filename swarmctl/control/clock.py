"""Injectable time. The controller measures mission time (round timeouts, task durations, log
timestamps) on a Clock, so the same code runs at the stub's speed factor 1 or 20: a
`ScaledClock(f)` runs f mission seconds per wall second. Network timeouts (MAVSDK's 3 s link
loss, 2 s command retries) stay in wall seconds: they belong to the link, not the mission.

Every wait of the shell goes through its clock (`sleep` in mission seconds, `sleep_wall` in
wall seconds), so a `ManualClock` drives the whole controller in tests without sleeping on a
real clock: time moves only when every task is waiting on it.
"""

from __future__ import annotations

import asyncio
import contextlib
import heapq
import itertools
import time
from collections.abc import AsyncIterator
from typing import Protocol

__all__ = ["Clock", "WallClock", "ScaledClock", "ManualClock"]


class Clock(Protocol):
    speed_factor: float

    def now_s(self) -> float:
        """Mission seconds since the clock started."""
        ...

    def wall_s(self) -> float:
        """Wall seconds since the clock started (link timeouts are measured on this)."""
        ...

    async def sleep(self, mission_s: float) -> None: ...

    async def sleep_wall(self, wall_s: float) -> None: ...


class ScaledClock:
    def __init__(self, speed_factor: float = 1.0):
        if not speed_factor > 0:
            raise ValueError("speed_factor must be > 0")
        self.speed_factor = float(speed_factor)
        self._t0 = time.monotonic()

    def now_s(self) -> float:
        """Mission seconds since this clock was made."""
        return (time.monotonic() - self._t0) * self.speed_factor

    def wall_s(self) -> float:
        return time.monotonic() - self._t0

    async def sleep(self, mission_s: float) -> None:
        await asyncio.sleep(max(0.0, mission_s) / self.speed_factor)

    async def sleep_wall(self, wall_s: float) -> None:
        await asyncio.sleep(max(0.0, wall_s))


class WallClock(ScaledClock):
    def __init__(self) -> None:
        super().__init__(1.0)


class ManualClock:
    """Simulated time for tests: `sleep*` waits until `advance()` (or `running()`) moves the
    clock past the waiter's deadline. Deterministic: waiters wake in deadline order, ties in
    the order they started waiting."""

    IDLE_YIELDS = 50  # loop turns with nothing to do before time may jump

    def __init__(self, speed_factor: float = 1.0, start_wall_s: float = 0.0):
        if not speed_factor > 0:
            raise ValueError("speed_factor must be > 0")
        self.speed_factor = float(speed_factor)
        self._wall = float(start_wall_s)
        self._waiters: list[tuple[float, int, asyncio.Future[None]]] = []
        self._seq = itertools.count()

    def now_s(self) -> float:
        return self._wall * self.speed_factor

    def wall_s(self) -> float:
        return self._wall

    async def sleep(self, mission_s: float) -> None:
        await self.sleep_wall(max(0.0, mission_s) / self.speed_factor)

    async def sleep_wall(self, wall_s: float) -> None:
        if wall_s <= 0:
            await asyncio.sleep(0)
            return
        fut: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        heapq.heappush(self._waiters, (self._wall + wall_s, next(self._seq), fut))
        await fut

    def advance(self, wall_s: float) -> None:
        """Move time forward by `wall_s`, waking every waiter due by then."""
        self._advance_to(self._wall + max(0.0, wall_s))

    def _advance_to(self, wall_s: float) -> None:
        while self._waiters and self._waiters[0][0] <= wall_s:
            deadline, _, fut = heapq.heappop(self._waiters)
            self._wall = max(self._wall, deadline)
            if not fut.done():
                fut.set_result(None)
        self._wall = max(self._wall, wall_s)

    @contextlib.asynccontextmanager
    async def running(self, *, limit_wall_s: float = 1e6) -> AsyncIterator[ManualClock]:
        """While inside, time jumps to the next waiter's deadline whenever the event loop has
        nothing else to do (so sleeps cost no real time). Past `limit_wall_s` of simulated
        time it raises instead of letting a broken test spin for ever."""

        async def drive() -> None:
            while True:
                for _ in range(self.IDLE_YIELDS):
                    await asyncio.sleep(0)
                if self._waiters:
                    if self._waiters[0][0] > limit_wall_s:
                        # wake everyone with the error: a waiting test fails instead of hanging
                        err = TimeoutError(f"ManualClock: still waiting after {limit_wall_s} simulated s")
                        for _, _, fut in self._waiters:
                            if not fut.done():
                                fut.set_exception(err)
                        self._waiters.clear()
                        return
                    self._advance_to(self._waiters[0][0])

        driver = asyncio.create_task(drive(), name="manual-clock")
        try:
            yield self
        finally:
            driver.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await driver
