"""Judgements of one UAV from its telemetry: is its link usable, has it arrived, is it stuck.

MAVSDK already waits 3 s without HEARTBEAT before it reports a link lost, and flaps under load;
we add a grace on top, so a flap shorter than `LINK_GRACE_WALL_S` never takes a UAV out of the
pool. Link rules are in wall seconds (they guard against the radio); mission rules (progress)
are in mission seconds (they guard the mission).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .observations import Telemetry

__all__ = [
    "link_verdict", "arrived", "ProgressWatch", "LINK_GRACE_WALL_S", "STALE_WALL_S",
    "FRESH_FIX_WALL_S", "NO_PROGRESS_S", "PROGRESS_STEP_M", "LINK_REASONS", "at_layer", "implausible_fix",
    "MAX_SPEED_M_S",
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


MAX_SPEED_M_S = 40.0  # twice what an IRIS-class quadcopter can fly: faster is a bad fix, not flight
JUMP_SLACK_M = 50.0  # GPS noise and a late first fix
REANCHOR_S = 10.0  # mission s of refused fixes after which a new position is believed again


def implausible_fix(lat_deg: float, lon_deg: float, alt_amsl_m: float, t_s: float,
                    last: tuple[float, float, float, float] | None) -> str | None:
    """Why a position fix is not to be believed, or None. `last` is the last believed fix
    (lat, lon, alt, t_s); times in mission seconds. A fix far from it after `REANCHOR_S` of
    refusals is believed again (the vehicle is where it says; our anchor was the bad one)."""
    if not all(math.isfinite(v) for v in (lat_deg, lon_deg, alt_amsl_m)):
        return "non-finite"
    if not (-90.0 <= lat_deg <= 90.0 and -180.0 <= lon_deg <= 180.0):
        return f"latitude/longitude ({lat_deg}, {lon_deg}) out of range"
    if not -500.0 <= alt_amsl_m <= 10_000.0:
        return f"altitude {alt_amsl_m} m AMSL out of range"
    if last is None:
        return None
    lat0, lon0, alt0, t0 = last
    dt = max(t_s - t0, 0.0)
    if dt >= REANCHOR_S:
        return None
    d = _ground_distance_m(lat0, lon0, lat_deg, lon_deg)
    if math.hypot(d, alt_amsl_m - alt0) > MAX_SPEED_M_S * dt + JUMP_SLACK_M:
        return f"moved {d:.0f} m in {dt:.1f} s"
    return None


def _ground_distance_m(lat0: float, lon0: float, lat1: float, lon1: float) -> float:
    """Great-circle distance on the mean Earth sphere (good to 0.5 %: a plausibility bound)."""
    p0, p1 = math.radians(lat0), math.radians(lat1)
    a = math.sin((p1 - p0) / 2) ** 2 + math.cos(p0) * math.cos(p1) * math.sin(math.radians(lon1 - lon0) / 2) ** 2
    return 2 * 6_371_008.8 * math.asin(min(1.0, math.sqrt(a)))
