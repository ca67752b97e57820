"""The end of a run: everyone we can still reach comes home on its own layer (decide.homing
says whom to command, and when it is over)."""

from __future__ import annotations

import asyncio
import math

from .commands import goto_point, retrying
from .context import POLL_WALL_S, FlightContext
from .decide.homing import Homing, HomingReport, Layering, homing_deadline_s
from .link import Telemetry
from .vertical import home_xy

__all__ = ["return_all"]



async def return_all(fc: FlightContext) -> HomingReport:
    f = fc.mission.flight
    cmd = "return_to_launch" if f.end_action == "rtl" else "land"
    g = fc.world.graph
    xy = g.xy_m
    longest_m = float(max(math.hypot(*(xy[n] - xy[g.base])) for n in range(g.n_nodes)))
    homing = Homing(homing_deadline_s(fc.clock.now_s(), longest_m, f.speed_m_s), fc.clock.speed_factor)
    logged = False
    while True:
        reachable = _reachable(fc)
        order = layering(fc) if cmd == "return_to_launch" else None  # one look at everyone's place
        waiting = homing.standing_by(fc.clock.now_s(), reachable, order)
        if waiting:  # everyone in over its home at its layer first: nobody goes down while one is out
            legs = {u: next_leg_home(fc, u) for u in waiting}
            await asyncio.gather(*(stand_by(fc, u, legs[u]) for u in waiting))
            homing.stood(waiting, legs)
        due = homing.due(fc.clock.now_s(), reachable, order)
        if due:
            legs = {u: next_leg_home(fc, u) if cmd == "return_to_launch" else None for u in due}
            await asyncio.gather(*(send_home(fc, u, cmd, legs[u]) for u in due))
            homing.commanded(due, fc.clock.now_s(), legs)
        if not logged:
            fc.log_event("returning_all", uavs=sorted(homing.flew), command=cmd)
            logged = True
        if homing.finished(fc.clock.now_s(), _reachable(fc)):
            break
        await fc.clock.sleep_wall(POLL_WALL_S)
    known = {u: link.telemetry() for u, link in fc.links.items()}
    report = Homing.report(list(fc.table), _reachable(fc), known)
    fc.log_event("home", landed=list(report.landed), not_landed=list(report.not_landed), lost=list(report.lost))
    return report


async def stand_by(fc: FlightContext, uav: str, leg: tuple[float, float] | None) -> None:
    """Over its home at its own layer (or to `leg`, the next waypoint round a box)."""
    to = leg or home_xy(fc, uav)
    if to is not None:
        await goto_point(fc, uav, to[0], to[1], None)


async def send_home(fc: FlightContext, uav: str, cmd: str, leg: tuple[float, float] | None) -> str | None:
    """Return (or land) now, unless the straight way home at its layer crosses a box too tall
    for it (`leg`, from `next_leg_home`): then first to the route's next waypoint (the homing
    loop sends the next leg once it is there, and RTL once the way home is clear)."""
    if leg is not None:
        err = await goto_point(fc, uav, leg[0], leg[1], None)
        if err is None or not err.startswith("refused"):
            return err
        # a waypoint our own geofence check refuses (logged): PX4's own return, straight home
    return await retrying(fc, uav, cmd, getattr(fc.links[uav], cmd))


def layering(fc: FlightContext) -> Layering:
    here = {u: fc.local(u) for u in fc.table}
    # over its home: where a goto would count as arrived
    return Layering({u: fc.table[u].layer_alt_m for u in fc.table}, {u: home_xy(fc, u) for u in fc.table},
                    {u: (p[0], p[1]) if p is not None else None for u, p in here.items()},
                    fc.mission.flight.arrive_tolerance_m)


def next_leg_home(fc: FlightContext, uav: str) -> tuple[float, float] | None:
    home, here = home_xy(fc, uav), fc.local(uav)
    if home is None or here is None:
        return None
    hx, hy = home
    try:
        legs = fc.router.route((here[0], here[1]), (hx, hy), fc.table[uav].layer_alt_m)
    except ValueError:
        return None  # inside a box or walled in: PX4's own return is all there is
    if len(legs) < 2:
        return None
    tol = fc.mission.flight.arrive_tolerance_m
    nearest = next((p for p in legs[:-1] if math.hypot(p[0] - here[0], p[1] - here[1]) > tol), None)
    return nearest


def _reachable(fc: FlightContext) -> dict[str, Telemetry]:
    return {u: link.telemetry() for u, link in fc.links.items() if fc.verdict(u) is None}
