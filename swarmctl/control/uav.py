"""One UAV as the controller sees it: its link, its altitude layer, and the judgement of its health.

The judgement is pure (time in, verdict out) so it is tested without sockets. MAVSDK already
waits 3 s without HEARTBEAT before it reports a link lost, and flaps under load; we add a
grace on top, so a flap shorter than `LINK_GRACE_WALL_S` never takes a UAV out of the pool.
"""

from __future__ import annotations

from dataclasses import dataclass

from .link import Telemetry, UavLink

__all__ = ["UavRuntime", "link_verdict", "LINK_GRACE_WALL_S", "STALE_WALL_S", "REJOIN_COOLDOWN_S"]

LINK_GRACE_WALL_S = 2.0  # beyond MAVSDK's own 3 s: a lost link lasting this long is real
# a UAV taken out for refusing commands or not moving is not trusted again at once: without a
# pause it would rejoin, fail the same way and flap in and out of the pool every round
REJOIN_COOLDOWN_S = 30.0  # mission seconds
STALE_WALL_S = 5.0  # position at 10 Hz: 5 s of silence while "connected" is a stuck stream
# (longer than MAVSDK's 3 s link timeout plus our grace: a short flap must not trip it first)


def link_verdict(tel: Telemetry, now_s: float, speed_factor: float) -> str | None:
    """None when the link is usable, else the reason it is not. Times are mission seconds."""
    wall = lambda mission_s: mission_s / speed_factor  # noqa: E731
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


@dataclass
class UavRuntime:
    uav: str
    sysid: int
    layer: int  # 0-based altitude layer (mission order)
    layer_alt_m: float  # flight altitude above the origin
    link: UavLink | None = None
    requested: str | None = None  # a request posted to the round loop and not yet applied
    released: bool = False  # the operator released it: it rejoins only on add()
    task_until_s: float | None = None  # busy with a target task until this mission time
    last_reason: str = ""
    rejoin_after_s: float = 0.0  # mission time before which it is not brought back
    still_xy: tuple[float, float] | None = None  # where it was when it last moved (fresh fixes)
    still_since_s: float = 0.0
