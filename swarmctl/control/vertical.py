"""The shell's side of decide.columns: who flies where now, who climbs or descends over a home,
and the round's wait for a column to clear (bounded)."""

from __future__ import annotations

import math

from .context import POLL_WALL_S, FlightContext
from .decide.columns import Column, Way, climb, crossing, descent

__all__ = ["home_xy", "ways", "vertical_columns", "wait_for_columns"]

_OVER_HOME_M = 2.0  # an RTL this near its home is descending over it (PX4 lands where it returned)
_VERTICAL_MODES = frozenset({"takeoff", "land", "return_to_launch"})


def home_xy(fc: FlightContext, uav: str) -> tuple[float, float] | None:
    tel = fc.telemetry(uav)
    if tel is None or tel.home_lat_deg is None or tel.home_lon_deg is None:
        return None
    hx, hy, _ = fc.world.frame.to_local(tel.home_lat_deg, tel.home_lon_deg, fc.world.frame.alt_amsl_m)
    return hx, hy


def ways(fc: FlightContext) -> dict[str, Way]:
    """Every UAV in the air with a position: where it is and where it was last sent (its home,
    when it returns; where it is, when it climbs or lands)."""
    out = {}
    for u in fc.links:
        tel, here = fc.telemetry(u), fc.local(u)
        if tel is None or here is None or not tel.in_air:
            continue
        to = fc.heading_xy_m.get(u, (here[0], here[1]))
        if tel.flight_mode == "return_to_launch":
            to = home_xy(fc, u) or to
        elif tel.flight_mode in ("takeoff", "land"):
            to = (here[0], here[1])
        out[u] = Way(here[0], here[1], here[2], to[0], to[1])
    return out


def vertical_columns(fc: FlightContext) -> list[Column]:
    """The UAVs climbing (take-off) or descending (landing, or an RTL over its home) now."""
    out = []
    for u in fc.links:
        tel = fc.telemetry(u)
        if tel is None or not tel.in_air or tel.flight_mode not in _VERTICAL_MODES:
            continue  # asked first: the place is asked only of the few climbing or descending
        here = fc.local(u)
        if here is None:
            continue
        if tel.flight_mode == "takeoff":
            out.append(climb(u, (here[0], here[1]), here[2], fc.table[u].layer_alt_m))
        elif tel.flight_mode == "land":
            out.append(descent(u, (here[0], here[1]), here[2]))
        elif tel.flight_mode == "return_to_launch":
            home = home_xy(fc, u)
            if home is not None and math.dist(home, here[:2]) <= _OVER_HOME_M:
                out.append(descent(u, home, here[2]))
    return out


async def wait_for_columns(fc: FlightContext, targets: dict[str, tuple[float, float]]) -> None:
    """Hold a stage's start while one of its moves (straight, at the mover's layer) would cross a
    UAV climbing or descending over its home; for at most the round timeout."""
    sep = fc.mission.flight.min_separation_m
    if sep <= 0 or not targets:
        return
    deadline_s = fc.now_s() + fc.mission.flight.round_timeout_s
    said = False
    while not fc.standing_down():
        columns = vertical_columns(fc)
        if not columns:  # nobody climbs or descends (a round in the air): the moves need no look
            return
        moves = {}
        for u, (x, y) in targets.items():
            here = fc.local(u)
            if here is not None:
                moves[u] = Way(here[0], here[1], fc.table[u].layer_alt_m, x, y)
        blocked = {c.uav: crossing(c, moves, sep) for c in columns}
        blocked = {k: v for k, v in blocked.items() if v}
        if not blocked:
            return
        if fc.now_s() >= deadline_s:
            fc.log_event("column_wait_over", columns=sorted(blocked))
            return
        if not said:
            movers = sorted({u for v in blocked.values() for u in v})
            fc.log_event("column_wait", columns=sorted(blocked), movers=movers)
            said = True
        await fc.clock.sleep_wall(POLL_WALL_S)
