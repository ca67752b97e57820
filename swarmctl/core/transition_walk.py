"""The moves the straight-line rule of `transition` cannot take: routes round boxes, and one UAV at
a time.

**Routed moves.** A mover whose straight way is blocked by a box too tall for its layer flies the
legs between its route's corners, one goto per leg. Every leg is straight, so a routed move is a
sequence of straight transitions between configurations, each certified by the module's rule;
`step_orders` proposes the sequences, most synchronised first:
  - *together*: every mover keeps the same share of its own way (route or straight line), the
    move stopping wherever some mover turns (the synchronised stage, bent at the corners);
  - *turns last*: the routed movers turn, corner by corner counted back from their targets,
    while the others wait; everyone arrives in the last step;
  - *others first*: the straight movers arrive first, then the routed ones turn;
  - *routed first*: the routed movers fly their whole way first, then the others arrive.

**The walk** (`walk`), the last resort: one UAV at a time, each stage certified, a mover flies as
far along its way as keeps the links (the rest of its current leg, else a share of it,
`WALK_SHARES`); the first UAV in mission order that can go, goes. Partway stops let the others
follow (a relay that cannot leave its hop yet moves once the next one has come closer), which no
move between the round's nodes allows; it is the slowest certified move (a stage per stop).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .geometry import Box
from .transition_check import Ends
from .transition_stage import MOVE_EPS_M, Point, Stage, TransitionPlan, as_array, as_point, stage_speeds_m_s
from .vocab import Links

__all__ = ["WALK_SHARES", "WALK_STAGES_PER_UAV", "everyone_joined", "kept_links", "step_orders", "stops_joined",
           "walk"]

SegmentFree = Callable[[str, Point, Point], bool]


def step_orders(start: Mapping[str, Point], targets: Mapping[str, Point],
                corners: Mapping[str, Sequence[Point]]) -> list[list[dict[str, Point]]]:
    """The step sequences of a routed move (see the module), each ending at `targets`."""
    return [_together(start, targets, corners), _turns_last(targets, corners),
            _others_first(start, targets, corners), _routed_first(targets, corners)]


def kept_links(start: Mapping[str, Point], targets: Mapping[str, Point], master: str, base: Point,
                range_m: float, boxes: tuple[Box, ...]) -> Links:
    """How a move's links are judged (the module's step 1): "3d" when the base and the master are
    joined in 3D at both its ends, else "horizontal" when they are on the plane, else "none"."""
    if master not in start:
        return "none"
    end = dict(start) | dict(targets)
    names = list(start)
    a, b, bs = as_array(start, names), as_array(end, names), np.array(base, dtype=np.float64)
    mi, zero, one = names.index(master), np.zeros(len(names), dtype=bool), np.ones(len(names), dtype=bool)
    models: tuple[tuple[Links, bool], ...] = (("3d", False), ("horizontal", True))
    for links, planar in models:
        e = Ends(a, b, bs, range_m, planar, 0.0, boxes=boxes)
        if e.connected(zero, mi) and e.connected(one, mi):
            return links
    return "none"


def _together(start: Mapping[str, Point], targets: Mapping[str, Point],
              corners: Mapping[str, Sequence[Point]]) -> list[dict[str, Point]]:
    """The configurations of a routed move flown as the synchronised stage would fly it: every
    mover keeps the same share of its own way (its route, or its straight line), and the move
    stops wherever some mover turns at a corner (so every leg between two stops is straight)."""
    ways = {u: [start[u], *corners.get(u, ()), t] for u, t in targets.items()}
    lengths = {u: sum(math.dist(a, b) for a, b in itertools.pairwise(w)) for u, w in ways.items()}
    shares: set[float] = set()
    for u, cs in corners.items():
        if lengths[u] > MOVE_EPS_M:
            done = itertools.accumulate(math.dist(a, b) for a, b in itertools.pairwise(ways[u]))
            shares |= {round(d / lengths[u], 6) for d, _ in zip(done, cs, strict=False)}
    steps = [{u: _snap(_along(w, share * lengths[u]), corners.get(u, ())) for u, w in ways.items()}
             for share in sorted(shares) if 0 < share < 1]
    return [*steps, dict(targets)]


def _snap(p: Point, corners: Sequence[Point]) -> Point:
    """A corner itself rather than the point a rounded share puts a few micrometres off it."""
    return next((c for c in corners if math.dist(c, p) < 1e-3), p)


def _along(way: Sequence[Point], d_m: float) -> Point:
    """The point `d_m` along the polyline `way`."""
    for a, b in itertools.pairwise(way):
        leg = math.dist(a, b)
        if d_m <= leg and leg > 0:
            s = d_m / leg
            return a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), a[2] + s * (b[2] - a[2])
        d_m -= leg
    return way[-1]


def _turns_last(targets: Mapping[str, Point], corners: Mapping[str, Sequence[Point]]) -> list[dict[str, Point]]:
    """The configurations of a routed move whose other movers wait: step i sends every routed
    mover to its corner i counted back from its target (so every mover reaches its target in the
    last step, together, and a mover with fewer corners starts turning later)."""
    k = max(len(cs) for cs in corners.values())
    steps = [{u: cs[i - (k - len(cs))] for u, cs in corners.items() if i >= k - len(cs)} for i in range(k)]
    return [*steps, dict(targets)]


def _others_first(start: Mapping[str, Point], targets: Mapping[str, Point],
                  corners: Mapping[str, Sequence[Point]]) -> list[dict[str, Point]]:
    """The movers with a straight way arrive first, then the routed ones turn (`_turns_last`)."""
    straight = {u: t for u, t in targets.items() if u not in corners and math.dist(t, start[u]) > MOVE_EPS_M}
    return ([straight] if straight else []) + _turns_last(targets, corners)


def _routed_first(targets: Mapping[str, Point], corners: Mapping[str, Sequence[Point]]) -> list[dict[str, Point]]:
    """The routed movers fly their whole way first (`_turns_last` without the others), then the
    others arrive."""
    *turns, _ = _turns_last(targets, corners)
    return [*turns, {u: targets[u] for u in corners}, dict(targets)]


WALK_SHARES = (1.0, 0.5, 0.25, 0.1)  # of the rest of a mover's current leg, longest first
WALK_STAGES_PER_UAV = 12


def everyone_joined(start: Mapping[str, Point], targets: Mapping[str, Point], master: str, base: Point,
                    range_m: float, boxes: tuple[Box, ...]) -> bool:
    """Every UAV is joined to the base (in 3D) at both ends of the move: the whole mesh is there
    to keep."""
    if master not in start:
        return False
    names = list(start)
    a, b = as_array(start, names), as_array(dict(start) | dict(targets), names)
    zero = np.zeros(len(names), dtype=bool)
    e = Ends(a, b, np.array(base, dtype=np.float64), range_m, False, 0.0, keep_all=True, boxes=boxes)
    return e.connected(zero, names.index(master)) and e.connected(~zero, names.index(master))


def stops_joined(start: Mapping[str, Point], steps: Sequence[Mapping[str, Point]], master: str, base: Point,
                  range_m: float, kw: dict[str, Any], kept: str, everyone: bool) -> bool:
    """Every configuration the steps stop at keeps the master (or, with `everyone`, every UAV)
    joined to the base, standing still: what every step's certificate needs at its ends."""
    names, here = list(start), dict(start)
    bs, mi = np.array(base, dtype=np.float64), list(start).index(master)
    zero = np.zeros(len(names), dtype=bool)
    for goal in steps[:-1]:
        here |= goal
        a = as_array(here, names)
        e = Ends(a, a, bs, range_m, kept == "horizontal", 0.0, asynchrony=kw["asynchrony"], keep_all=everyone,
                 boxes=kw["boxes"])
        if not e.connected(zero, mi):
            return False
    return True


def walk(start: Mapping[str, Point], ways: Mapping[str, Sequence[Point]], master: str, base: Point,
          range_m: float, cruise_m_s: float, kw: dict[str, Any], kept: Links) -> TransitionPlan | None:
    """The last resort: one UAV at a time, each stage certified, a mover flies as far along its
    way (its route's legs, the target last) as keeps the links: the whole rest of its current
    leg, else a share of it (`WALK_SHARES`); the first UAV in mission order that can go, goes.
    Partway stops let the others follow (a relay that cannot leave its hop yet moves once the
    next one has come closer), which no move between the round's nodes alone allows. None
    when every UAV is stuck, or after `WALK_STAGES_PER_UAV` stages a UAV."""
    if kept == "none" or master not in start:
        return None
    names = list(start)
    mi = names.index(master)
    bs = np.array(base, dtype=np.float64)
    here = as_array(start, names)
    everyone = kept == "3d" and everyone_joined(start, {u: w[-1] for u, w in ways.items() if u in start}, master,
                                                base, range_m, kw["boxes"])
    # a UAV that stays where it is arrives with the last stage, as in one direct stage
    still = [u for u in names if u in ways and all(math.dist(p, start[u]) <= MOVE_EPS_M for p in ways[u])]
    for keep_all in (True, False) if everyone else (False,):  # the whole mesh first, as the rule does
        at = here.copy()
        # the points still to reach, in order
        left = {u: list(w) for u, w in ways.items() if u in start and u not in still}
        stages: list[Stage] = []
        while any(left.values()) and len(stages) < WALK_STAGES_PER_UAV * len(left):
            step = walk_step(names, at, left, mi, bs, range_m, kw, kept, keep_all)
            if step is None:
                break
            u, to, final = step
            i = names.index(u)
            speeds, t_s = stage_speeds_m_s({u: as_point(at[i])}, {u: to}, [u], cruise_m_s, kw["accel_m_s2"],
                                           kw["min_speed_m_s"])
            stages.append(Stage((u,), speeds, t_s, {} if final else {u: to}))
            at[i] = to
        if not any(left.values()):
            if still:
                last = stages.pop() if stages else None
                us = [*(last.movers if last else ()), *still]
                stages.append(Stage(tuple(u for u in names if u in us),
                                    (last.speeds_m_s if last else {}) | {u: cruise_m_s for u in still},
                                    last.duration_s if last else 0.0, last.waypoints_m if last else {}))
            return TransitionPlan(tuple(stages), "walked", kept, 1.0, keep_all)
    return None


def walk_step(names: list[str], here: NDArray[np.float64], left: dict[str, list[Point]], mi: int,
               base: NDArray[np.float64], range_m: float, kw: dict[str, Any], kept: str,
               everyone: bool) -> tuple[str, Point, bool] | None:
    """The next stage of `walk`: (uav, where it stops, whether that is its target)."""
    zero = np.zeros(len(names), dtype=bool)
    for u in names:
        way = left.get(u)
        if not way:
            continue
        i = names.index(u)
        frm, leg_end = as_point(here[i]), way[0]
        for share in WALK_SHARES:
            to = leg_end if share == 1.0 else tuple(float(frm[k] + share * (leg_end[k] - frm[k])) for k in range(3))
            if math.dist(frm, to) <= MOVE_EPS_M:
                continue
            free = kw["segment_free"]
            if free is not None and not free(u, frm, to):
                continue
            b = here.copy()
            b[i] = to
            e = Ends(here, b, base, range_m, kept == "horizontal", float(kw["min_separation_m"]),
                     asynchrony=kw["asynchrony"], keep_all=everyone, boxes=kw["boxes"])
            moving = zero.copy()
            moving[i] = True
            if e.stage_ok(zero, moving, mi):
                if share == 1.0:
                    way.pop(0)
                return u, (to[0], to[1], to[2]), share == 1.0 and not way
    return None
