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
     one synchronised stage (`rule="direct"`).
  2. Else the one-stage move if it is certified (`"direct"`).
  3. Else two stages: stage 1 moves a subset S of the movers while the others hold, stage 2
     moves the rest; both must be certified. With at most `MAX_SUBSET_MOVERS` movers every
     subset is tried, else only the movers off / on one start path (those whose move keeps the
     old chain go first). The shortest certified pair wins (ties: the lowest subset in mission
     order), `"staged"`.
  4. Else one mover at a time, each step certified, picking the first mover in mission order
     whose move alone is certified (`"sequential"`).
  5. Else one synchronised stage, reported as `"uncertified"`.
Separation: when `min_separation_m` > 0, a stage is also required to keep every pair of UAVs at
least that far apart all the way (closed-form closest approach of two straight synchronised
moves), unless the start or end already violates it (then only connectivity is kept).

What the model leaves out: PX4 accelerates (MPC_ACC_HOR), so a UAV lags its straight-line
schedule by up to v^2 / (2 a) while it speeds up and brakes; `stage_speeds_m_s` corrects the
arrival times for it but not the shape in between. The bench measures what this costs.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from .assign import assign_nodes
from .rounds import RoundPlan

__all__ = [
    "Point",
    "Stage",
    "TransitionPlan",
    "MAX_SUBSET_MOVERS",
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

Point = tuple[float, float, float]  # east, north, up (m)
MAX_SUBSET_MOVERS = 10  # 2^10 subsets of a few link checks each: well under a millisecond per subset
_MOVE_EPS_M = 1e-6


@dataclass(frozen=True)
class Stage:
    movers: tuple[str, ...]  # in mission order
    speeds_m_s: dict[str, float]  # per mover: the speed to set before its goto
    duration_s: float  # planned (synchronised) duration


@dataclass(frozen=True)
class TransitionPlan:
    stages: tuple[Stage, ...]
    rule: str  # direct, staged, sequential, uncertified
    links: str = "3d"  # how the links were judged: 3d, horizontal, none (nothing to keep)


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
    return range_m - max((_dist(a, b) for a, b in itertools.pairwise(pts)), default=0.0)


def _dist(a: Point, b: Point) -> float:
    return math.dist(a, b)


def _linked(points: Mapping[str, Point], base: Point, range_m: float) -> dict[str, set[str]]:
    """Adjacency over the UAVs and "base" (the key "" holds the base's neighbours)."""
    names = list(points)
    adj: dict[str, set[str]] = {u: set() for u in [*names, ""]}
    for u in names:
        if _dist(points[u], base) <= range_m:
            adj[""].add(u)
            adj[u].add("")
    for u, v in itertools.combinations(names, 2):
        if _dist(points[u], points[v]) <= range_m:
            adj[u].add(v)
            adj[v].add(u)
    return adj


def _reaches(adj: Mapping[str, set[str]], master: str) -> bool:
    seen, todo = {""}, [""]
    while todo:
        for v in adj[todo.pop()]:
            if v not in seen:
                seen.add(v)
                todo.append(v)
    return master in seen


def connected(points: Mapping[str, Point], base: Point, master: str, range_m: float) -> bool:
    """Some chain of UAVs, each link within `range_m` (3D), joins the base to the master."""
    return master in points and _reaches(_linked(points, base, range_m), master)


def links_certified(start: Mapping[str, Point], end: Mapping[str, Point], base: Point, master: str,
                    range_m: float) -> bool:
    """A synchronised straight move start -> end keeps base and master joined at every instant:
    the links within range at both ends (convex lengths) connect them."""
    a, b = _linked(start, base, range_m), _linked(end, base, range_m)
    both = {u: a[u] & b[u] for u in a}
    return master in start and _reaches(both, master)


def _closest_m(a0: Point, a1: Point, b0: Point, b1: Point) -> float:
    """Closest approach of two points moving straight and synchronised (s in [0, 1])."""
    d0 = [p - q for p, q in zip(a0, b0, strict=True)]
    dd = [(p1 - p0) - (q1 - q0) for p0, p1, q0, q1 in zip(a0, a1, b0, b1, strict=True)]
    vv = sum(x * x for x in dd)
    s = 0.0 if vv == 0 else min(1.0, max(0.0, -sum(x * y for x, y in zip(d0, dd, strict=True)) / vv))
    return math.sqrt(sum((x + s * y) ** 2 for x, y in zip(d0, dd, strict=True)))


def separation_kept(start: Mapping[str, Point], end: Mapping[str, Point], min_separation_m: float) -> bool:
    return all(_closest_m(start[u], end[u], start[v], end[v]) >= min_separation_m
               for u, v in itertools.combinations(list(start), 2))


def _min_pair_m(points: Mapping[str, Point]) -> float:
    return min((_dist(points[u], points[v]) for u, v in itertools.combinations(list(points), 2)),
               default=math.inf)


def _move_s(d_m: float, cruise_m_s: float, accel_m_s2: float | None) -> float:
    """Time of a straight move at cruise speed, with speeding up and braking when accel is known."""
    return d_m / cruise_m_s + (cruise_m_s / accel_m_s2 if accel_m_s2 else 0.0)


def stage_speeds_m_s(start: Mapping[str, Point], end: Mapping[str, Point], movers: Sequence[str],
                     cruise_m_s: float, accel_m_s2: float | None = None,
                     min_speed_m_s: float = 0.5) -> tuple[dict[str, float], float]:
    """(speed per mover, stage duration): the longest move at cruise speed sets the duration T,
    every other mover flies so that its move lasts T as well.

    With `accel_m_s2` a move of d at top speed v lasts d/v + v/a (speeding up and braking), so
    v is the smaller root of v^2/a - T v + d = 0. Speeds never go below `min_speed_m_s` (PX4
    refuses tiny speeds; such a UAV has almost nowhere to go and arrives a little early)."""
    d = {u: _dist(start[u], end[u]) for u in movers}
    longest = max(d.values(), default=0.0)
    if longest <= _MOVE_EPS_M:
        return {u: cruise_m_s for u in movers}, 0.0
    t_s = _move_s(longest, cruise_m_s, accel_m_s2)
    speeds: dict[str, float] = {}
    for u in movers:
        if accel_m_s2:
            disc = max(0.0, t_s * t_s - 4.0 * d[u] / accel_m_s2)
            v = (t_s - math.sqrt(disc)) * accel_m_s2 / 2.0
        else:
            v = d[u] / t_s
        speeds[u] = min(cruise_m_s, max(min_speed_m_s, v))
    return speeds, t_s


@dataclass(frozen=True)
class _Problem:
    start: Mapping[str, Point]
    end: Mapping[str, Point]  # every UAV; holders' end is their start
    base: Point
    master: str
    range_m: float
    keep_links: bool
    planar: bool  # links judged by horizontal distance
    min_separation_m: float  # 0: not kept


def _flat(points: Mapping[str, Point]) -> dict[str, Point]:
    return {u: (x, y, 0.0) for u, (x, y, _) in points.items()}


def _stage_ok(p: _Problem, frm: Mapping[str, Point], to: Mapping[str, Point]) -> bool:
    a, b, base = (_flat(frm), _flat(to), (p.base[0], p.base[1], 0.0)) if p.planar else (frm, to, p.base)
    if p.keep_links and not links_certified(a, b, base, p.master, p.range_m):
        return False
    return p.min_separation_m <= 0 or separation_kept(frm, to, p.min_separation_m)


def _after(frm: Mapping[str, Point], p: _Problem, movers: Iterable[str]) -> dict[str, Point]:
    out = dict(frm)
    for u in movers:
        out[u] = p.end[u]
    return out


def plan_transition(start: Mapping[str, Point], targets: Mapping[str, Point], master: str, base: Point,
                    range_m: float, cruise_m_s: float, *, accel_m_s2: float | None = None,
                    min_separation_m: float = 0.0, min_speed_m_s: float = 0.5) -> TransitionPlan:
    """The stages that take the UAVs in `start` to `targets` (see the module's rule).

    `start`: every flying UAV's position, in mission order; `targets`: where the round sends
    the movers (a subset of `start`; the others hold where they are)."""
    order = [u for u in start if u in targets]
    movers = [u for u in order if _dist(start[u], targets[u]) > _MOVE_EPS_M]
    end = dict(start) | {u: targets[u] for u in order}
    flat_base = (base[0], base[1], 0.0)
    in_3d = connected(start, base, master, range_m) and connected(end, base, master, range_m)
    in_plane = connected(_flat(start), flat_base, master, range_m) and connected(_flat(end), flat_base, master, range_m)
    keep_sep = min_separation_m > 0 and min(_min_pair_m(start), _min_pair_m(end)) >= min_separation_m
    p = _Problem(start, end, base, master, range_m, in_3d or in_plane, not in_3d and in_plane,
                 min_separation_m if keep_sep else 0.0)

    def stage(frm: Mapping[str, Point], us: Sequence[str]) -> Stage:
        speeds, t_s = stage_speeds_m_s(frm, end, us, cruise_m_s, accel_m_s2, min_speed_m_s)
        return Stage(tuple(us), speeds, t_s)

    links = "3d" if in_3d else "horizontal" if in_plane else "none"
    direct = TransitionPlan((stage(start, order),), "direct", links)
    if not (p.keep_links or p.min_separation_m > 0) or _stage_ok(p, start, end):
        return direct
    best: tuple[float, list[str]] | None = None
    for first in _candidate_subsets(p, movers):
        mid = _after(start, p, first)
        if not (_stage_ok(p, start, mid) and _stage_ok(p, mid, end)):
            continue
        rest = [u for u in movers if u not in first]
        total = stage(start, first).duration_s + stage(mid, rest).duration_s
        if best is None or total < best[0] - 1e-9:
            best = (total, first)
    if best is not None:
        first = best[1]
        mid = _after(start, p, first)
        rest = [u for u in order if u not in first]  # the non-movers arrive with stage 2
        return TransitionPlan((stage(start, first), stage(mid, rest)), "staged", links)
    seq = _sequential(p, movers)
    if seq is not None:
        stages, here = [], dict(start)
        for u in seq:
            stages.append(stage(here, [u]))
            here = _after(here, p, [u])
        still = [u for u in order if u not in seq]
        if still:
            stages.append(stage(here, still))
        return TransitionPlan(tuple(stages), "sequential", links)
    return TransitionPlan(direct.stages, "uncertified", links)


def _candidate_subsets(p: _Problem, movers: Sequence[str]) -> Iterable[list[str]]:
    """Non-empty proper subsets of the movers to fly first, in a fixed order."""
    if len(movers) <= MAX_SUBSET_MOVERS:
        for mask in range(1, (1 << len(movers)) - 1):
            yield [u for i, u in enumerate(movers) if mask >> i & 1]
        return
    path = _path(_linked(p.start, p.base, p.range_m), p.master)
    off = [u for u in movers if u not in path]
    on = [u for u in movers if u in path]
    for first in (off, on):
        if first and len(first) < len(movers):
            yield first


def _path(adj: Mapping[str, set[str]], master: str) -> set[str]:
    """The UAVs of a shortest base -> master path (breadth first, neighbours in sorted order)."""
    prev: dict[str, str] = {"": ""}
    todo = [""]
    while todo:
        nxt: list[str] = []
        for u in todo:
            for v in sorted(adj[u]):
                if v not in prev:
                    prev[v] = u
                    nxt.append(v)
        todo = nxt
    if master not in prev:
        return set()
    out, u = set(), master
    while u != "":
        out.add(u)
        u = prev[u]
    return out


def _sequential(p: _Problem, movers: Sequence[str]) -> list[str] | None:
    """Movers one at a time, each single move certified; None when no such order is found
    greedily (first certified mover in mission order at every step)."""
    here, left, seq = dict(p.start), list(movers), []
    while left:
        u = next((u for u in left if _stage_ok(p, here, _after(here, p, [u]))), None)
        if u is None:
            return None
        seq.append(u)
        here = _after(here, p, [u])
        left.remove(u)
    return seq
