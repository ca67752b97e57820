"""The cover bound: the linear relaxation of "fewest rounds", over every configuration there is.

A round's configuration is the set S of nodes its UAVs stand on: at most K nodes besides the
base, connected to the base over the comm graph (the chain and the spares in range of it). Any
schedule covering every target min_visits times is a multiset of such sets, so the least number
of rounds is at least the optimum of the linear programme

    minimise sum_S x_S   subject to   sum_{S containing v} x_S >= min_visits for every target v,
                                      x >= 0,

whatever the policy. There are far too many sets to write down, so the programme is solved by
column generation: solve it over a pool of sets, read the targets' dual prices y, and look for
a set whose prices sum to more than 1 (a column that would lower the objective). The look is
first a cheap one (core.tree_plan's chains and greedy spares valued by y, for every reachable
end node), and when that finds nothing, an exact one: a mixed-integer programme for the most
valuable connected set, in layers (node v at depth l of a breadth-first tree of S, which needs
a neighbour of S at depth l - 1; the base is depth 0). By weak duality, at every exact look the
pool's optimum z divided by max(1, the best set's value) is a lower bound (Farley's); once the
best set's value is 1 the pool's optimum is the programme's. HiGHS (scipy) solves both.

Exact, the bound is the programme's optimum rounded up; stopped early (an iteration or time
limit), it is the best Farley bound seen, still a bound (the mixed-integer step's own dual bound
is used when it hits its time limit). It costs seconds to minutes on the map family's maps, so
`swarmctl bench coverage --cover-bound` asks for it; `tests/core/test_cover_bound.py` checks it
against the same programme written out over every configuration of small maps.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import Bounds, LinearConstraint, linprog, milp
from scipy.sparse import coo_matrix, csr_matrix

from .graph import MapGraph
from .tree_plan import Layers, best_paths, chain_of, grow_tree, node_rank

__all__ = ["CoverBound", "cover_bound", "best_connected_set", "cheap_sets", "cover_matrix", "pool_lp", "priced_out"]

EPS = 1e-7


@dataclass(frozen=True)
class CoverBound:
    value: float  # a lower bound on the programme's optimum (its optimum when exact)
    rounds: int  # value rounded up: no schedule covers the map in fewer rounds
    exact: bool  # the column generation finished: value is the programme's optimum
    columns: int
    exact_looks: int


def _targets(g: MapGraph, k: int) -> NDArray[np.int64]:
    h = g.hop_from_base
    return np.flatnonzero((h >= 1) & (h <= k)).astype(np.int64)


def cheap_sets(g: MapGraph, layers: Layers, value: NDArray[np.float64], k: int) -> list[frozenset[int]]:
    """For every node within k hops: its most valuable hop-shortest chain, then greedy spares."""
    best, _, parent = best_paths(g, layers, value, k)
    ends = np.flatnonzero(np.isfinite(best))
    rank = node_rank(g, value, np.zeros(g.n_nodes, dtype=np.int64))
    out = []
    for c in ends[ends != g.base].tolist():
        chain = chain_of(parent, g.base, c)
        spares = grow_tree(g, rank, list(chain[1:]), k - int(g.hop_from_base[c]))
        out.append(frozenset(chain[1:]) | frozenset(spares))
    return out


def priced_out(g: MapGraph, layers: Layers, price: NDArray[np.float64], k: int,
               pool: set[frozenset[int]]) -> list[frozenset[int]]:
    """The cheap look's sets not in `pool` whose prices sum to more than 1: columns that lower
    the pool's optimum."""
    return [s for s in cheap_sets(g, layers, price, k) if s not in pool and price[list(s)].sum() > 1 + EPS]


def cover_matrix(sets: list[frozenset[int]], targets: NDArray[np.int64]) -> csr_matrix:
    """Targets x sets: 1 where the set holds the target."""
    row_of = {int(v): i for i, v in enumerate(targets.tolist())}
    r = [row_of[v] for s in sets for v in s if v in row_of]
    c = [j for j, s in enumerate(sets) for v in s if v in row_of]
    return csr_matrix((np.ones(len(r)), (r, c)), shape=(len(targets), len(sets)))


def pool_lp(g: MapGraph, sets: list[frozenset[int]], targets: NDArray[np.int64],
            min_visits: int = 1) -> tuple[float, NDArray[np.float64]]:
    """(optimum, every node's dual price) of the programme over `sets` only (they must cover
    every target)."""
    a = cover_matrix(sets, targets)
    lp = linprog(np.ones(len(sets)), A_ub=cast(Any, -a), b_ub=-float(min_visits) * np.ones(len(targets)),
                 bounds=(0, None), method="highs")
    if lp.status != 0 or lp.fun is None:
        raise RuntimeError(f"cover bound: HiGHS {lp.message}")
    price = np.zeros(g.n_nodes)
    price[targets] = np.maximum(-np.asarray(lp.ineqlin.marginals), 0.0)
    return float(lp.fun), price


def best_connected_set(g: MapGraph, k: int, weight: NDArray[np.float64],
                       time_limit_s: float | None = None) -> tuple[float, float, frozenset[int]]:
    """(value found, an upper bound on the best value, its set): the connected set (base
    excluded, at most k nodes, connected to the base) with the most weight, by the layered
    mixed-integer programme of the module docstring. With no time limit the two values agree."""
    h = g.hop_from_base
    # var (v, l) for every node v and depth l with hop(v) <= l <= k (a node is never shallower than its hop)
    vs = _targets(g, k).tolist()  # hop >= 1: the base is not among them
    index: dict[tuple[int, int], int] = {}
    for v in vs:
        for depth in range(int(h[v]), k + 1):
            index[(v, depth)] = len(index)
    nv = len(index)
    if nv == 0:
        return 0.0, 0.0, frozenset()
    rows: list[int] = []
    cols: list[int] = []
    vals: list[float] = []
    lo: list[float] = []
    hi: list[float] = []
    r = 0
    for (v, depth), i in index.items():
        if depth == 1:
            continue  # its hop is 1: a neighbour of the base
        prev = [index[(int(u), depth - 1)] for u in g.neighbors(v) if (int(u), depth - 1) in index]
        rows += [r] * (len(prev) + 1)
        cols += [i, *prev]
        vals += [1.0] + [-1.0] * len(prev)
        lo.append(-np.inf)
        hi.append(0.0)
        r += 1
    for v in vs:
        ids = [index[(v, depth)] for depth in range(int(h[v]), k + 1)]
        rows += [r] * len(ids)
        cols += ids
        vals += [1.0] * len(ids)
        lo.append(0.0)
        hi.append(1.0)
        r += 1
    rows += [r] * nv
    cols += list(range(nv))
    vals += [1.0] * nv
    lo.append(0.0)
    hi.append(float(k))
    r += 1
    a = coo_matrix((np.asarray(vals), (np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64))),
                   shape=(r, nv)).tocsr()
    cost = np.zeros(nv)
    for (v, _), i in index.items():
        cost[i] = -float(weight[v])
    res = milp(cost, constraints=LinearConstraint(a, lo, hi), integrality=np.ones(nv, dtype=np.int64),
               bounds=Bounds(np.zeros(nv), np.ones(nv)),
               options={"mip_rel_gap": 1e-7, "time_limit": math.inf if time_limit_s is None else float(time_limit_s)})
    if res.x is None:
        raise RuntimeError(f"cover bound: HiGHS found no set ({res.message})")
    chosen = frozenset(v for (v, _), i in index.items() if res.x[i] > 0.5)
    found = float(weight[list(chosen)].sum()) if chosen else 0.0
    dual = getattr(res, "mip_dual_bound", None)  # HiGHS's bound on the minimum, so minus it bounds the weight
    upper = max(found, -float(dual)) if dual is not None and np.isfinite(dual) else math.inf
    return found, upper, chosen


def cover_bound(g: MapGraph, k: int, min_visits: int = 1, *, max_looks: int = 200,
                time_limit_s: float | None = None, now_s: Callable[[], float] | None = None,
                cheap_looks: bool = True) -> CoverBound:
    """The cover bound of the module docstring. `time_limit_s` bounds the whole generation on the
    caller's clock `now_s` (this module reads no clock of its own); without `cheap_looks` every
    new set comes from the exact look (slower; the tests use it)."""
    if time_limit_s is not None and now_s is None:
        raise ValueError("a time limit needs the clock it is counted on (now_s)")
    if k < 1:
        raise ValueError("k must be >= 1")
    targets = _targets(g, k)
    if targets.size == 0:
        return CoverBound(0.0, 0, True, 0, 0)
    start = now_s() if now_s is not None else 0.0
    layers = Layers.of(g)
    depth_value = np.zeros(g.n_nodes)
    depth_value[targets] = g.hop_from_base[targets]
    pool = set(cheap_sets(g, layers, depth_value, k))  # covers every target: each end node's own chain
    best = 0.0
    looks = 0
    exact = False
    while True:
        _, price = pool_lp(g, list(pool), targets, min_visits)
        fresh = priced_out(g, layers, price, k, pool) if cheap_looks else []
        if fresh:
            pool.update(fresh)
            continue
        left = None if time_limit_s is None or now_s is None else time_limit_s - (now_s() - start)
        if looks >= max_looks or (left is not None and left <= 0):
            break
        looks += 1
        found, upper, chosen = best_connected_set(g, k, price, time_limit_s=left)
        # the prices scaled by the best set's value are dual feasible: their objective is a bound
        # (the prices themselves, not z, in case HiGHS's duals are off by rounding)
        dual_objective = float(min_visits) * float(price[targets].sum())
        best = max(best, dual_objective / max(1.0, upper))
        if upper <= 1 + EPS:
            exact = True
            break
        if chosen in pool or found <= 1 + EPS:
            break  # the time limit cut the search before a better set turned up
        pool.add(chosen)
    return CoverBound(best, math.ceil(best - 1e-6) if best > 0 else 0, exact, len(pool), looks)
