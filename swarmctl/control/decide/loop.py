"""The round loop's own decisions: when the run is over, and when to give up with nobody to fly."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ...core.vocab import EndReason

__all__ = ["end_reason", "IdleWatch", "IdleLook", "ReachWatch", "unreachable_targets", "NO_UAV_GIVE_UP_S"]

NO_UAV_GIVE_UP_S = 120.0  # mission seconds with nobody to fly before the run ends (reason no_uav)


def end_reason(*, aborted: bool, covered: bool, rounds: int, max_rounds: int, now_s: float,
               max_time_s: float | None) -> EndReason | None:
    """Why the run ends before planning another round, or None to go on. Order matters: an
    abort wins over everything, coverage over the limits."""
    if aborted:
        return "aborted"
    if covered:
        return "covered"
    if rounds >= max_rounds:
        return "round_limit"
    if max_time_s is not None and now_s >= max_time_s:
        return "time_limit"
    return None


@dataclass(frozen=True)
class IdleLook:
    """What one look with nobody to fly decides: give up or wait, and whether this is the
    spell's first look (the wait is logged once, not on every look)."""

    give_up: bool
    first: bool
    ready_in_s: float | None  # until the soonest UAV on a known way back is ready; None: nobody is


@dataclass
class IdleWatch:
    """Rounds in which nobody can fly are not spent: the loop waits for someone to come back.

    A UAV on a known way back to readiness (flying home, landing, on the ground for a swap or a
    charge, climbing back) is waited for however long its logistics take: giving up on it would
    end a patrol every time the whole fleet rotates through the base at once. Only when nobody
    is on such a way (lost, crashed, released) does the run end (no_uav), after `give_up_s` of
    that without a break: a link that drops for a moment (a real PX4 reboots on a battery swap)
    must not end it either."""

    give_up_s: float = NO_UAV_GIVE_UP_S
    since_s: float | None = None  # this spell's first look
    unknown_since_s: float | None = None  # since when nobody has been on a known way back

    def nobody(self, now_s: float, ready_in_s: float | None = None) -> IdleLook:
        """Nobody can fly now; `ready_in_s`: until the soonest UAV on a known way back is ready
        (None: nobody is on one)."""
        first = self.since_s is None
        if first:
            self.since_s = now_s
        if ready_in_s is not None:
            self.unknown_since_s = None
            return IdleLook(False, first, max(ready_in_s, 0.0))
        if self.unknown_since_s is None:
            self.unknown_since_s = now_s
        return IdleLook(now_s - self.unknown_since_s >= self.give_up_s, first, None)

    def somebody(self) -> None:
        self.since_s = self.unknown_since_s = None


def unreachable_targets(hop_from_base: npt.NDArray[np.int64], counts: npt.NDArray[np.int64],
                        targets: npt.NDArray[np.bool_], min_visits: int, pool_size: int) -> list[int]:
    """Coverage targets still short of `min_visits` that a chain of `pool_size` UAVs cannot reach
    (more hops from the base than UAVs): the goal cannot be met until someone comes back."""
    short = targets & (counts < min_visits) & (hop_from_base > pool_size)
    return [int(n) for n in np.flatnonzero(short)]


@dataclass
class ReachWatch:
    """How long the goal has been out of reach; the run ends (reason unreachable) after
    `wait_s` of it without a break."""

    wait_s: float
    since_s: float | None = None

    def observe(self, now_s: float, unreachable: bool) -> bool:
        """Feed one look; True when it is time to give up."""
        if not unreachable:
            self.since_s = None
            return False
        if self.since_s is None:
            self.since_s = now_s
        return now_s - self.since_s >= self.wait_s
