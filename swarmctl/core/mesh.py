"""Every flying UAV inside the radio mesh: a round's spares placed where the base still hears them.

The planner puts the chain's UAVs where each hop holds, but it sends the spares to help the
coverage wherever the policy likes; a spare out of range of every radio joined to the base is
unheard (its telemetry stops, and PX4's data-link failsafe brings it home by itself). This rule
takes the round's plan and keeps every spare joined: the radios are the base's (on its mast) and
every UAV's at its node on its own layer, a link holds within `range_m` in 3D (the caller passes
the range less its margin), and joining may go through other spares. A spare whose node is
joined keeps it; the others, in mission order, take the free node nearest to the one they were
given from which they are joined (the coverage they were sent for, as near as the radios allow);
when there is none they stay where they are. Plain code: nodes and heights in, a plan out.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from .geometry import Box, segments_cross_boxes
from .rounds import RoundPlan

__all__ = ["Moved", "keep_spares_in_mesh"]


@dataclass(frozen=True)
class Moved:
    uav: str
    planned_node: int
    node: int  # where it flies instead (its own node when it holds)


def keep_spares_in_mesh(plan: RoundPlan, xy_m: NDArray[np.float64], free: NDArray[np.bool_],
                        base_m: tuple[float, float, float], layers_m: Mapping[str, float], range_m: float,
                        here: Mapping[str, int], boxes: Sequence[Box] = ()) -> tuple[RoundPlan, list[Moved]]:
    """The plan with its spares moved into the mesh, and who was moved. `free`: the nodes a UAV
    may stand on; `here`: each UAV's node now (a spare with nowhere joined stays there);
    `boxes`: what blocks the radios (a box blocks a link whatever its height, as the planner's)."""
    radio_boxes = tuple(boxes)
    if plan.master is None:
        return plan, []
    holders = {u for u, n in plan.assignment.items() if n in plan.chain or u == plan.master}
    spares = [u for u in plan.assignment if u not in holders]
    if not spares:
        return plan, []

    def point(u: str, n: int) -> NDArray[np.float64]:
        return np.array([xy_m[n][0], xy_m[n][1], layers_m[u]], dtype=np.float64)

    joined: list[NDArray[np.float64]] = [np.array(base_m, dtype=np.float64)]
    # the chain's UAVs, joined through each other from the base (the planner's promise, checked)
    todo = sorted(holders)
    progress = True
    while todo and progress:
        progress = False
        for u in list(todo):
            p = point(u, plan.assignment[u])
            if _hears(p, joined, range_m, radio_boxes):
                joined.append(p)
                todo.remove(u)
                progress = True
    assignment = dict(plan.assignment)
    taken = set(assignment.values())
    moved: list[Moved] = []
    pending = list(spares)
    progress = True
    while pending and progress:  # spares joined at their own node, possibly through each other
        progress = False
        for u in list(pending):
            p = point(u, assignment[u])
            if _hears(p, joined, range_m, radio_boxes):
                joined.append(p)
                pending.remove(u)
                progress = True
    for u in pending:  # the others: the nearest free node from which they are joined
        want = assignment[u]
        taken.discard(want)
        z = layers_m[u]
        cand = np.column_stack([xy_m[:, 0], xy_m[:, 1], np.full(len(xy_m), z)])
        ok = free.copy()
        ok[list(taken)] = False
        reach = np.zeros(len(xy_m), dtype=bool)
        for q in joined:
            near = np.sqrt(((cand - q) ** 2).sum(axis=1)) <= range_m
            if radio_boxes and near.any():
                idx = np.flatnonzero(near)
                near[idx] = ~segments_cross_boxes(cand[idx, :2], np.broadcast_to(q[:2], (len(idx), 2)), radio_boxes)
            reach |= near
        ok &= reach
        if ok.any():
            d = np.hypot(xy_m[:, 0] - xy_m[want][0], xy_m[:, 1] - xy_m[want][1])
            d[~ok] = np.inf
            node = int(np.argmin(d))
        else:
            node = int(here.get(u, want))
        assignment[u] = node
        taken.add(node)
        joined.append(point(u, node))
        moved.append(Moved(u, want, node))
    if not moved:
        return plan, []
    spare_nodes = tuple(assignment[u] for u in spares)
    return replace(plan, assignment=assignment, spares=spare_nodes), moved


def _hears(p: NDArray[np.float64], joined: list[NDArray[np.float64]], range_m: float,
           boxes: tuple[Box, ...]) -> bool:
    return any(float(np.sqrt(((p - q) ** 2).sum())) <= range_m
               and not (boxes and bool(segments_cross_boxes(p[:2], q[:2], boxes)[0])) for q in joined)
