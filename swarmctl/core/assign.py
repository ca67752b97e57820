"""Chain and spare nodes -> UAVs.

The chain names nodes, not UAVs. The master keeps the master's node; every other node goes to
the UAV that makes the total travel smallest (the Hungarian method on straight-line distances),
so the swarm spends the least flight time rearranging. Ties resolve by mission order.

`fixed` pins some UAVs to some of the nodes first (the flight keeps each relay hop with the UAV
that held it, see `transition.py`); the Hungarian method places everyone else. Without it the
result is exactly the plain least-travel assignment.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

__all__ = ["assign_nodes"]


def assign_nodes(
    xy_m: NDArray[np.float64],
    uav_nodes: dict[str, int],
    master: str,
    master_node: int,
    nodes: list[int],
    fixed: dict[str, int] | None = None,
) -> dict[str, int]:
    """Map `nodes` (relays and spares) to the UAVs in `uav_nodes` other than the master.

    `uav_nodes` holds each pool UAV's current node (in mission order). Returns
    {uav: node} including the master; UAVs left over (more UAVs than nodes) are not in it.
    `fixed` {uav: node}: pairs taken as given (each node once, a UAV of the pool, not the master).
    """
    out = {master: master_node}
    pinned = {u: n for u, n in (fixed or {}).items() if u in uav_nodes and u != master}
    out.update(pinned)
    nodes = list(nodes)
    for n in pinned.values():
        nodes.remove(n)  # one copy: the base may appear more than once among the spares
    others = [u for u in uav_nodes if u != master and u not in pinned]
    if not nodes or not others:
        return out
    here = xy_m[[uav_nodes[u] for u in others]]
    there = xy_m[nodes]
    cost = np.linalg.norm(here[:, None, :] - there[None, :, :], axis=2)
    rows, cols = linear_sum_assignment(cost)
    for r, c in zip(rows, cols, strict=True):
        out[others[r]] = int(nodes[c])
    return out
