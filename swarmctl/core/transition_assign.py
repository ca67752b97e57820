"""Which UAV takes which of a round's nodes, chosen so that the move there can be certified.

The planner fixes the round's nodes (the chain, the spares' nodes); `transition.chain_ordered`
then gives each relay hop to the UAV that held it. That is the move that keeps most links, but
not always one the transition rule can certify: when the chain swings from one side of a box to
the other, every relay must cross the box's radio shadow, and with the fleet no larger than the
chain no order of moves keeps the master heard. Handing the same nodes to other UAVs can (on the
bundled demo, round 1: the relays taking the new chain's hops in reverse order certify a move
that the kept order cannot).

`certified_assignment` keeps the given assignment when its move is certified; else it tries the
other ways to hand the same nodes to the same UAVs (the master and the busy UAVs keep theirs),
every one of them when there are at most `MAX_PERMUTED` UAVs to hand them to, else the reversed
hop order and the least-travel one; cheapest straight travel first, the first certified wins,
and one that keeps every UAV in the mesh beats one that keeps the master's chain alone (a spare
cut off is unheard, and PX4 flies it home by itself); none may leave a UAV out of the mesh at
the nodes when the given one does not. Failing that, the spares hold at the nodes
they are at while the chain moves (they cover nothing new this round, but stay heard).
When none is, the given assignment is flown one UAV at a time if that is certified (the
transition rule's slowest resort, `walk`), else its uncertified move stands. `certified_round`
then tries the planner's other rounds (short steps), and only when none keeps everyone heard
folds the policy's round (transition_fold: in to the base along the links and out again). Pure:
the caller passes the transition rule as a function of the start and the goals.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from .rounds import RoundPlan
from .transition import Point, SegmentFree, TransitionPlan, plan_transition

__all__ = ["Fold", "MAX_PERMUTED", "MAX_TRIED", "RouteOf", "certified_assignment", "certified_round", "corners_of",
           "grade", "routed_rule", "straight_of"]

MAX_PERMUTED = 5  # 120 assignments at most; above it the few structured alternatives
MAX_TRIED = 24  # transition plans per uncertified round, at most (4 free UAVs: every order)

# (start, goals, walk): the transition rule; `walk` lets it fall back on one UAV at a time
Transition = Callable[[Mapping[str, Point], Mapping[str, Point], bool], TransitionPlan]
# (start, goals): the folded move (transition_fold), None when there is none
Fold = Callable[[Mapping[str, Point], Mapping[str, Point]], TransitionPlan | None]


def certified_assignment(plan: RoundPlan, start: Mapping[str, Point], goal_of: Callable[[str, int], Point],
                         transition: Transition, nodes_now: Mapping[str, int] | None = None,
                         tries: int = MAX_TRIED) -> tuple[RoundPlan, TransitionPlan]:
    """(the plan, possibly with its free UAVs' nodes handed round, and the move's transition).

    `start`: every flying UAV's position; `goal_of(uav, node)`: where `uav` stands at `node` (its
    own layer); `transition(start, goals, walk)`: the transition rule (`plan_transition` with the
    round's settings); `tries`: how many other hand-rounds to plan at most."""
    goals = {u: goal_of(u, n) for u, n in plan.assignment.items() if u in start}
    first = transition(start, goals, False)
    if grade(first) == 2:
        return plan, first
    best = (plan, first)
    free = [u for u in plan.available if u in start and u != plan.master and u in plan.assignment]
    if len(free) >= 2:
        nodes = [plan.assignment[u] for u in free]
        for order in itertools.islice(_alternatives(free, nodes, start, goal_of, plan.chain), tries):
            assignment = dict(plan.assignment) | dict(zip(free, order, strict=True))
            t = transition(start, {u: goal_of(u, n) for u, n in assignment.items() if u in start}, False)
            if first.mesh and not t.mesh:
                continue  # it would leave somebody out of the mesh at the nodes themselves
            if grade(t) > grade(best[1]):
                best = (replace(plan, assignment=assignment), t)
                if grade(t) == 2:
                    return best
    held = _spares_hold(plan, best[0], nodes_now or {}, start)
    if held is not None:  # the spares stay where they are (still in the mesh), the chain moves
        t = transition(start, {u: goal_of(u, n) for u, n in held.assignment.items() if u in start}, False)
        if grade(t) > grade(best[1]) and (t.mesh or not first.mesh):
            return held, t
    if grade(best[1]) == 0:  # the given nodes one UAV at a time (many stages) before giving up
        walked = transition(start, goals, True)
        if grade(walked) > 0:
            return plan, walked
    return best


def certified_round(plan: RoundPlan, others: Iterable[RoundPlan], start: Mapping[str, Point],
                    goal_of: Callable[[str, int], Point], transition: Transition,
                    nodes_now: Mapping[str, int] | None = None,
                    tries: int = MAX_TRIED, fold: Fold | None = None,
                    homes: Mapping[str, Point] | None = None) -> tuple[RoundPlan, TransitionPlan]:
    """`certified_assignment` of `plan`; when that cannot keep every UAV heard, the same for
    each of `others` in turn (other rounds, e.g. `RoundPlanner.short_steps`, drawn only when
    needed), and the first that keeps everyone wins, else the best graded, `plan` on ties.
    Like the hand-rounds, another round may not leave a UAV out of the mesh at its nodes when
    `plan`'s nodes keep them all. Each other round gets `tries // 4` hand-rounds (a round
    that needs many is unlikely to be the one). When none keeps everyone, `fold(start, goals)`
    (transition_fold, the slowest move there is) flies `plan`'s nodes if it can.

    `homes`: the UAVs of `start` that are not in the round (leavers still in the air) and the
    point over each one's home at its layer. The move flies them there with everyone else: they
    relay all the way, and once over their homes they are joined to the base by themselves, so
    nobody is left joined only through them when they go down (held still instead, a relay's
    leave cut off the UAVs beyond it as soon as it flew home; the fold, which needs a target for
    every UAV, could not fly such a round at all). Held still is kept only when that keeps more
    UAVs heard."""
    if not homes:
        return _certified_round(plan, others, start, goal_of, transition, nodes_now, tries, fold, {})
    homeward_others, still_others = itertools.tee(others)

    def homeward(s: Mapping[str, Point], goals: Mapping[str, Point], walk: bool) -> TransitionPlan:
        return transition(s, {**goals, **homes}, walk)
    flown = _certified_round(plan, homeward_others, start, goal_of, homeward, nodes_now, tries, fold, homes)
    if flown[1].everyone:
        return flown
    held = _certified_round(plan, still_others, start, goal_of, transition, nodes_now, tries, None, {})
    return held if (held[1].everyone, grade(held[1])) > (flown[1].everyone, grade(flown[1])) else flown


def _certified_round(plan: RoundPlan, others: Iterable[RoundPlan], start: Mapping[str, Point],
                     goal_of: Callable[[str, int], Point], transition: Transition,
                     nodes_now: Mapping[str, int] | None, tries: int, fold: Fold | None,
                     homes: Mapping[str, Point]) -> tuple[RoundPlan, TransitionPlan]:
    best = certified_assignment(plan, start, goal_of, transition, nodes_now, tries)
    if grade(best[1]) == 2:
        return best
    mesh = best[1].mesh
    for other in others:
        got = certified_assignment(other, start, goal_of, transition, nodes_now, tries // 4)
        if mesh and not got[1].mesh:
            continue
        if grade(got[1]) > grade(best[1]):
            best = got
            if grade(got[1]) == 2:
                return best
    if fold is not None:
        goals = {u: goal_of(u, n) for u, n in plan.assignment.items() if u in start} | dict(homes)
        folded = fold(start, goals)
        if folded is not None and grade(folded) > grade(best[1]):
            return plan, folded
    return best


def _spares_hold(given: RoundPlan, best: RoundPlan, nodes_now: Mapping[str, int],
                 start: Mapping[str, Point]) -> RoundPlan | None:
    """`best` with every spare (a pool UAV whose node is not on the chain) kept at the node it is
    at; None when there is no spare to keep or its node is not known, or when then nobody would
    move at all (the planner, asked again from the same places, would plan the same round)."""
    chain = set(given.chain)
    spares = [u for u in given.available if u in start and u != given.master and u in best.assignment
              and best.assignment[u] not in chain and u in nodes_now and best.assignment[u] != nodes_now[u]]
    if not spares:
        return None
    held = dict(best.assignment) | {u: nodes_now[u] for u in spares}
    if all(nodes_now.get(u) == n for u, n in held.items()):
        return None  # nobody would move: the same plan would come back round after round
    return replace(best, assignment=held)


def grade(t: TransitionPlan) -> int:
    """2: certified, keeping every UAV the ends let it keep; 1: certified for the master's chain
    while a spare could have stayed in the mesh (it drops out, unheard); 0: uncertified."""
    if t.rule == "uncertified":
        return 0
    return 2 if t.everyone or not t.mesh else 1


def _alternatives(free: Sequence[str], nodes: Sequence[int], start: Mapping[str, Point],
                  goal_of: Callable[[str, int], Point], chain: Sequence[int]) -> Iterator[tuple[int, ...]]:
    """The other ways to hand `nodes` to `free` (the given one, `nodes` itself, left out),
    cheapest total straight travel first: every permutation for a few UAVs; else the chain's
    hops in reverse order (the relays ranked by the hop they are given) and the least-travel
    assignment."""
    given = tuple(nodes)
    cost = np.array([[math.dist(start[u], goal_of(u, n)) for n in given] for u in free], dtype=np.float64)
    if len(free) <= MAX_PERMUTED:
        orders = set(itertools.permutations(given))
    else:
        hop = {n: i for i, n in enumerate(chain)}
        relays = sorted((k for k, n in enumerate(given) if n in hop), key=lambda k: hop[given[k]])
        flipped = list(given)
        for k, j in zip(relays, reversed(relays), strict=True):
            flipped[k] = given[j]
        rows, cols = linear_sum_assignment(cost)
        least = [given[0]] * len(given)
        for r, c in zip(rows, cols, strict=True):
            least[int(r)] = given[int(c)]
        orders = {tuple(flipped), tuple(least)}
    orders.discard(given)
    col = {n: k for k, n in enumerate(given)}  # a node given twice (the base) costs the same either way

    def travel(order: tuple[int, ...]) -> float:
        return float(sum(cost[i, col[n]] for i, n in enumerate(order)))
    yield from sorted(orders, key=lambda o: (travel(o), o))


RouteOf = Callable[[str, Point, Point], Sequence[tuple[float, float]]]  # (uav, from, to): its route


def corners_of(route_of: RouteOf, start: Mapping[str, Point], goals: Mapping[str, Point]) -> dict[str, list[Point]]:
    """Per mover whose way is not straight, the corners it turns at (at its goal's height), for
    `plan_transition(routes=)`. A UAV whose start lies in a box (a GPS glitch) has none: the
    flight flies it straight and says so."""
    out: dict[str, list[Point]] = {}
    for u, g in goals.items():
        try:
            legs = route_of(u, start[u], g)[:-1]
        except ValueError:
            continue
        if legs:
            out[u] = [(float(x), float(y), g[2]) for x, y in legs]
    return out


def straight_of(route_of: RouteOf) -> SegmentFree:
    """Whether a UAV's straight leg is clear: its route is that leg alone (an end inside a box
    has no clear leg)."""
    def clear(u: str, a: Point, b: Point) -> bool:
        try:
            return len(route_of(u, a, b)) == 1
        except ValueError:
            return False
    return clear


def routed_rule(master: str, base: Point, range_m: float, cruise_m_s: float, route_of: RouteOf,
                segment_free: SegmentFree, **settings: Any) -> Transition:
    """The transition rule as `certified_assignment` asks for it: `plan_transition` with the
    round's settings, every mover's route round the boxes from `route_of`."""
    def rule(start: Mapping[str, Point], goals: Mapping[str, Point], walk: bool) -> TransitionPlan:
        return plan_transition(start, goals, master, base, range_m, cruise_m_s, segment_free=segment_free,
                               routes=corners_of(route_of, start, goals), walk=walk, **settings)
    return rule
