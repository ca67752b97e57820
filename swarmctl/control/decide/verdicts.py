"""Judgements of one UAV from its telemetry: is its link usable, has it arrived, is it stuck.

MAVSDK already waits 3 s without HEARTBEAT before it reports a link lost, and flaps under load;
we add a grace on top, so a flap shorter than `LINK_GRACE_WALL_S` never takes a UAV out of the
pool. Link rules are in wall seconds (they guard against the radio); mission rules (progress)
are in mission seconds (they guard the mission).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..link import Telemetry

__all__ = [
    "link_verdict", "arrived", "ProgressWatch", "LINK_GRACE_WALL_S", "STALE_WALL_S",
    "FRESH_FIX_WALL_S", "NO_PROGRESS_S", "PROGRESS_STEP_M", "LINK_REASONS", "at_layer",
]

LINK_GRACE_WALL_S = 2.0  # beyond MAVSDK's own 3 s: a lost link lasting this long is real
STALE_WALL_S = 5.0  # position at 10 Hz: 5 s of silence while "connected" is a stuck stream
# (longer than MAVSDK's 3 s link timeout plus our grace: a short flap must not trip it first)
FRESH_FIX_WALL_S = 1.0  # a position older than this (wall) is not evidence of anything
NO_PROGRESS_S = 5.0  # mission seconds without moving PROGRESS_STEP_M towards an unreached node
PROGRESS_STEP_M = 0.5
LINK_REASONS = frozenset({"link_lost", "telemetry_stale", "no_position"})


def link_verdict(tel: Telemetry, now_s: float, speed_factor: float) -> str | None:
    """None when the link is usable, else the reason it is not. Times are mission seconds."""

    def wall(mission_s: float) -> float:
        return mission_s / speed_factor

    if not tel.connected:
        since = tel.connected_t_s if tel.connected_t_s is not None else now_s
        if wall(now_s - since) >= LINK_GRACE_WALL_S:
            return "link_lost"
        return None
    if tel.position_t_s is None:
        return "no_position"
    if wall(now_s - tel.position_t_s) > STALE_WALL_S:
        return "telemetry_stale"
    return None


def arrived(here: tuple[float, float, float] | None, target_xy: tuple[float, float], layer_alt_m: float,
            tolerance_m: float) -> bool:
    """Within `tolerance_m` of the node horizontally and of the layer vertically (plus 0.5 m:
    PX4 holds altitude less tightly than position)."""
    if here is None:
        return False
    x, y, up = here
    d = math.hypot(x - target_xy[0], y - target_xy[1])
    return d <= tolerance_m and abs(up - layer_alt_m) <= tolerance_m + 0.5


@dataclass
class ProgressWatch:
    """Tells a UAV that stopped moving from one still on its way. Only fresh fixes count: a UAV
    we cannot hear is the link verdict's business, and must not look frozen because its last
    position stays the same."""

    limit_s: float  # mission seconds without PROGRESS_STEP_M of movement before it is stuck
    still_xy: tuple[float, float] | None = None
    still_since_s: float = 0.0

    @classmethod
    def for_round(cls, round_timeout_s: float, now_s: float) -> ProgressWatch:
        return cls(max(NO_PROGRESS_S, round_timeout_s / 3), None, now_s)

    def reset(self, now_s: float) -> None:
        self.still_xy, self.still_since_s = None, now_s

    def stuck(self, xy: tuple[float, float] | None, fix_age_wall_s: float | None, now_s: float) -> bool:
        """Feed one observation; True once the UAV has not moved for `limit_s`."""
        if xy is None or fix_age_wall_s is None or fix_age_wall_s > FRESH_FIX_WALL_S:
            self.reset(now_s)
            return False
        if self.still_xy is None or math.hypot(xy[0] - self.still_xy[0], xy[1] - self.still_xy[1]) >= PROGRESS_STEP_M:
            self.still_xy, self.still_since_s = xy, now_s
            return False
        return now_s - self.still_since_s > self.limit_s


def at_layer(tel: Telemetry, layer_alt_m: float, tolerance_m: float) -> bool:
    """Taken off and up at its layer (height above home, which is what take-off climbs to)."""
    return tel.in_air and tel.rel_alt_m is not None and tel.rel_alt_m >= layer_alt_m - tolerance_m
