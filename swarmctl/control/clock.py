"""Injectable time. The controller measures mission time (round timeouts, task durations, log
timestamps) on a Clock, so the same code runs at the stub's speed factor 1 or 20: a
`ScaledClock(f)` runs f mission seconds per wall second. Network timeouts (MAVSDK's 3 s link
loss, 2 s command retries) stay in wall seconds: they belong to the link, not the mission.
"""

from __future__ import annotations

import asyncio
import time
from typing import Protocol

__all__ = ["Clock", "WallClock", "ScaledClock"]


class Clock(Protocol):
    speed_factor: float

    def now_s(self) -> float: ...

    async def sleep(self, mission_s: float) -> None: ...


class ScaledClock:
    def __init__(self, speed_factor: float = 1.0):
        if not speed_factor > 0:
            raise ValueError("speed_factor must be > 0")
        self.speed_factor = float(speed_factor)
        self._t0 = time.monotonic()

    def now_s(self) -> float:
        """Mission seconds since this clock was made."""
        return (time.monotonic() - self._t0) * self.speed_factor

    async def sleep(self, mission_s: float) -> None:
        await asyncio.sleep(max(0.0, mission_s) / self.speed_factor)

    def wall_s(self, mission_s: float) -> float:
        return mission_s / self.speed_factor


class WallClock(ScaledClock):
    def __init__(self) -> None:
        super().__init__(1.0)
