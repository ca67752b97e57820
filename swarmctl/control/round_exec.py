"""The round loop: apply requests -> plan -> send every goto at once -> watch arrivals -> commit.

Only the nodes reached count. A UAV that is lost, refuses its goto or makes no progress ends the
wait early: the round is committed with what was reached, and the next plan (without that UAV)
goes out at once. A pause stops covering, not safety: requests (a low battery's leave) are still
applied and leavers still sent home.

Transitions (`core/transition.py`): each relay hop stays with the UAV that held it, and the
moves are flown in the certified stages of `plan_transition`, every mover of a stage at the
speed that makes all of them arrive together (set before its goto, cruise speed set back after
the round). `TRANSITION = "legacy"` flies the planner's assignment, everyone at cruise speed at
once (the behaviour before issue #9; the bench compares the two). Each goto follows
`commands.fly_route`: round the boxes too tall for the UAV's layer, waypoint by waypoint.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..core import transition as tr
from ..core.energy import Recharge, must_leave
from ..core.link_reach import vehicle_asynchrony
from ..core.mesh import keep_spares_in_mesh
from ..core.plan_events import MasterChange, ShortStep, TargetDiscovery
from ..core.px4 import PX4_DEFAULTS
from ..core.roles import UavState
from ..core.rotation import flight_per_battery_s, spaced_leaves, waves_of
from ..core.rounds import RoundPlan
from ..core.route import Route
from ..core.transition_assign import MAX_TRIED, RouteOf, certified_round, corners_of, routed_rule, straight_of
from ..core.transition_fold import fold
from ..core.vocab import EndReason
from ..mission import radios
from ..runlog.records import round_record
from ..world import rotation_gap_s, uav_endurance_s
from . import events as ev
from .collector import Hold
from .commands import CORNER_TOLERANCE_M, bounded, fly_route
from .context import POLL_WALL_S, FlightContext
from .decide.loop import IdleWatch, ReachWatch, end_reason, unreachable_targets
from .decide.requests import Request, apply_request
from .decide.returns import WayBack, ready_in_s, soonest_ready_s
from .decide.verdicts import LINK_REASONS
from .decide.watch import Observation, RoundWatch
from .ending import next_leg_home, send_home
from .link import Telemetry
from .vertical import home_xy, wait_for_columns

__all__ = ["run_rounds", "fly_home", "fly_round", "send_leavers_home", "checkpoint_state", "TRANSITION",
           "ACC_HOR_M_S2"]

TRANSITION: Literal["chain", "legacy"] = "chain"
SPEED_SYNC_WALL_S = 0.5
ACC_HOR_M_S2 = PX4_DEFAULTS.accel_m_s2  # MPC_ACC_HOR (and the stub's): the speed-up/brake time of a move


def asynchrony(fc: FlightContext) -> tr.Asynchrony:
    """How far the real vehicles may stray from a stage's schedule: the certificate keeps that
    much of the radio's range in hand."""
    f = fc.mission.flight
    return vehicle_asynchrony(f.arrive_tolerance_m, f.speed_m_s, ACC_HOR_M_S2, fc.clock.speed_factor)


async def run_rounds(fc: FlightContext, max_rounds: int, max_time_s: float | None) -> EndReason:
    idle = IdleWatch()
    try:
        return await _run_rounds(fc, max_rounds, max_time_s, idle)
    finally:
        if idle.since_s is not None:  # it ended while waiting for someone: that wait counts too
            fc.empty_sky_s += fc.now_s() - idle.since_s


async def _run_rounds(fc: FlightContext, max_rounds: int, max_time_s: float | None,
                      idle: IdleWatch) -> EndReason:
    reach = ReachWatch(fc.mission.flight.unreachable_wait_s)
    rotation = Rotating.of(fc)
    while True:
        if fc.abort.is_set():
            return "aborted"
        if not fc.running.is_set():
            fc.log_event("paused")
            fc.bus.emit(ev.RequestApplied(fc.now_s(), "pause"))
            while not fc.running.is_set():
                fc.drain_requests()
                await send_leavers_home(fc)
                await fc.clock.sleep_wall(POLL_WALL_S)
            if fc.abort.is_set():
                return "aborted"
            fc.log_event("resumed")
            fc.bus.emit(ev.RequestApplied(fc.now_s(), "resume"))
        fc.drain_requests()
        rotation.send_early(fc)
        patrol = fc.world.planner.mode == "patrol"  # no coverage goal: the time or round limit ends it
        why = end_reason(aborted=fc.abort.is_set(), covered=fc.planner.covered() and not patrol,
                         rounds=fc.planner.round, max_rounds=max_rounds, now_s=fc.now_s(), max_time_s=max_time_s)
        if why == "covered":
            fc.bus.emit(ev.CoverageReached(fc.now_s(), fc.planner.round))
        if why is not None:
            return why
        if not patrol and goal_out_of_reach(fc, reach):
            return "unreachable"  # a patrol patrols what it can reach until its time is up
        plan = await fc.think(fc.planner.plan, uav_nodes(fc))
        if TRANSITION == "chain":
            plan = tr.chain_ordered(plan, fc.plan, fc.planner.last_nodes, fc.world.graph.xy_m)
        plan = in_mesh(fc, plan)
        plan, moves = await plan_moves(fc, plan)
        fc.plan = plan
        for e in plan.events:
            if isinstance(e, MasterChange):
                fc.bus.emit(ev.MasterChanged(fc.now_s(), e.from_uav, e.to_uav, e.reason))
        fc.bus.emit(ev.RoundPlanned(fc.now_s(), plan.round, plan.master, plan.chain, dict(plan.assignment)))
        t_sent = fc.now_s()
        movers = {u: n for u, n in plan.assignment.items() if u in fc.links}
        if not movers:
            # nobody can fly: no round is spent; wait for whoever is on the way back
            await send_leavers_home(fc)
            soonest = soonest_ready_s(ways_back(fc), speed_m_s=fc.mission.flight.speed_m_s,
                                      recharge=rotation.recharge, leave_percent=fc.mission.flight.battery_leave_percent,
                                      rejoin_percent=fc.mission.flight.battery_rejoin_percent)
            look = idle.nobody(fc.now_s(), None if soonest is None else soonest[1])
            if look.first:
                fc.uav_waits += 1
                fc.log_event("no_uav_available", round=plan.round, events=[e.record() for e in plan.events])
                uav, ready_in = (None, None) if soonest is None else (soonest[0], round(soonest[1], 1))
                fc.log_event("no_uav_wait", uav=uav, ready_in_s=ready_in)
                fc.bus.emit(ev.WaitingForUav(fc.now_s(), uav, ready_in))
            if look.give_up:
                return "no_uav"
            await fc.clock.sleep(1.0)
            continue
        if idle.since_s is not None:
            fc.empty_sky_s += fc.now_s() - idle.since_s
        idle.somebody()
        watch = await fly_round(fc, movers, moves)
        commit_round(fc, plan, watch, t_sent)
        await send_leavers_home(fc)
        fc.recorder.checkpoint(checkpoint_state(fc))


def ways_back(fc: FlightContext) -> dict[str, WayBack]:
    """Every UAV as `decide.returns` reads it: its role, link, where it is against its home."""
    out = {}
    now_s = fc.now_s()
    serviced = {u for u, e in uav_endurance_s(fc.mission).items() if e is not None}
    for u in fc.table:
        tel = fc.telemetry(u)
        if tel is None:
            continue
        here, home = fc.local(u), home_xy(fc, u)
        home_m = None if here is None or home is None else math.hypot(here[0] - home[0], here[1] - home[1])
        row = fc.table[u]
        since = fc.on_ground_since_s.get(u)
        out[u] = WayBack(fc.planner.states[u], tel, fc.verdict(u) is None, row.released, home_m, row.layer_alt_m,
                         0.0 if since is None else now_s - since, max(row.rejoin_after_s - now_s, 0.0),
                         serviced=u in serviced)
    return out


@dataclass
class Rotating:
    """The mission's battery rotation rule (`core.rotation`) applied to telemetry: the shell
    gathers each UAV's battery and way back, `spaced_leaves` decides who leaves early. The
    threshold's own leaves stay the supervisors' (`decide.supervise`)."""

    endurance_s: dict[str, float]
    gap_s: float
    wave_of: dict[str, int]
    recharge: Recharge

    @classmethod
    def of(cls, fc: FlightContext) -> Rotating:
        fl = fc.mission.fleet
        gap_s, waves = rotation_gap_s(fc.mission, fc.world.graph)
        endurance = {u: e for u, e in uav_endurance_s(fc.mission).items() if e is not None}
        return cls(endurance, gap_s, waves_of(list(endurance), waves), Recharge(fl.swap_s, fl.charge_s))

    def send_early(self, fc: FlightContext) -> None:
        if self.gap_s <= 0.0:
            return
        f = fc.mission.flight
        pool: dict[str, float] = {}
        fresh: set[str] = set()
        for u in fc.flying_links():
            pct = (fc.telemetry(u) or Telemetry()).battery_percent
            if u not in self.endurance_s or pct is None:
                continue
            pool[u] = 0.0 if must_leave(pct, f.battery_leave_percent) else \
                (pct - f.battery_leave_percent) / 100.0 * self.endurance_s[u]
            if not must_leave(pct, f.battery_rejoin_percent):
                fresh.add(u)
        away = {}
        for u, w in ways_back(fc).items():
            if u in self.endurance_s and w.role is UavState.LEFT:
                t = ready_in_s(w, speed_m_s=f.speed_m_s, recharge=self.recharge, leave_percent=f.battery_leave_percent,
                               rejoin_percent=f.battery_rejoin_percent)
                if t is not None:
                    away[u] = t + flight_per_battery_s(self.endurance_s[u], f.battery_leave_percent,
                                                       f.battery_rejoin_percent, self.recharge)
        for u in spaced_leaves(pool, away, self.gap_s, self.wave_of, fresh):
            if pool[u] > 0.0 and fc.table[u].requested is None:  # the threshold's own: the supervisor posts it
                pct = (fc.telemetry(u) or Telemetry()).battery_percent
                fc.apply(apply_request(fc.planner, fc.table,
                                       Request(u, "leave", f"rotation {fc.mission.fleet.rotation}: battery {pct:.0f}%",
                                               "controller"), fc.now_s()))


def goal_out_of_reach(fc: FlightContext, reach: ReachWatch) -> bool:
    """Too few UAVs left to reach some targets: say so (once per spell), and give up after the
    mission's `unreachable_wait_s` unless enough come back."""
    p = fc.planner
    if not p.pool():
        return False  # nobody to fly at all: the no-UAV rule decides
    k = len(p.pool()) + (1 if p.busy else 0)  # the busy head joins the chain pool
    nodes = unreachable_targets(fc.world.graph.hop_from_base, p.counts.total, p.counts.targets(),
                                fc.world.planner.min_visits, k)
    was = reach.since_s is not None
    give_up = reach.observe(fc.now_s(), bool(nodes))
    if nodes and not was:
        fc.log_event("goal_unreachable", nodes=nodes, pool=k, wait_s=reach.wait_s)
        fc.bus.emit(ev.GoalUnreachable(fc.now_s(), tuple(nodes), k))
    elif was and not nodes:
        fc.log_event("goal_reachable", pool=k)
    return give_up


def uav_nodes(fc: FlightContext) -> dict[str, int]:
    out = {}
    for uav in fc.flying_links():
        here = fc.local(uav)
        if here is not None:
            out[uav] = fc.world.graph.nearest_node(here[0], here[1])
    return out


def commit_round(fc: FlightContext, plan: RoundPlan, watch: RoundWatch, t_sent: float) -> None:
    reached = {u: plan.assignment[u] for u in watch.arrived_s}
    positions = {u: fc.position_record(u) for u in reached}
    before = dict(fc.planner.states)
    outcome = fc.planner.commit(plan, reached, t_s=fc.now_s())
    for u, state in fc.planner.states.items():  # commit's own moves (target tasks, timers)
        if state is not before[u]:
            fc.log_event("uav_state", uav=u, old=before[u].value, new=state.value, reason="round")
            fc.bus.emit(ev.UavStateChanged(fc.now_s(), u, before[u].value, state.value, "round"))
    arrived_t = max(watch.arrived_s.values()) if watch.arrived_s else None
    if fc.recorder.logging:
        rec = round_record(plan, outcome.visits, [*plan.events, *outcome.events])
        idle_r, idle_s = fc.planner.idleness.current()
        rec.update({"t_s": round(t_sent, 3), "arrived_t_s": None if arrived_t is None else round(arrived_t, 3),
                    "positions": positions, "interrupted": watch.interrupted,
                    "link_margin_m": link_margin(fc, plan, positions),
                    # out of the round because nothing was heard from them (the radio, not a fault we saw)
                    "unheard": sorted(u for u, why in watch.out.items() if why in LINK_REASONS),
                    "idleness_max_rounds": idle_r, "idleness_max_s": round(idle_s, 3),
                    "battery": {u: t.battery_percent for u in fc.links if (t := fc.telemetry(u)) is not None}})
        fc.recorder.write(rec)
    fc.bus.emit(ev.RoundCompleted(fc.now_s(), plan.round, outcome.visits, tuple(reached), watch.interrupted))
    for e in outcome.events:
        if isinstance(e, TargetDiscovery):
            fc.bus.emit(ev.TargetFound(fc.now_s(), e.node, e.uav))
            if e.uav is not None and fc.planner.states[e.uav] is UavState.BUSY:
                fc.table.start_task(e.uav, fc.now_s() + e.task_s)
                fc.log_event("target_task", uav=e.uav, node=e.node, task_s=e.task_s)


def in_mesh(fc: FlightContext, plan: RoundPlan, log: bool = True) -> RoundPlan:
    """With links planned in the air, the round's spares go where the base still hears them
    (core.mesh); each spare moved is logged (`log`: False for a round that may not be flown)."""
    if fc.mission.comm.link_model != "3d":
        return plan
    g = fc.world.graph
    layers = {u: fc.table[u].layer_alt_m for u in plan.assignment}
    usable_m = fc.mission.comm.range_m - radios(fc.mission).margin_m
    kept, moved = keep_spares_in_mesh(plan, g.xy_m, np.ones(len(g.xy_m), dtype=bool), base_point(fc), layers,
                                      usable_m, fc.planner.last_nodes, g.boxes)
    for m in moved if log else ():
        fc.log_event("kept_in_mesh", round=plan.round, uav=m.uav, planned_node=m.planned_node, node=m.node)
    return kept


def short_steps(fc: FlightContext, plan: RoundPlan) -> Iterator[RoundPlan]:
    """The planner's one-node steps for `plan` (core.rounds.RoundPlanner.short_steps), each
    made ready to fly as the policy's round is (hop order kept, spares in the mesh); drawn in
    the planning thread only when the policy's round cannot keep everyone heard."""
    for other in fc.planner.short_steps(plan, kept=fc.plan.chain if fc.plan is not None else ()):
        other = tr.chain_ordered(other, fc.plan, fc.planner.last_nodes, fc.world.graph.xy_m)
        yield in_mesh(fc, other, log=False)


def link_margin(fc: FlightContext, plan: RoundPlan, positions: dict[str, list[float] | None]) -> float | None:
    """Range minus the longest chain link (base on the ground, then every hop's UAV where it
    was at arrival); None when a hop's UAV did not arrive or there is no chain."""
    holders = tr.hop_holders(plan.chain, plan.assignment, plan.available, plan.master)
    if not plan.chain or len(holders) != len(plan.chain) - 1:
        return None
    pts = [positions.get(u) for u in holders]
    if any(p is None for p in pts):
        return None
    return round(tr.chain_link_margin_m([(p[0], p[1], p[2]) for p in pts if p is not None], base_point(fc),
                                        fc.mission.comm.range_m), 3)


def base_point(fc: FlightContext) -> tr.Point:
    bx, by = (float(v) for v in fc.world.graph.xy_m[fc.world.graph.base])
    return bx, by, fc.mission.comm.base_antenna_m  # above the launch ground, as the layers are


def targets_of(fc: FlightContext, movers: dict[str, int]) -> dict[str, tr.Point]:
    xy = fc.world.graph.xy_m
    return {u: (float(xy[n][0]), float(xy[n][1]), fc.table[u].layer_alt_m) for u, n in movers.items()}


@dataclass(frozen=True)
class MoveRules:
    """The flight's transition rule and fold for one move (`master` kept heard first), each
    mover routed round the boxes at its layer, with the vehicles' asynchrony in hand."""

    route_of: RouteOf
    transition: Callable[[Mapping[str, tr.Point], Mapping[str, tr.Point], bool], tr.TransitionPlan]
    folded: Callable[[Mapping[str, tr.Point], Mapping[str, tr.Point]], tr.TransitionPlan | None]


def move_rules(fc: FlightContext, master: str, uavs: Iterable[str]) -> MoveRules:
    f = fc.mission.flight
    # the layer routers are built here, in the loop, so the planning thread only reads them
    routers = {u: fc.router.layer(fc.table[u].layer_alt_m) for u in uavs}

    def route_of(u: str, a: tr.Point, b: tr.Point) -> Route:
        return routers[u].route((a[0], a[1]), (b[0], b[1]))
    clear = leg_check(fc, route_of)
    settings: dict[str, Any] = dict(accel_m_s2=ACC_HOR_M_S2, min_separation_m=f.min_separation_m,
                                    asynchrony=asynchrony(fc), boxes=fc.world.graph.boxes)
    transition = routed_rule(master, base_point(fc), fc.mission.comm.range_m, f.speed_m_s, route_of, clear, **settings)

    def folded(start: Mapping[str, tr.Point], goals: Mapping[str, tr.Point]) -> tr.TransitionPlan | None:
        return fold(start, goals, master, base_point(fc), fc.mission.comm.range_m, f.speed_m_s,
                    segment_free=clear, **settings)
    return MoveRules(route_of, transition, folded)


async def plan_moves(fc: FlightContext, plan: RoundPlan) -> tuple[RoundPlan, tr.TransitionPlan | None]:
    """The certified stages of the round's move (None: the legacy way, everyone at once), and
    the plan, its free UAVs' nodes handed round when only that certifies the move
    (core.transition_assign); a hand-round is logged."""
    if TRANSITION == "legacy" or plan.master is None:
        return plan, None
    here = {u: fc.local(u) for u in radios_in_round(fc)}
    start = {u: p for u, p in here.items() if p is not None}
    xy = fc.world.graph.xy_m
    rules = move_rules(fc, str(plan.master), start)
    route_of, transition, folded = rules.route_of, rules.transition, rules.folded

    def goal_of(u: str, n: int) -> tr.Point:
        return float(xy[n][0]), float(xy[n][1]), fc.table[u].layer_alt_m
    others = short_steps(fc, plan) if TRANSITION == "chain" else iter(())
    leavers = [u for u in start if u not in plan.assignment and u in fc.pending_home]
    handed, moves = await fc.think(certified_round, plan, others, start, goal_of, transition,
                                   dict(fc.planner.last_nodes), MAX_TRIED, folded if TRANSITION == "chain" else None,
                                   homes_of(fc, leavers))
    step = next((e for e in handed.events if isinstance(e, ShortStep)), None)
    if step is not None:
        fc.log_event("short_step", round=plan.round, uav=step.uav, planned_node=step.planned_node, node=step.node,
                     chain=list(handed.chain), assignment=dict(handed.assignment))
    elif handed.assignment != plan.assignment:
        fc.log_event("handed_round", round=plan.round, planned=dict(plan.assignment),
                     assignment=dict(handed.assignment))
    goals = {u: goal_of(u, n) for u, n in handed.assignment.items() if u in start}
    for u, corners in corners_of(route_of, start, goals).items():  # the stages stop at these turns
        fc.log_event("route", uav=u, node=handed.assignment[u], waypoints=[[round(c[0], 2), round(c[1], 2)]
                                                                          for c in corners])
    return handed, moves


def homes_of(fc: FlightContext, leavers: list[str]) -> dict[str, tr.Point]:
    """Over each leaver's home at its layer, where `send_leavers_home` would send it (the move
    flies it there when that keeps everyone heard: `certified_round`); a leaver whose home is
    not known is left out (held still)."""
    out = {}
    for u in leavers:
        home = home_xy(fc, u)
        if home is not None:
            out[u] = (home[0], home[1], fc.table[u].layer_alt_m)
    return out


async def fly_home(fc: FlightContext) -> None:
    """The last move: every UAV heard in the air to over its home at its layer, in certified
    stages (the transition rule, else the fold), as a round's move is flown, so nobody is cut
    off on the way in; the homing that follows (`ending.return_all`) sends them down layer by
    layer, each joined to the base by itself by then. Its own way home (everyone at once, a
    UAV far out heard through others that may outrun it) when the run was aborted (a signal:
    home now), when the move is the legacy one, or when nothing certifies it."""
    if TRANSITION != "chain" or fc.abort.is_set():
        return
    flying = [u for u in fc.table if u in fc.links and fc.verdict(u) is None
              and (tel := fc.telemetry(u)) is not None and tel.in_air]
    start = {u: p for u in flying if (p := fc.local(u)) is not None}
    goals = homes_of(fc, list(start))
    if not goals:
        return
    master = str(fc.plan.master) if fc.plan is not None and fc.plan.master in start else next(iter(start))
    rules = move_rules(fc, master, start)
    moves = await fc.think(rules.transition, start, goals, True)
    if not moves.everyone and set(goals) == set(start):
        folded = await fc.think(rules.folded, start, goals)
        moves = moves if folded is None else folded
    if moves.rule == "uncertified" or fc.abort.is_set():
        return
    await fly_round(fc, {}, moves, kind="homecoming")


async def fly_round(fc: FlightContext, movers: dict[str, int], plan: tr.TransitionPlan | None,
                    kind: str = "transition") -> RoundWatch:
    """Fly the round's moves: the legacy way (everyone at once at cruise speed), or in the
    certified stages of the transition rule (`plan_moves`); returns one watch over every mover.
    `kind`: the log's name for the move (the homecoming's is `fly_home`'s)."""
    if plan is None:
        return await fly_stage(fc, movers, {})
    f = fc.mission.flight
    fc.log_event(kind, round=fc.plan.round if fc.plan else None, rule=plan.rule, links=plan.links,
                 pace=plan.pace, everyone=plan.everyone, mesh=plan.mesh, slack=plan.slack,
                 stages=[list(s.movers) for s in plan.stages])
    planned = {u for st in plan.stages for u in st.movers}
    unplanned = {u: n for u, n in movers.items() if u not in planned}  # no position: fly with the first stage
    # a leaver the move flies home (certified_round's homes): to over its home, as a stop, since
    # no node is its; it is no mover of the round, whose watch does not wait for it
    homeward = homes_of(fc, [u for u in planned if u not in movers])
    merged = RoundWatch(targets_of(fc, movers), fc.now_s(), f.round_timeout_s, f.arrive_tolerance_m)
    merged.pending.clear()
    slowed: set[str] = set()
    base = fc.world.graph.base
    try:
        for i, stage in enumerate(plan.stages):
            sub = ({u: movers.get(u, base) for u in stage.movers if u in fc.links and (u in movers or u in homeward)}
                   | (unplanned if i == 0 else {}))
            slowed |= {u for u, v in stage.speeds_m_s.items() if v < f.speed_m_s}
            # a UAV flying at cruise speed already has it (preflight, and the reset below): only
            # the slowed ones get a command, so a dead link costs no extra timeout
            w = await fly_stage(fc, sub, {u: v for u, v in stage.speeds_m_s.items() if v < f.speed_m_s},
                                homeward | dict(stage.waypoints_m))  # fly_stage keeps the stage's own
            # reaching a waypoint of a retracted move is not reaching the round's node
            merged.arrived_s.update({u: t for u, t in w.arrived_s.items()
                                     if u not in stage.waypoints_m and u in movers})
            merged.out.update(w.out)
            if fc.abort.is_set() or w.interrupted or len(w.arrived_s) < len(sub):
                break  # the next stage was certified from everyone's arrival: do not fly it
    finally:
        if not fc.abort.is_set():
            # back to cruise, so a return home (any time later) is not flown at a crawl
            await asyncio.gather(*(bounded(fc, u, "set_speed", fc.links[u].set_speed(f.speed_m_s))
                                   for u in slowed if u in fc.links))
    return merged


def radios_in_round(fc: FlightContext) -> list[str]:
    """The UAVs whose radios the round's move can count on, in mission order: the pool, and the
    leavers not sent home yet (`send_leavers_home` sends them after the round), which hover
    where they are meanwhile and hold it still. A relay that leaves is still relaying for the
    UAVs beyond it: planned without it, the move cut them off at once (in a two-hour patrol of
    patrol_70x70 a relay's leave cut off the master and another relay for 135 s, and the last
    one, at the time limit, left two UAVs unheard at the end)."""
    pool = fc.flying_links()
    leaving = {u for u in fc.pending_home if u in fc.links and fc.verdict(u) is None
               and (tel := fc.telemetry(u)) is not None and tel.in_air}
    return [u for u in fc.table if u in pool or u in leaving]


def leg_check(fc: FlightContext, route_of: RouteOf) -> tr.SegmentFree:
    """Whether a UAV's straight leg a -> b at its layer crosses no box too tall for it and ends
    inside the geofence (the legs of a retracted move end off the map's nodes)."""
    straight, fence = straight_of(route_of), fc.geofence

    def clear(uav: str, a: tr.Point, b: tr.Point) -> bool:
        return straight(uav, a, b) and fence.violation(b[0], b[1], fc.table[uav].layer_alt_m) is None
    return clear


async def fly_stage(fc: FlightContext, movers: dict[str, int], speeds_m_s: dict[str, float],
                    waypoints_m: dict[str, tr.Point] | None = None) -> RoundWatch:
    """Send every goto of the stage at once (after the speeds, if any are given) and watch
    arrivals while they are still being answered, so one UAV's retries do not hold up the
    others. A mover with a waypoint flies there (on its layer) instead of to its node."""
    stops = {u: p for u, p in (waypoints_m or {}).items() if u in movers}
    targets = targets_of(fc, movers) | {u: (p[0], p[1], fc.table[u].layer_alt_m) for u, p in stops.items()}
    # not across a UAV climbing or landing over its home; the watch starts after the wait
    await wait_for_columns(fc, {u: (t[0], t[1]) for u, t in targets.items()})
    f = fc.mission.flight
    # a stop short of the node is a turn (a route's corner, a walk's or a retraction's stop): the
    # next leg was certified from there, as fly_route's corners are reached
    watch = RoundWatch(targets, fc.now_s(), f.round_timeout_s, f.arrive_tolerance_m,
                       {u: min(f.arrive_tolerance_m, CORNER_TOLERANCE_M) for u in stops})

    # every speed first, then every goto at once: a speed's round trip between two gotos would
    # start one mover late (at speed factor 10, 0.1 s of wall time is 5 m of flight). A refused
    # speed is logged and its goto still goes (late is better than nowhere); a UAV whose speed
    # gets no answer holds the others up for at most SPEED_SYNC_WALL_S, and the watch judges
    # everyone meanwhile.
    unset = {u for u in speeds_m_s if u in movers}

    async def send(u: str, n: int) -> None:
        try:
            if u in unset:
                await bounded(fc, u, "set_speed", fc.links[u].set_speed(round(speeds_m_s[u], 3)))
                unset.discard(u)
            waited_s = 0.0
            while unset and waited_s < SPEED_SYNC_WALL_S:
                await fc.clock.sleep_wall(0.01)
                waited_s += 0.01
            stop = stops.get(u)
            err = await fly_route(fc, u, n, None if stop is None else (stop[0], stop[1]))
        except asyncio.CancelledError:  # the run was aborted: nobody is judged any more
            watch.pending.discard(u)
            raise
        reason = watch.goto_done(u, err)
        if reason is not None and err == "timeout" and (verdict := fc.verdict(u)) in LINK_REASONS:
            reason = verdict  # unanswered because the link is gone: say so, not "goto failed"
        if reason is not None:
            fc.take_out(u, reason)

    # no garbage collection until the stage's gotos are answered (collector.py: a full one took
    # up to 390 ms at 250 UAVs and held every goto of the burst up by as long)
    hold = Hold().start(fc.clock.wall_s())
    try:
        async with asyncio.TaskGroup() as tg:
            sends = [tg.create_task(send(u, n)) for u, n in movers.items()]
            # every send its turn first (each runs to its goto's first wait for an answer), then the
            # first look: at 250 movers a look before them held every goto up by a whole pass
            await asyncio.sleep(0)
            await _watch_stage(fc, watch, movers, sends, hold)
    finally:
        hold.release()
    return watch


async def _watch_stage(fc: FlightContext, watch: RoundWatch, movers: dict[str, int],
                       sends: list[asyncio.Task[None]], hold: Hold) -> None:
    while True:
        if hold.on and (hold.due(fc.clock.wall_s()) or all(t.done() for t in sends)):
            hold.release()
        now = fc.now_s()
        obs = {u: Observation(fc.local(u), fc.fix_age_wall_s(u), fc.table[u].requested == "missing")
               for u in movers}
        for u, reason in watch.observe(now, obs):
            fc.take_out(u, reason)
        if fc.abort.is_set():
            for t in sends:
                t.cancel()
            return
        if watch.finished(now):
            return
        await fc.clock.sleep_wall(POLL_WALL_S)


async def send_leavers_home(fc: FlightContext) -> None:
    leavers, fc.pending_home = fc.pending_home, []
    for uav in leavers:
        link = fc.links.get(uav)
        if link is not None:
            leg = next_leg_home(fc, uav)  # a tall box on the way: round it
            if leg is None and fc.mission.flight.min_separation_m > 0:
                # over its home at its layer, not RTL: its supervisor sends it down once nobody
                # crosses its column (decide.columns); an RTL here would descend regardless
                leg = home_xy(fc, uav)
            await send_home(fc, uav, "return_to_launch", leg)
            fc.log_event("returning", uav=uav)


def checkpoint_state(fc: FlightContext) -> dict[str, object]:
    return {"mission": fc.mission.name, "t_s": fc.now_s(), "fingerprint": fc.fingerprint,
            "planner": fc.planner.snapshot(), **fc.table.snapshot()}
