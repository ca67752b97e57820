"""Two clocks for one vehicle: wall time for the MAVLink link, scaled time for the world.

PX4 SITL with PX4_SIM_SPEED_FACTOR runs its physics faster than real time, but a ground station
still sends HEARTBEATs at 1 Hz of wall time, and MAVSDK's timeouts (3 s link, 2 s command) are
wall-clock too. So link-related timing (heartbeat emission, data-link-loss detection, command
retransmission windows) reads `wall_s()`, and everything physical (motion, battery, failsafe
delays, auto-disarm, fault schedules) reads `sim_s()`.
"""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    def wall_s(self) -> float: ...

    def sim_s(self) -> float: ...


class ScaledClock:
    """Monotonic wall time; sim time runs `speed_factor` times faster from the moment of creation."""

    def __init__(self, speed_factor: float = 1.0) -> None:
        if not speed_factor > 0:
            raise ValueError(f"speed_factor must be > 0, got {speed_factor!r}")
        self.speed_factor = speed_factor
        self._start_wall_s = time.monotonic()

    def wall_s(self) -> float:
        return time.monotonic()

    def sim_s(self) -> float:
        return (time.monotonic() - self._start_wall_s) * self.speed_factor

    def restart(self) -> None:
        """Make sim time 0 now (a fleet's mission time counts from its start, not its creation)."""
        self._start_wall_s = time.monotonic()


class FakeClock:
    """A clock that moves only when told to, for tests of the vehicle's brain without sockets."""

    def __init__(self, speed_factor: float = 1.0) -> None:
        self.speed_factor = speed_factor
        self._wall_s = 0.0

    def wall_s(self) -> float:
        return self._wall_s

    def sim_s(self) -> float:
        return self._wall_s * self.speed_factor

    def advance(self, wall_dt_s: float) -> None:
        self._wall_s += wall_dt_s
