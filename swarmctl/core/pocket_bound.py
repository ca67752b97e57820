"""A lower bound on the rounds to cover a map that sees pockets: the tether bound, tightened.

The tether bound (graph.tether_lower_bound) says a round's K UAVs put at most K - j + 1 of
themselves at hop j or more, since the way out needs one node on each ring 1..j-1. It counts
every node below ring j as coverable "on the way", but on a map with walls most of them are not:
a node in a pocket the far rings are not reached through is never on the way out.

Reach depth. For a node u at hop i, `reach_depth(u)` is the deepest hop in the connected parts of
the subgraph {hop > i} that u has a link into (i when it has none). Lemma: a round whose
configuration (the base and the UAVs' nodes, connected over the comm graph, at most K nodes
besides the base) holds a node v at hop >= j holds, for each ring i = 1..j-1, a node of ring i
with reach depth >= j. Proof: walk the configuration from the base to v; hops change by at most
one a link, so the walk passes ring i; at its last node w on ring i the rest of the walk stays
above ring i and ends at v, so w links into the part of {hop > i} holding v. The j - 1 nodes are
on different rings, below j, and of reach depth >= j. Hence, with Q_j the nodes below ring j of
reach depth < j (the pockets as seen from ring j), a round of depth d (its deepest hop) has

    #(its nodes at hop >= j) + #(its nodes in Q_j) <= K - j + 1    for every j <= d,

at most K nodes in all, and none above ring d.

The bound. Group the nodes into classes (hop, min(reach depth, K)) with their demands (nodes x
min_visits). Summing the per-round inequalities over the rounds of each depth d gives a small
integer programme: n_d rounds of depth d (integers), x_{d,c} visits of class c made by them
(continuous), the inequalities above times n_d, every class's demand met; the least sum of n_d is
a lower bound on the rounds of any schedule, whatever the policy, and never below the tether
bound (its constraints are among these). scipy's HiGHS solves it in milliseconds for the map
family (K <= 10); its size grows as K^3, so maps with more than MAX_UAVS UAVs get None.
`tests/core/test_pocket_bound.py` checks it against the exact optimum of small maps.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import connected_components

from .graph import MapGraph, tether_lower_bound

__all__ = ["MAX_UAVS", "reach_depth", "pocket_lower_bound", "pocket_bound_of"]

MAX_UAVS = 40


def reach_depth(indptr: NDArray[np.int64], indices: NDArray[np.int64], hops: NDArray[np.int64]) -> NDArray[np.int64]:
    """Per node, the reach depth of the module docstring (-1 where the base is not reached)."""
    n = len(indptr) - 1
    tails = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    heads = np.asarray(indices, dtype=np.int64)
    out = np.asarray(hops, dtype=np.int64).copy()
    top = int(hops.max()) if n else 0
    for i in range(top):
        above = hops > i
        inner = above[tails] & above[heads]
        sub = csr_matrix((np.ones(int(inner.sum())), (tails[inner], heads[inner])), shape=(n, n))
        _, label = connected_components(sub, directed=False)
        deepest = np.full(int(label.max()) + 1, -1, dtype=np.int64)
        np.maximum.at(deepest, label[above], hops[above])
        into = (hops[tails] == i) & above[heads]
        np.maximum.at(out, tails[into], deepest[label[heads[into]]])
    return out


def pocket_lower_bound(indptr: NDArray[np.int64], indices: NDArray[np.int64], hops: NDArray[np.int64],
                       k_uavs: int, min_visits: int = 1) -> int | None:
    """The least rounds of the module docstring's programme (nodes beyond k hops and the base are
    not targets, as for the tether bound); None above MAX_UAVS UAVs."""
    if k_uavs < 1:
        raise ValueError("k_uavs must be >= 1")
    if k_uavs > MAX_UAVS:
        return None
    hops = np.asarray(hops, dtype=np.int64)
    target = (hops >= 1) & (hops <= k_uavs)
    if not target.any():
        return 0
    depth = np.minimum(reach_depth(indptr, indices, hops), k_uavs)
    pairs, demand = np.unique(np.stack([hops[target], depth[target]], axis=1), axis=0, return_counts=True)
    ring, deep = pairs[:, 0], pairs[:, 1]
    k, nc = k_uavs, len(pairs)
    n_vars = k + k * nc  # n_1..n_k, then x[d, c] for d = 1..k
    rows: list[int] = []
    cols: list[int] = []
    vals: list[float] = []
    upper: list[float] = []
    lower: list[float] = []

    def x(d: int, c: NDArray[np.int64]) -> NDArray[np.int64]:
        return k + (d - 1) * nc + c

    r = 0
    for d in range(1, k + 1):
        on = np.flatnonzero(ring <= d)
        for j in range(1, d + 1):
            counted = on[(ring[on] >= j) | (deep[on] < j)]
            rows += [r] * (len(counted) + 1)
            cols += [*x(d, counted).tolist(), d - 1]
            vals += [1.0] * len(counted) + [-(k - j + 1.0)]
            lower.append(-np.inf)
            upper.append(0.0)
            r += 1
        rows += [r] * (len(on) + 1)
        cols += [*x(d, on).tolist(), d - 1]
        vals += [1.0] * len(on) + [-float(k)]
        lower.append(-np.inf)
        upper.append(0.0)
        r += 1
    for c in range(nc):
        ds = np.arange(int(ring[c]), k + 1)
        rows += [r] * len(ds)
        cols += [k + (int(d) - 1) * nc + c for d in ds]
        vals += [1.0] * len(ds)
        lower.append(float(demand[c] * min_visits))
        upper.append(np.inf)
        r += 1
    a = coo_matrix((np.asarray(vals), (np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64))),
                   shape=(r, n_vars)).tocsr()
    hi = np.full(n_vars, np.inf)
    for d in range(1, k + 1):
        hi[x(d, np.flatnonzero(ring > d))] = 0.0  # a round of depth d visits no node above ring d
    cost = np.zeros(n_vars)
    cost[:k] = 1.0
    integrality = np.zeros(n_vars, dtype=np.int64)
    integrality[:k] = 1
    res = milp(cost, constraints=LinearConstraint(a, lower, upper), integrality=integrality,
               bounds=Bounds(np.zeros(n_vars), hi))
    if not res.success:  # the programme is always feasible (n_d large enough), so this is a solver fault
        raise RuntimeError(f"pocket bound: HiGHS {res.message}")
    return math.ceil(float(res.fun) - 1e-6)


def pocket_bound_of(g: MapGraph, k_uavs: int, min_visits: int = 1) -> int | None:
    """pocket_lower_bound of a map graph; never below the tether bound."""
    b = pocket_lower_bound(g.indptr, g.indices, g.hop_from_base, k_uavs, min_visits)
    if b is None:
        return None
    hops = g.hop_from_base
    tether = tether_lower_bound(hops[(hops >= 0) & (hops <= k_uavs)], k_uavs, min_visits)
    if b < tether:  # the programme holds the tether bound's constraints: below it is a bug
        raise AssertionError(f"pocket bound {b} below the tether bound {tether}")
    return b
