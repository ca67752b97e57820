"""How the swarm moves from one round's positions to the next without breaking the relay chain.

The planner only promises that the chain is good at the end of a round. This module decides
how to get there: which UAV keeps which hop, in how many stages the UAVs move, and how fast each
one flies, from positions in and a plan out (no I/O, no clock).

**Hop order.** The UAV that held hop i of the old chain takes hop i of the new chain where it
can (it is in the pool and not the new master); the other nodes go to the other UAVs by least
travel (`assign.assign_nodes`). Consecutive hops are then held by UAVs that were linked at the
start of the move and are linked at its end.

**One synchronised stage.** Every mover of a stage flies a straight line and they all arrive
together: the longest move takes T at cruise speed, every other UAV gets the speed that makes
its move last T too (`stage_speeds_m_s`). Positions are then p_i(t) = a_i + s (b_i - a_i) with
the same s in [0, 1] for all, so every link vector is linear in s and its length convex: a link
within range at both ends of the stage is within range throughout. A stage is *certified* when
the links that hold at both of its ends (UAV-UAV, and UAV-base with the base fixed) connect the
base to the master; the UAVs that do not move in a stage hold still and take part in the links.

**The rule** (`plan_transition`), given where everyone is, where the plan sends them, and who
the master is (the new round's master: the chain must reach whoever will hold its end):
  1. The links are judged in 3D (the base on the ground) when the start and the end are both
     connected that way; else by horizontal distance, the planner's own link model, when both
     are connected in it (with the altitude layers above ~range/2 the 3D chain often cannot hold
     even at arrival: a UAV on a 12 m layer never reaches a 12 m radio on the ground, so the
     layer-blind chain is the one there is to keep); else there is nothing to keep and the move is
     one synchronised stage (`rule="direct"`). With an asynchrony, ends that hold only with less
     of its slack in hand are still kept, with the slack they leave (`_judged`, `plan.slack`).
  2. Else the one-stage move if it is certified (`"direct"`).
  3. Else two stages: stage 1 moves a subset S of the movers while the others hold, stage 2
     moves the rest; both must be certified. With at most `MAX_SUBSET_MOVERS` movers every
     subset is tried, else only the movers off / on one start path (in the link model of step
     1; those whose move keeps the old chain go first). The shortest certified pair wins (ties:
     the lowest subset in mission order), `"staged"`.
  4. Else groups of movers one stage after the other, each stage certified: at each step the
     movers, in mission order, that can join the stage while it stays certified (the first is
     the first mover certified alone); if that gets stuck with at most `MAX_SUBSET_MOVERS`
     movers, one mover at a time, the first certified one in mission order (`"sequential"`).
     Grouping bounds the stages of a big swarm (one at a time alone flew ~one stage per UAV).
  5. Else a *retracted* move through configurations off the nodes: (i) every UAV with a target
     flies towards the base, its horizontal offset from the base scaled by s; (ii) steps 2-4
     between the retracted start and the retracted end; (iii) the retracted end's reverse, out
     to the targets. Why (i) and (iii) are certified: along the synchronised lines a UAV's offset
     is lambda (a - base) with lambda falling from 1 to s, so every UAV-UAV horizontal vector is
     lambda times its start and every UAV-base horizontal distance too, while the heights stay
     (each UAV keeps its altitude, the base its antenna): every 3D and horizontal length shrinks
     monotonically and every link of a connected start stays up (with a UAV without a target
     holding still this need not hold: the stage check decides). For small s every UAV is near
     the base horizontally (its link lengths tend to the height gaps), which is why (ii) is
     usually certified in the plane, and in 3D when no link of the chain is out of range by its
     height gap alone. The largest s of `RETRACT_FACTORS` whose stages are all certified (links,
     separation: retracting brings UAVs together, only their layers keep them apart) and whose
     legs `segment_free` calls clear is flown, `"retracted"`; a Stage's `waypoints_m` says
     where its movers stop short of their targets.
  6. Else one synchronised stage, reported as `"uncertified"`.
A move routed round the boxes too tall for a mover's layer is not one straight line but the
legs between the route's corners: it is flown (and certified) as a sequence of transitions, one
per corner, each by the rule above, all of them certified or the whole `"uncertified"`
(`"routed"` when they are); see `_routed`.
Separation: when `min_separation_m` > 0, a stage is also required to keep every pair of UAVs at
least that far apart all the way (closed-form closest approach of two straight synchronised
moves), unless the start or end already violates it (then only connectivity is kept).
The certificates are computed on arrays (`transition_check`): four link tables between the two
ends answer every stage of the searches (`transition_search`) without measuring a link again.

Real vehicles do not keep the schedule: PX4 accelerates (MPC_ACC_HOR), so a UAV lags its
straight line while it speeds up and leads it while it brakes, it starts a stage from within the
arrival tolerance of its last end, and gotos leave a few milliseconds apart. With an
`asynchrony` every certificate keeps that much of the range in hand (transition_check), and a
move that no rule certifies at cruise speed is tried again at slower paces (PACES), which lag
less; `stage_speeds_m_s` corrects the arrival times for the acceleration.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import transition_walk as tw
from .assign import assign_nodes
from .geometry import Box
from .rounds import RoundPlan
from .route import path_length_m
from .transition_check import Asynchrony, Ends
from .transition_search import MAX_SUBSET_MOVERS, search
from .transition_stage import (
    MOVE_EPS_M,
    Point,
    Stage,
    TransitionPlan,
    as_array,
    as_point,
    min_pair_m,
    move_s,
    stage_speeds_m_s,
)
from .vocab import Links, Slack

__all__ = [
    "Asynchrony",
    "Point",
    "stops_extra_m",
    "Stage",
    "TransitionPlan",
    "MAX_SUBSET_MOVERS",
    "RETRACT_FACTORS",
    "PACES",
    "retracted",
    "hop_holders",
    "keep_hop_order",
    "chain_ordered",
    "chain_link_margin_m",
    "connected",
    "links_certified",
    "separation_kept",
    "stage_speeds_m_s",
    "plan_transition",
]

RETRACT_FACTORS = (0.75, 0.5, 0.3, 0.15, 0.05)  # largest first: the least detour that is certified
# with an asynchrony, slower stages lag less (the lag bound goes with the square of the average
# speed): a move no rule certifies at cruise speed is tried again at these shares of it
PACES = (1.0, 0.5, 0.25)
SLACKS: tuple[Slack, ...] = ("full", "motion", "schedule")  # what a certificate keeps in hand, most first


def slack_asynchrony(asynchrony: Asynchrony | None, slack: Slack) -> Asynchrony | None:
    """The asynchrony a certificate keeps in hand at `slack` (see `_judged`)."""
    return {"full": asynchrony, "motion": asynchrony and replace(asynchrony, arrive_m=0.0, tracking_m=0.0),
            "schedule": None}[slack]


def paced(asynchrony: Asynchrony | None) -> list[tuple[float, Asynchrony | None]]:
    """(pace, the asynchrony at that pace) to certify at, cruise first: the slower paces only
    when the asynchrony models acceleration (they lag less)."""
    paces = PACES if asynchrony is not None and asynchrony.accel_m_s2 else PACES[:1]
    return [(p, None if asynchrony is None else replace(asynchrony, cruise_m_s=asynchrony.cruise_m_s * p))
            for p in paces]


def hop_holders(chain: Sequence[int], assignment: Mapping[str, int], pool: Iterable[str],
                master: str | None) -> list[str]:
    """The UAVs that held chain[1:], in hop order (the master holds the last hop). A node no
    pool UAV holds ends the list (the rest of the order is unknown)."""
    pool = list(pool)
    out: list[str] = []
    for i, node in enumerate(chain[1:], start=1):
        if i == len(chain) - 1 and master is not None:
            out.append(master)
            break
        holder = next((u for u in pool if assignment.get(u) == node and u not in out and u != master), None)
        if holder is None:
            break
        out.append(holder)
    return out


def keep_hop_order(old_holders: Sequence[str], new_chain: Sequence[int], new_master: str,
                   pool: Iterable[str]) -> dict[str, int]:
    """{uav: relay node} for the new chain's relays that the old holder of the same hop keeps."""
    pool = set(pool)
    fixed: dict[str, int] = {}
    for i, node in enumerate(new_chain[1:-1]):  # relay hop i + 1
        if i >= len(old_holders):
            break
        u = old_holders[i]
        if u in pool and u != new_master and u not in fixed:
            fixed[u] = int(node)
    return fixed


def chain_ordered(plan: RoundPlan, previous: RoundPlan | None, uav_nodes: Mapping[str, int],
                  xy_m: NDArray[np.float64]) -> RoundPlan:
    """`plan` with its relays and spares re-assigned so that each relay hop stays with the UAV
    that held it in `previous` (see `keep_hop_order`); the planner's own plan when there is no
    previous chain or no hop to keep. The master, its node and the busy holders never change."""
    if previous is None or plan.master is None or plan.master_node is None or not plan.chain or not previous.chain:
        return plan
    old = hop_holders(previous.chain, previous.assignment, previous.available, previous.master)
    fixed = keep_hop_order(old, plan.chain, plan.master, plan.available)
    if not fixed:
        return plan
    positions = {u: int(uav_nodes[u]) for u in plan.available}
    assignment = assign_nodes(xy_m, positions, plan.master, plan.master_node, [*plan.relays, *plan.spares], fixed)
    holders = {u: n for u, n in plan.assignment.items() if u not in plan.available}
    return replace(plan, assignment=assignment | holders)


def chain_link_margin_m(chain_points: Sequence[Point], base: Point, range_m: float) -> float:
    """`range_m` minus the longest link of base -> chain_points[0] -> ... -> chain_points[-1]."""
    pts = [base, *chain_points]
    return range_m - max((math.dist(a, b) for a, b in itertools.pairwise(pts)), default=0.0)


def _ends(start: Mapping[str, Point], end: Mapping[str, Point], base: Point, range_m: float,
          min_separation_m: float = 0.0) -> tuple[Ends, list[str]]:
    names = list(start)
    return Ends(as_array(start, names), as_array(end, names), np.array(base, dtype=np.float64), range_m, False,
                min_separation_m), names


def connected(points: Mapping[str, Point], base: Point, master: str, range_m: float) -> bool:
    """Some chain of UAVs, each link within `range_m` (3D), joins the base to the master."""
    if master not in points:
        return False
    e, names = _ends(points, points, base, range_m)
    return e.connected(np.zeros(len(names), dtype=bool), names.index(master))


def links_certified(start: Mapping[str, Point], end: Mapping[str, Point], base: Point, master: str,
                    range_m: float) -> bool:
    """A synchronised straight move start -> end keeps base and master joined at every instant:
    the links within range at both ends (convex lengths) connect them."""
    if master not in start:
        return False
    e, names = _ends(start, end, base, range_m)
    n = len(names)
    return e.stage_links_ok(np.zeros(n, dtype=bool), np.ones(n, dtype=bool), names.index(master))


def separation_kept(start: Mapping[str, Point], end: Mapping[str, Point], min_separation_m: float) -> bool:
    """No two UAVs of a synchronised straight move start -> end come closer than the minimum."""
    if len(start) < 2 or min_separation_m <= 0:
        return True
    e, names = _ends(start, end, (0.0, 0.0, 0.0), 0.0, min_separation_m)
    n = len(names)
    return e.stage_separation_m(np.zeros(n, dtype=bool), np.ones(n, dtype=bool)) >= min_separation_m


def retracted(points: NDArray[np.float64], which: NDArray[np.bool_], base: Point, factor: float) -> NDArray[np.float64]:
    """`points` with the horizontal offset from the base of the UAVs in `which` scaled by
    `factor`; altitudes unchanged."""
    out = points.copy()
    bxy = np.array(base[:2], dtype=np.float64)
    out[which, :2] = bxy + factor * (points[which, :2] - bxy)
    return out


SegmentFree = Callable[[str, Point, Point], bool]  # (uav, from, to): its straight leg is clear


@dataclass
class _Rule:
    """One call of `plan_transition`: the UAVs in mission order, the configurations as arrays."""

    names: list[str]
    order: list[str]  # the UAVs with a target
    start: NDArray[np.float64]
    end: NDArray[np.float64]
    base: Point
    master: int
    range_m: float
    planar: bool
    keep_links: bool
    min_separation_m: float
    cruise_m_s: float
    accel_m_s2: float | None
    min_speed_m_s: float
    asynchrony: Asynchrony | None
    keep_all: bool = False
    boxes: tuple[Box, ...] = ()

    def ends(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> Ends:
        return Ends(a, b, np.array(self.base, dtype=np.float64), self.range_m, self.planar,
                    self.min_separation_m, self.keep_links, self.asynchrony, self.keep_all, self.boxes)

    def stage(self, frm: NDArray[np.float64], to: NDArray[np.float64], us: Sequence[str],
              waypoint: bool = False) -> Stage:
        idx = {u: i for i, u in enumerate(self.names)}
        a = {u: as_point(frm[idx[u]]) for u in us}
        b = {u: as_point(to[idx[u]]) for u in us}
        speeds, t_s = stage_speeds_m_s(a, b, list(us), self.cruise_m_s, self.accel_m_s2, self.min_speed_m_s)
        return Stage(tuple(us), speeds, t_s, dict(b) if waypoint else {})

    def duration(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> Callable[[Sequence[int]], float]:
        d = np.sqrt(((b - a) ** 2).sum(axis=1))

        def of(us: Sequence[int]) -> float:
            longest = max((float(d[u]) for u in us), default=0.0)
            return 0.0 if longest <= MOVE_EPS_M else move_s(longest, self.cruise_m_s, self.accel_m_s2)
        return of

    def movers(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> list[int]:
        d = np.sqrt(((b - a) ** 2).sum(axis=1))
        return [self.names.index(u) for u in self.order if d[self.names.index(u)] > MOVE_EPS_M]


def plan_transition(start: Mapping[str, Point], targets: Mapping[str, Point], master: str, base: Point,
                    range_m: float, cruise_m_s: float, *, accel_m_s2: float | None = None,
                    min_separation_m: float = 0.0, min_speed_m_s: float = 0.5,
                    segment_free: SegmentFree | None = None,
                    asynchrony: Asynchrony | None = None, boxes: Sequence[Box] = (),
                    routes: Mapping[str, Sequence[Point]] | None = None, walk: bool = True) -> TransitionPlan:
    """The stages that take the UAVs in `start` to `targets` (see the module's rule).

    `start`: every flying UAV's position, in mission order; `targets`: where the round sends
    the movers (a subset of `start`; the others hold where they are). `segment_free`: whether a
    UAV's straight leg between two points is clear (obstacles, geofence); the legs of a
    retracted move, which end off the map's nodes, must be (without it: every leg is).
    `asynchrony`: how far the real vehicles may stray from the schedule (transition_check);
    without it they keep it exactly. `boxes`: what blocks the radios (transition_check).
    `routes`: per mover, the corners it turns at on its way round the boxes too tall for its
    layer (route.LayerRouter, the target itself left out); such a move is certified leg by leg
    (see `_routed`). `walk`: when nothing else is certified, try `_walk` (one UAV at a time,
    many stages: the slowest certified move there is)."""
    kw: dict[str, Any] = dict(accel_m_s2=accel_m_s2, min_separation_m=min_separation_m,
                              min_speed_m_s=min_speed_m_s, segment_free=segment_free,
                              asynchrony=asynchrony, boxes=tuple(boxes))
    whole_mesh = tw.everyone_joined(start, targets, master, base, range_m, kw["boxes"])
    p = _any_move(start, targets, master, base, range_m, cruise_m_s, kw, routes or {}, walk, whole_mesh)
    return replace(p, mesh=whole_mesh)


def _any_move(start: Mapping[str, Point], targets: Mapping[str, Point], master: str, base: Point, range_m: float,
              cruise_m_s: float, kw: dict[str, Any], routes: Mapping[str, Sequence[Point]], walk: bool,
              whole_mesh: bool) -> TransitionPlan:
    """`plan_transition` once its settings are gathered in `kw`."""
    corners = {u: list(cs) for u, cs in routes.items() if u in targets and cs}
    if not corners:
        p = _plan_leg(start, targets, master, base, range_m, cruise_m_s, **kw)
        if p.rule != "uncertified" or not walk:
            return p
        kept = tw.kept_links(start, targets, master, base, range_m, kw["boxes"])
        return tw.walk(start, {u: [t] for u, t in targets.items()}, master, base, range_m, cruise_m_s, kw, kept) or p
    kept = tw.kept_links(start, targets, master, base, range_m, kw["boxes"])
    first: TransitionPlan | None = None
    # the whole mesh where both ends have it (a spare out of it is unheard), else the master's chain
    for everyone in (True, False) if whole_mesh else (False,):
        for steps in tw.step_orders(start, targets, corners):
            p = _routed(start, steps, master, base, range_m, cruise_m_s, kw, kept, whole=first is None,
                        everyone=everyone)
            if p.rule == "routed":
                return p
            first = first or p
    # in to the base and out again on straight legs, if they are clear (a search over many
    # assignments asks without `walk`: it is rarely clear round a box, and dear to try)
    if walk and kw["segment_free"] is not None:
        p = _plan_leg(start, targets, master, base, range_m, cruise_m_s, **kw, straight=False)
        if p.rule == "retracted":
            return p
    walked = None if not walk else tw.walk(start, {u: [*corners.get(u, ()), t] for u, t in targets.items()}, master,
                                           base, range_m, cruise_m_s, kw, kept)
    if walked is not None:
        return walked
    # uncertified: one stage straight to the nodes (fly_route rounds the boxes), not the stops of
    # a failed sequence: a UAV cut off at a stop waits there unheard until the round times out,
    # where one flying on reaches its node and the chain there
    order = [u for u in start if u in targets]
    speeds, t_s = stage_speeds_m_s(start, dict(start) | dict(targets), order, cruise_m_s, kw["accel_m_s2"],
                                   kw["min_speed_m_s"])
    assert first is not None
    return TransitionPlan((Stage(tuple(order), speeds, t_s),), "uncertified", first.links)


_LINKS_ORDER: tuple[Links, ...] = ("none", "horizontal", "3d")
def _routed(start: Mapping[str, Point], steps: Sequence[Mapping[str, Point]], master: str, base: Point,
            range_m: float, cruise_m_s: float, kw: dict[str, Any], kept: str, whole: bool = True,
            everyone: bool = False) -> TransitionPlan:
    """A move round the boxes, flown as the flight flies it (one goto per leg): each step from
    one configuration (`transition_walk.step_orders`) to the next is a transition of its own,
    planned by the module's rule and flown to its end before the next starts. Every leg is
    straight, so every step's certificate is the straight-line one; the move is `"routed"` when
    every step is certified, else `"uncertified"` (its stages still fly the legs). When the
    move's own ends keep links (`kept`), a step whose ends do not is not certified: the corner
    would break what the move keeps. The stages of every step but the last stop short of the
    targets (`waypoints_m`). Without `whole` the steps after the first uncertified one are not
    planned (the plan is only asked whether it is certified). With `everyone` a step that keeps
    only the master's chain, not every UAV, is not certified either."""
    if kept != "none" and not whole and not tw.stops_joined(start, steps, master, base, range_m, kw, kept, everyone):
        return TransitionPlan((), "uncertified", "none")  # a stop cuts the chain: no step need be planned
    here = dict(start)
    stages: list[Stage] = []
    plans: list[TransitionPlan] = []
    for i, goal in enumerate(steps):
        moving = {u: p for u, p in goal.items() if i == len(steps) - 1 or math.dist(p, here[u]) > MOVE_EPS_M}
        p = _plan_leg(here, moving, master, base, range_m, cruise_m_s, **kw, retract=False)
        plans.append(p)
        last = i == len(steps) - 1
        stages += [st if last or st.waypoints_m else replace(st, waypoints_m={u: goal[u] for u in st.movers})
                   for st in p.stages]
        here |= goal
        if not whole and (p.rule == "uncertified" or (kept != "none" and p.links == "none")
                          or (everyone and not p.everyone)):
            break
    links = min((p.links for p in plans), key=_LINKS_ORDER.index)
    certified = (all(p.rule != "uncertified" and (p.everyone or not everyone) for p in plans)
                 and (kept == "none" or links != "none"))
    return TransitionPlan(tuple(stages), "routed" if certified else "uncertified", links,
                          min(p.pace for p in plans), all(p.everyone for p in plans),
                          slack=max((p.slack for p in plans), key=SLACKS.index))


def _plan_leg(start: Mapping[str, Point], targets: Mapping[str, Point], master: str, base: Point,
              range_m: float, cruise_m_s: float, *, accel_m_s2: float | None = None,
              min_separation_m: float = 0.0, min_speed_m_s: float = 0.5,
              segment_free: SegmentFree | None = None,
              asynchrony: Asynchrony | None = None, boxes: tuple[Box, ...] = (),
              straight: bool = True, retract: bool = True) -> TransitionPlan:
    """`plan_transition` for straight moves; without `straight` (some mover's straight way is
    blocked) only a retracted move, whose every leg `segment_free` clears, is certified; without
    `retract` (a step of a routed move: its way in and out would leave the route) none is."""
    radio_boxes = boxes
    names = list(start)
    order = [u for u in names if u in targets]
    end_d = dict(start) | {u: targets[u] for u in order}
    a, b = as_array(start, names), as_array(end_d, names)
    mi = names.index(master) if master in start else -1
    keep_sep = min_separation_m > 0 and min(min_pair_m(a), min_pair_m(b)) >= min_separation_m
    sep = min_separation_m if keep_sep else 0.0
    bs = np.array(base, dtype=np.float64)
    # the links between the radios' real positions where the ends have them, with the most slack in
    # hand the ends allow (`_judged`); at each slack, the whole mesh where both ends have it (every
    # UAV heard), else the chain to the master, retracted if it must be (a retraction that keeps
    # everyone is a long way round); only where the ends hold in 3D at no slack, on the plane
    attempts = [(keep, retract and not keep, j) for slack in SLACKS for keep in (True, False)
                if (j := _judged(a, b, bs, range_m, sep, asynchrony, keep, radio_boxes, mi, slack, False))]
    if not any(not keep for keep, _, _ in attempts):  # the chain does not hold in 3D: the plane's, if it does
        attempts += [(False, retract, j) for slack in SLACKS
                     if (j := _judged(a, b, bs, range_m, sep, asynchrony, False, radio_boxes, mi, slack, True))]
    if not attempts:  # nothing to keep
        attempts = [(False, retract, ("none", "full", asynchrony, Ends(a, b, bs, range_m, False, sep,
                                                                          asynchrony=asynchrony, boxes=radio_boxes)))]
    links: Links = "none"
    direct: TransitionPlan | None = None
    for keep, retract, (links, slack, asy0, first) in attempts:
        in_plane = links == "horizontal"
        for pace, asy in paced(asy0):
            r = _Rule(names, order, a, b, base, mi, range_m, in_plane, links != "none", sep,
                      cruise_m_s * pace, accel_m_s2, min_speed_m_s, asy, keep, radio_boxes)
            if direct is None:
                direct = TransitionPlan((r.stage(a, b, order),), "direct", links, slack=slack)
            if not (r.keep_links or r.min_separation_m > 0) and straight:
                return TransitionPlan((r.stage(a, b, order),), "direct", links, slack=slack)
            # at cruise speed the links are already measured
            e = first if pace == 1.0 else r.ends(a, b)
            found = search(e, r.movers(a, b), mi, names, r.duration(a, b)) if straight else None
            if found is not None:
                return TransitionPlan(_stages(r, a, b, found, final=True), found[0], links, pace, keep, slack=slack)
            for factor in RETRACT_FACTORS if retract else ():
                stages = _retracted(r, factor, segment_free)
                if stages is not None:
                    return TransitionPlan(stages, "retracted", links, pace, keep, slack=slack)
    assert direct is not None
    return TransitionPlan(direct.stages, "uncertified", links)


def _judged(a: NDArray[np.float64], b: NDArray[np.float64], base: NDArray[np.float64], range_m: float, sep: float,
            asynchrony: Asynchrony | None, keep_all: bool, boxes: tuple[Box, ...], master: int,
            slack: Slack, planar: bool) -> tuple[Links, Slack, Asynchrony | None, Ends] | None:
    """(links, slack, the asynchrony to certify with, the ends judged so) of a leg a -> b when its
    links (`planar`: on the plane, else in 3D) join the base to the master (`keep_all`: everyone)
    at both ends with `slack` in hand, else None. `"full"`: the whole asynchrony's; `"motion"`:
    only that of motion, lag and late gotos (the ends hold, but not by the arrival tolerance and
    tracking error); `"schedule"`: none. Without an asynchrony only `"full"` (there is no slack to
    give up). Where the ends hold at all there is a chain to keep: judged to keep nothing, a leg
    flies one unchecked stage, and on an 11 m radio less 1.5 m of slack at each end every round
    whose chain had one of the planner's 8.9 m links was such a stage (the chain broke in one)."""
    if asynchrony is None and slack != "full":
        return None
    asy = slack_asynchrony(asynchrony, slack)
    zero, one = np.zeros(len(a), dtype=bool), np.ones(len(a), dtype=bool)
    e = Ends(a, b, base, range_m, planar, sep, asynchrony=asy, keep_all=keep_all, boxes=boxes)
    if master >= 0 and e.connected(zero, master) and e.connected(one, master):
        return "horizontal" if planar else "3d", slack, asy, e
    return None


def _stages(r: _Rule, a: NDArray[np.float64], b: NDArray[np.float64], found: tuple[str, list[list[int]]],
            final: bool) -> tuple[Stage, ...]:
    """The Stages of a search's result between a and b; on the `final` leg the UAVs with a
    target that do not move arrive with the last stage (as in one direct stage)."""
    rule, groups = found
    here, out = a.copy(), []
    flown: set[str] = set()
    for k, g in enumerate(groups):
        if not g and not final:
            continue
        us = [r.names[i] for i in g]
        if final and rule != "sequential" and k == len(groups) - 1:
            us = [u for u in r.order if u not in flown]
        flown |= set(us)
        out.append(r.stage(here, b, us, waypoint=not final))
        here[g] = b[g]
    still = [u for u in r.order if u not in flown]
    if final and still:
        out.append(r.stage(here, b, still))
    return tuple(out)


def _retracted(r: _Rule, factor: float, segment_free: SegmentFree | None) -> tuple[Stage, ...] | None:
    """Retract (every UAV with a target towards the base by `factor`), the certified move
    between the retracted start and the retracted end, extend; None when a stage of it is not
    certified or a leg is not clear."""
    which = np.array([u in r.order for u in r.names], dtype=bool)
    if not which.any():
        return None
    ra, rb = retracted(r.start, which, r.base, factor), retracted(r.end, which, r.base, factor)
    zero = np.zeros(len(r.names), dtype=bool)
    if not (r.ends(r.start, ra).stage_ok(zero, which, r.master) and r.ends(rb, r.end).stage_ok(zero, which, r.master)):
        return None
    mid = r.ends(ra, rb)
    found = search(mid, r.movers(ra, rb), r.master, r.names, r.duration(ra, rb))
    if found is None:
        return None
    if segment_free is not None:
        legs = [(r.start, ra), (ra, rb), (rb, r.end)]
        for p, q in legs:
            for i, u in enumerate(r.names):
                moved = math.dist(p[i], q[i]) > MOVE_EPS_M
                if which[i] and moved and not segment_free(u, as_point(p[i]), as_point(q[i])):
                    return None
    return (r.stage(r.start, ra, r.order, waypoint=True), *_stages(r, ra, rb, found, final=False),
            r.stage(rb, r.end, r.order))


def stops_extra_m(plan: TransitionPlan, start: Mapping[str, Point], targets: Mapping[str, Point],
                  ways_m: Mapping[str, float] | None = None) -> float:
    """The horizontal metres a plan's stops short of the targets (a retracted move's way in
    towards the base and out again) add to every UAV's way from start to target: its straight
    line, or the length `ways_m` gives (its route round the boxes, whose corners are stops too)."""
    extra_m = 0.0
    for u, goal in targets.items():
        stops = [st.waypoints_m.get(u, goal)[:2] for st in plan.stages if u in st.movers]
        flown_m = path_length_m(start[u][:2], stops)
        way_m = (ways_m or {}).get(u, math.dist(start[u][:2], goal[:2]))
        extra_m += max(flown_m - way_m, 0.0)
    return extra_m
