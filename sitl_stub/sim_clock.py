"""A running fleet's simulated time, and waits measured in it, for synchronous and async tests.

A test that says "wait 30 simulated seconds" or "within 120 simulated seconds" means the same
thing at any speed factor; the conversion to wall time lives here and nowhere in the test.
Mind that a few things in the stub run on wall time whatever the speed factor (HEARTBEATs, the
data-link-loss timeout COM_DL_LOSS_T, MAVSDK's own timeouts: see clock.py), so at speed factor
10 a link-loss failsafe takes COM_DL_LOSS_T * 10 simulated seconds to trigger.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable

from .clock import ScaledClock

POLL_WALL_S = 0.02  # how often a wait looks at its predicate


class SimClock:
    def __init__(self, clock: ScaledClock, poll_wall_s: float = POLL_WALL_S) -> None:
        self._clock = clock
        self._poll_wall_s = poll_wall_s

    @property
    def speed_factor(self) -> float:
        return self._clock.speed_factor

    def now_s(self) -> float:
        """Simulated seconds since the fleet started (the clock scheduled faults' at_s count in)."""
        return self._clock.sim_s()

    def wall_s_for(self, sim_s: float) -> float:
        """How many wall seconds `sim_s` simulated seconds take."""
        return sim_s / self._clock.speed_factor

    # ----- plain waits ----------------------------------------------------------------------

    async def sleep(self, sim_s: float) -> None:
        """Wait `sim_s` simulated seconds without blocking the event loop."""
        end_s = self.now_s() + sim_s
        while (left_s := end_s - self.now_s()) > 0:
            await asyncio.sleep(self.wall_s_for(left_s))

    def wait(self, sim_s: float) -> None:
        """Block the calling thread for `sim_s` simulated seconds (the vehicles keep flying)."""
        end_s = self.now_s() + sim_s
        while (left_s := end_s - self.now_s()) > 0:
            time.sleep(self.wall_s_for(left_s))

    # ----- waits for a condition ------------------------------------------------------------

    async def until(self, predicate: Callable[[], object], timeout_s: float, what: str = "") -> float:
        """Wait until predicate() is true; the simulated seconds it took. AssertionError after
        `timeout_s` simulated seconds (naming `what`, or the predicate)."""
        start_s = self.now_s()
        while not predicate():
            self._check(start_s, timeout_s, what, predicate)
            await asyncio.sleep(self._poll_wall_s)
        return self.now_s() - start_s

    def wait_until(self, predicate: Callable[[], object], timeout_s: float, what: str = "") -> float:
        """until() for synchronous tests: blocks the calling thread while it polls."""
        start_s = self.now_s()
        while not predicate():
            self._check(start_s, timeout_s, what, predicate)
            time.sleep(self._poll_wall_s)
        return self.now_s() - start_s

    def _check(self, start_s: float, timeout_s: float, what: str, predicate: Callable[[], object]) -> None:
        if self.now_s() - start_s > timeout_s:
            name = what or getattr(predicate, "__qualname__", repr(predicate))
            raise AssertionError(
                f"not reached within {timeout_s:g} simulated s ({self.wall_s_for(timeout_s):g} wall s at speed "
                f"factor {self.speed_factor:g}): {name}"
            )
