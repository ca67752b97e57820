"""The move of last resort that keeps every UAV heard: fold the swarm up its link tree onto the
base, then unfold it down the target's link tree.

When the chain must swing to the other side of a box that blocks the radios, and the fleet is no
larger than the chain, no order of straight moves between the round's nodes keeps everyone
heard (every relay crosses the box's shadow), nor do the rule's detours (`transition`: retracted
lines cross the box; `transition_walk`: partway stops). Yet a move is always certifiable when
both ends have every UAV joined to the base by links that hold standing still:

- **Fold.** Take a tree of the start's links rooted at the base (fewest hops, the shortest link
  on ties). Deepest level first, every UAV of the level, with the UAVs already folded onto it
  (they stand over it on their own layers), flies to the point over its parent, at its own
  height. The parent holds still in that stage, so the link to it shortens all the way (the
  horizontal gap falls linearly, the height gap stays) and its segment sweeps along the old
  link's own segment, which no box crossed; the UAVs riding along keep their horizontal offset
  (none) and their height gaps. After the first level's stage everyone stands over the base.
- **Unfold.** The reverse on a tree of the end's links: level by level from the base, every UAV
  whose target lies in a subtree flies from over the subtree's root's parent to over its root
  (the UAV whose target that root is arrives there), at its own height.

The argument above is the intuition, not the certificate: every stage is checked like any other
(`transition_check.Ends.stage_ok`: links with the asynchrony's slack in hand, the boxes, the
separation) and every leg by `segment_free`; a stage that fails makes the fold fail (None). The
price is time: one stage per level of each tree (the bundled six-UAV patrol: about ten), and
every UAV flies to the base and out again. So the flight asks for it only after the policy's
round and the planner's short steps have failed (`transition_assign.certified_round`).

Stacked over a point the UAVs are kept apart by their layers alone: the separation check
requires the layers to be `min_separation_m` apart (the mission's own word on how close is safe).
A UAV that holds still (no target) or is not joined to the base at both ends makes the fold fail:
it could not follow.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .geometry import Box
from .transition import SLACKS, Point, SegmentFree, paced, slack_asynchrony
from .transition_check import Asynchrony, Ends
from .transition_stage import MOVE_EPS_M, Stage, TransitionPlan, as_array, as_point, min_pair_m, stage_speeds_m_s
from .transition_walk import kept_links

__all__ = ["fold", "link_tree"]


def link_tree(points: NDArray[np.float64], adj: NDArray[np.bool_], base_links: NDArray[np.bool_]) -> list[int] | None:
    """Each UAV's parent in a breadth-first tree of the links `adj` (UAV-UAV) and `base_links`
    (UAV-base) rooted at the base (-1: the base; among the parents of fewest hops, the nearest);
    None when some UAV is not joined to the base."""
    n = len(points)
    parent = [-2] * n
    level = [i for i in range(n) if base_links[i]]
    for i in level:
        parent[i] = -1
    while level:
        nxt: list[int] = []
        for j in range(n):
            if parent[j] != -2:
                continue
            near = [i for i in level if adj[i, j]]
            if near:
                parent[j] = min(near, key=lambda i: (math.dist(points[i][:2], points[j][:2]), i))
                nxt.append(j)
        level = nxt
    return None if -2 in parent else parent


def _depths(parent: list[int]) -> list[int]:
    out = []
    for i in range(len(parent)):
        d, k = 0, i
        while k >= 0:
            d, k = d + 1, parent[k]
        out.append(d)
    return out


def _ancestor(parent: list[int], depth: list[int], i: int, level: int) -> int:
    """The ancestor of i at `level` (i itself at its own depth; -1: the base at level 0)."""
    k = i
    while k >= 0 and depth[k] > level:
        k = parent[k]
    return k


def _configurations(a: NDArray[np.float64], b: NDArray[np.float64], base: Point, up: list[int],
                    down: list[int]) -> list[tuple[NDArray[np.float64], list[int]]]:
    """The stops of the fold (tree `up` of the start) and the unfold (tree `down` of the end):
    per stage, the configuration it ends at and its movers."""
    n = len(a)
    bxy = np.array(base[:2], dtype=np.float64)
    du, dd = _depths(up), _depths(down)
    out: list[tuple[NDArray[np.float64], list[int]]] = []
    here = a.copy()
    for level in range(max(du, default=0), 0, -1):  # fold: level `level` onto level - 1
        movers = [i for i in range(n) if du[i] >= level]
        nxt = here.copy()
        for i in movers:
            anc = _ancestor(up, du, i, level - 1)
            nxt[i, :2] = bxy if anc < 0 else a[anc, :2]
        out.append((nxt, movers))
        here = nxt
    for level in range(1, max(dd, default=0) + 1):  # unfold: over level - 1 to over level
        movers = [i for i in range(n) if dd[i] >= level]
        nxt = here.copy()
        for i in movers:
            nxt[i, :2] = b[_ancestor(down, dd, i, level), :2]
            nxt[i, 2] = b[i, 2]
        out.append((nxt, movers))
        here = nxt
    return out


def fold(start: Mapping[str, Point], targets: Mapping[str, Point], master: str, base: Point, range_m: float,
         cruise_m_s: float, *, accel_m_s2: float | None = None, min_separation_m: float = 0.0,
         min_speed_m_s: float = 0.5, segment_free: SegmentFree | None = None,
         asynchrony: Asynchrony | None = None, boxes: tuple[Box, ...] = (), **_: Any) -> TransitionPlan | None:
    """The folded move from `start` to `targets` (see the module), `"folded"`, every stage
    certified for every UAV; None when there is none (a UAV without a target, a UAV not joined
    at an end, a stage or a leg that fails). Takes `plan_transition`'s settings."""
    names = list(start)
    if master not in start or set(targets) != set(names):
        return None
    kept = kept_links(start, targets, master, base, range_m, tuple(boxes))
    if kept == "none":
        return None
    planar = kept == "horizontal"
    a, b = as_array(start, names), as_array(targets, names)
    bs = np.array(base, dtype=np.float64)
    mi, zero = names.index(master), np.zeros(len(names), dtype=bool)
    sep = min_separation_m if min_separation_m > 0 and min(min_pair_m(a), min_pair_m(b)) >= min_separation_m else 0.0
    for slack in SLACKS:
        if asynchrony is None and slack != "full":
            break
        asy0 = slack_asynchrony(asynchrony, slack)
        ends = Ends(a, b, bs, range_m, planar, 0.0, asynchrony=asy0, keep_all=True, boxes=tuple(boxes))
        up = link_tree(a, *ends.links(zero, at_rest=True))
        down = link_tree(b, *ends.links(~zero, at_rest=True))
        if up is None or down is None:
            continue
        stops = _configurations(a, b, base, up, down)
        if not _legs_clear(names, a, stops, segment_free):
            continue  # the same legs at every pace (another slack may draw other trees)
        for pace, asy in paced(asy0):
            stages = _certified(names, a, stops, bs, range_m, planar, sep, asy, tuple(boxes), mi,
                                cruise_m_s * pace, accel_m_s2, min_speed_m_s)
            if stages is not None:
                return TransitionPlan(stages, "folded", kept, pace, True, True, slack)
    return None


def _legs_clear(names: list[str], a: NDArray[np.float64], stops: list[tuple[NDArray[np.float64], list[int]]],
                segment_free: SegmentFree | None) -> bool:
    if segment_free is None:
        return True
    here = a
    for nxt, movers in stops:
        for i in movers:
            moved = math.dist(here[i], nxt[i]) > MOVE_EPS_M
            if moved and not segment_free(names[i], as_point(here[i]), as_point(nxt[i])):
                return False
        here = nxt
    return True


def _certified(names: list[str], a: NDArray[np.float64], stops: list[tuple[NDArray[np.float64], list[int]]],
               base: NDArray[np.float64], range_m: float, planar: bool, sep: float, asy: Asynchrony | None,
               boxes: tuple[Box, ...], master: int, cruise_m_s: float, accel_m_s2: float | None,
               min_speed_m_s: float) -> tuple[Stage, ...] | None:
    """The Stages through `stops` when every one is certified (the last ends at the targets)."""
    here, out = a, []
    zero = np.zeros(len(names), dtype=bool)
    for k, (nxt, movers) in enumerate(stops):
        moving = zero.copy()
        moving[movers] = True
        e = Ends(here, nxt, base, range_m, planar, sep, True, asy, keep_all=True, boxes=boxes)
        if not e.stage_ok(zero, moving, master):
            return None
        frm = {names[i]: as_point(here[i]) for i in movers}
        to = {names[i]: as_point(nxt[i]) for i in movers}
        us = [names[i] for i in movers]
        speeds, t_s = stage_speeds_m_s(frm, to, us, cruise_m_s, accel_m_s2, min_speed_m_s)
        last = k == len(stops) - 1
        # a UAV stops short of its target unless this stage ends there (its own node in the unfold)
        final = {names[i] for i in movers if last or all(i not in m for _, m in stops[k + 1:])}
        out.append(Stage(tuple(us), speeds, t_s, {u: to[u] for u in us if u not in final}))
        here = nxt
    return tuple(out)

