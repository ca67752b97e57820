"""One supervisor per UAV, and the position sampler: the swarm's background watchers.

A supervisor looks at its UAV every `SUPERVISE_WALL_S` and carries out what
`decide.supervise` says: post a request (lost, low battery) or bring the UAV back (hold or take
off, then post a rejoin). It never touches the planner. A UAV that was missing at start is
looked for on the hub until it appears.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from .commands import bounded
from .context import FlightContext
from .decide.columns import climb, crossing, landing_step
from .decide.homing import RESEND_WALL_S, at_leg
from .decide.placement import check_placement, home_of
from .decide.requests import Request
from .decide.supervise import BringBack, GoHome, Post, supervise
from .ending import next_leg_home, send_home
from .link import Hub, UavLink
from .preflight import take_off
from .vertical import home_xy, ways

__all__ = ["supervise_uav", "sample_positions", "SUPERVISE_WALL_S"]

SUPERVISE_WALL_S = 0.2
SAMPLE_MISSION_S = 0.5  # 2 Hz of mission time (and at least every 0.5 s of wall time)


async def supervise_uav(fc: FlightContext, uav: str, hub: Hub, attach: Callable[[str, UavLink], None]) -> None:
    f = fc.mission.flight
    sent_home_wall_s = -1e18
    leg: tuple[float, float] | None = None  # the waypoint of the leg home it flies, if any
    holding: float | None = None  # since when (mission s) it holds over its home for its column
    while not fc.finishing:
        await fc.clock.sleep_wall(SUPERVISE_WALL_S)
        link = fc.links.get(uav)
        if link is None:
            found = await hub.find(uav)
            if found is not None:
                attach(uav, found)
                fc.log_event("uav_appeared", uav=uav)
            continue
        tel = link.telemetry()
        if tel.armed or tel.in_air:
            fc.on_ground_since_s.pop(uav, None)
        else:
            fc.on_ground_since_s.setdefault(uav, fc.now_s())
        action = supervise(fc.planner.states[uav], fc.table[uav], tel, fc.verdict(uav), fc.now_s(),
                           leave_percent=f.battery_leave_percent, rejoin_percent=f.battery_rejoin_percent,
                           standing_down=fc.standing_down(), leaves_after_round=uav in fc.pending_home)
        if not isinstance(action, GoHome):
            holding = None
        if isinstance(action, Post):
            post(fc, Request(uav, action.kind, action.reason, "supervisor"))
        elif isinstance(action, GoHome):
            here = fc.local(uav)
            if fc.clock.wall_s() - sent_home_wall_s >= RESEND_WALL_S or \
                    at_leg(leg, here[:2] if here is not None else None, f.arrive_tolerance_m):  # not on every look
                leg = next_leg_home(fc, uav)
                if leg is None and here is not None:
                    leg, holding = landing_leg(fc, uav, here, holding)
                    if leg is not None and holding is not None and math.dist(leg, here[:2]) <= f.arrive_tolerance_m:
                        continue  # over its home, its column not clear yet: it holds there
                sent_home_wall_s = fc.clock.wall_s()
                await send_home(fc, uav, "return_to_launch", leg)
        elif isinstance(action, BringBack):
            await bring_back(fc, uav, link, action)


def landing_leg(fc: FlightContext, uav: str, here: tuple[float, float, float],
                holding: float | None) -> tuple[tuple[float, float] | None, float | None]:
    """The last leg of a way home that is clear of boxes (decide.columns): over the home at the
    layer, then down once no flying UAV crosses the column below. Returns the leg (None: RTL
    now) and since when it holds for its column (None: not holding)."""
    home = home_xy(fc, uav)
    if home is None:
        return None, None
    step = landing_step(uav, here, home, ways(fc), fc.mission.flight.min_separation_m,
                        fc.mission.flight.arrive_tolerance_m, 0.0 if holding is None else fc.now_s() - holding)
    if step.action == "over":
        return home, None
    if step.action == "hold":
        if holding is None:
            fc.log_event("column_wait", uav=uav, blockers=list(step.blockers))
        return home, fc.now_s() if holding is None else holding
    if step.blockers:
        fc.log_event("column_wait_over", uav=uav, blockers=list(step.blockers))
    return None, None


def post(fc: FlightContext, req: Request) -> None:
    if fc.post(req):
        fc.table.post(req.uav, req.kind)
    # a full queue: the round loop is behind; this UAV is looked at again shortly


def placement_problem(fc: FlightContext, uav: str) -> str | None:
    """A UAV that appears (or comes back) must stand, or have taken off, near the base too."""
    home = home_of(uav, fc.telemetry(uav))
    if home is None:
        return "no home position yet"
    m = fc.mission
    report = check_placement([home], fc.world.frame,
                             (m.base.x_m, m.base.y_m), launch_radius_m=m.flight.launch_radius_m,
                             home_spread_m=m.flight.home_spread_m)
    return report.refused[0] if report.refused else None


async def bring_back(fc: FlightContext, uav: str, link: UavLink, action: BringBack) -> None:
    why = placement_problem(fc, uav)
    if why is not None:
        if fc.table[uav].last_reason != f"placement: {why}":
            fc.table.note_reason(uav, f"placement: {why}")  # said once, not every look
            fc.log_event("placement_refused", uav=uav, reason=why)
        return
    if action.how == "hold":
        if await bounded(fc, uav, "hold", link.hold()) is not None:
            return
    else:
        home, sep = home_xy(fc, uav), fc.mission.flight.min_separation_m
        if home is not None and sep > 0:
            blockers = crossing(climb(uav, home, 0.0, fc.table[uav].layer_alt_m), ways(fc), sep)
            if blockers:
                if fc.table[uav].last_reason != "column":
                    fc.table.note_reason(uav, "column")  # said once, not every look
                    fc.log_event("column_wait", uav=uav, blockers=blockers)
                return
        err = await take_off(fc, uav)
        if err is not None:
            fc.log_event("rejoin_failed", uav=uav, reason=err)
            return
    # the world moved while we waited on the vehicle: look again before asking
    if fc.standing_down() or fc.table[uav].released or fc.table[uav].requested is not None:
        return
    post(fc, Request(uav, "rejoin", action.reason, "supervisor"))


async def sample_positions(fc: FlightContext) -> None:
    """Positions of every flying UAV at 2 Hz of mission time (at least every 0.5 s). The samples
    keep a fixed beat: each waits for the next half second after the last one was due, not
    half a second after it was written, so a busy loop does not stretch the period."""
    speed = fc.clock.speed_factor
    period_wall_s = min(SAMPLE_MISSION_S, SAMPLE_MISSION_S / speed)
    due_s = fc.now_s()
    while True:
        due_s += period_wall_s * speed
        wait_wall_s = (due_s - fc.now_s()) / speed
        await fc.clock.sleep_wall(max(wait_wall_s, 0.0))
        due_s = max(due_s, fc.now_s() - period_wall_s * speed)  # far behind: catch up once, no burst
        if not fc.recorder.logging:
            continue
        t = round(fc.now_s(), 3)
        for uav in fc.links:
            pos = fc.position_record(uav)
            if pos is not None:
                tel = fc.telemetry(uav)
                battery = None if tel is None or tel.battery_percent is None else round(tel.battery_percent, 1)
                fc.recorder.write({"type": "sample", "t_s": t, "uav": uav, "x_m": pos[0], "y_m": pos[1],
                                   "alt_m": pos[2], "battery_percent": battery})
