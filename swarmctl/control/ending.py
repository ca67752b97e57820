"""The end of a run: everyone we can still reach comes home on its own layer (decide.homing
says whom to command, and when it is over)."""

from __future__ import annotations

import asyncio
import math

from .commands import retrying
from .context import FlightContext
from .decide.homing import Homing, HomingReport, homing_deadline_s
from .link import Telemetry

__all__ = ["return_all", "POLL_WALL_S"]

POLL_WALL_S = 0.1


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
        due = homing.due(fc.clock.now_s(), reachable)
        if due:
            await asyncio.gather(*(retrying(fc, u, cmd, getattr(fc.links[u], cmd)) for u in due))
            homing.commanded(due, fc.clock.now_s())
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


def _reachable(fc: FlightContext) -> dict[str, Telemetry]:
    return {u: link.telemetry() for u, link in fc.links.items() if fc.verdict(u) is None}
