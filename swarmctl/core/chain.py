"""Relay chain solvers: the minimum-cost chain from a source to a target with at most K hops.

All solvers read a directed graph in CSR form (`indptr`, `indices`) with one nonnegative
weight per edge `w` (callers pass w = c_comm + beta * count[head]). A chain is the node list
source ... target; its hops are len(nodes) - 1, one UAV per non-source node.

- `dual_ascent`: the chapter's Algorithm 1 (Dijkstra MLMC tree + dual ascent on alpha). It
  can return a suboptimal chain or fail while a feasible one exists (see bench/dual_ascent_gap.py).
  Its two loops, the tree and the dual step, are mlmc.py's (compiled, with their twins).
- `exact` / `exact_all`: layered Bellman-Ford, exact, vectorised and windowed (exact.py);
  `exact_all` gives the best chain with <= k hops to every node for every k <= K in one pass.
- `reference_networkx`: slow and plain, for tests.

Tie-breaking everywhere: among chains of equal cost, the one with fewer hops wins; this is
also what makes the returned chains simple paths when zero-weight edges exist.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from functools import partial

import networkx as nx
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import mlmc
from .exact import Chain, ChainTable, EdgeArrayWeights, chain_cost, in_edges, layered_table

__all__ = ["Chain", "ChainTable", "DualAscentOutcome", "chain_cost", "csr_to_networkx", "dual_ascent",
           "dual_ascent_detailed", "dual_ascent_prechecked", "exact", "exact_all", "mlmc_tree", "reference_networkx"]

mlmc_tree = mlmc.mlmc_tree  # the tree's Python twin, where it always was

def _check_inputs(indptr: ArrayLike, indices: ArrayLike, w: ArrayLike, source: int,
                  max_hops: int) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    indptr = np.asarray(indptr, dtype=np.int64)
    indices = np.asarray(indices, dtype=np.int64)
    w = np.asarray(w, dtype=np.float64)
    n = len(indptr) - 1
    if w.shape != indices.shape or indptr[-1] != len(indices):
        raise ValueError("w and indices must have one entry per edge (indptr[-1])")
    # finite and >= 0 as two reductions, no temporaries (a NaN makes the minimum NaN): this runs
    # once a round over every link of the map (3 million on the 1 km map at 25 m)
    if len(w) and not (w.min() >= 0.0 and w.max() < math.inf):
        raise ValueError("edge weights must be finite and nonnegative")
    if not 0 <= source < n:
        raise ValueError(f"source {source} is not a node")
    if max_hops < 0:
        raise ValueError("max_hops must be >= 0")
    return indptr, indices, w


# ---------------------------------------------------------------------------------------------
# Dual ascent (Algorithm 1)


@dataclass(frozen=True)
class DualAscentOutcome:
    """What dual ascent did: the chain (or None), why it stopped, and its last alpha."""

    chain: Chain | None
    reason: str  # "found", "source", "unreachable", "no-improving-edge", "stalled"
    iterations: int  # MLMC trees computed
    alpha: float


def dual_ascent_detailed(indptr: ArrayLike, indices: ArrayLike, w: ArrayLike, source: int,
                         target: int, max_hops: int, alpha0: float = 0.0) -> DualAscentOutcome:
    """Algorithm 1 with its reason for stopping. See `dual_ascent`; its loops are mlmc.py's."""
    indptr, indices, w = _check_inputs(indptr, indices, w, source, max_hops)
    return dual_ascent_prechecked(indptr, indices, w, source, target, max_hops, alpha0)


def dual_ascent_prechecked(indptr: NDArray[np.int64], indices: NDArray[np.int64], w: NDArray[np.float64],
                           source: int, target: int, max_hops: int, alpha0: float = 0.0) -> DualAscentOutcome:
    """`dual_ascent_detailed` for a caller whose CSR and weights are valid by construction (int64
    arrays, one finite weight >= 0 per edge, a source node, max_hops >= 0), as a round's are
    (round_chains: the graph's c_comm, checked when built, plus a term it checks): the check
    reads every link, 40% of a chapter round on the 1 km map."""
    if source == target:
        return DualAscentOutcome(Chain((source,), 0.0), "source", 0, alpha0)
    if alpha0 < 0:
        raise ValueError("alpha0 must be >= 0 (negative edge costs would break Dijkstra)")
    alpha = float(alpha0)
    iterations = 0
    prev_depth_sum: int | None = None
    whole = False
    while True:
        # The tree up to the target's chain first: that is all a round reads when the chain is
        # short enough (mlmc.py). Once alpha has to step, S needs whole trees, and every tree
        # from then on is grown whole at once (its chain is the stopped tree's).
        y, q, pred = mlmc.tree(indptr, indices, w, source, alpha, -1 if whole else target)
        iterations += 1
        if q[target] < 0:
            return DualAscentOutcome(None, "unreachable", iterations, alpha)
        path = mlmc.tree_path(pred, source, target)
        if path is not None and len(path) - 1 <= max_hops:
            cost = chain_cost(indptr, indices, w, path)  # in the original w, not w + alpha
            return DualAscentOutcome(Chain(path, cost), "found", iterations, alpha)
        if not whole:
            y, q, _ = mlmc.tree(indptr, indices, w, source, alpha)
            whole = True
        # S: edges that would shorten a tree chain, q[n'] > q[n] + 1 (tails reachable only).
        has_s, depth_sum, eps = mlmc.dual_step(indptr, indices, w, y, q, alpha)
        if not has_s:
            return DualAscentOutcome(None, "no-improving-edge", iterations, alpha)
        # Termination guard. As alpha grows, every node's tree depth can only fall (the
        # parametric cost min_pi cost(pi) + alpha*hops(pi) is concave in alpha and the
        # lexicographic tie-break picks its right slope), and each step makes the minimising
        # edge tight, lowering at least one depth. So the sum of depths over reachable nodes
        # strictly decreases: at most sum(q) iterations. If floating point ever breaks this,
        # stop rather than loop.
        if prev_depth_sum is not None and depth_sum >= prev_depth_sum:
            return DualAscentOutcome(None, "stalled", iterations, alpha)
        prev_depth_sum = depth_sum
        alpha += max(eps, 0.0)  # eps >= 0 up to rounding: tree labels are optimal


def dual_ascent(indptr: ArrayLike, indices: ArrayLike, w: ArrayLike, source: int, target: int,
                max_hops: int, alpha0: float = 0.0) -> Chain | None:
    """The chapter's Algorithm 1: a chain with <= max_hops hops, or None when it fails.

    Loop: MLMC tree with edge costs w + alpha; if the tree chain to target has <= max_hops hops
    return it (cost reported in w); else S = {(n, n'): q[n'] > q[n] + 1}, fail if S is empty,
    alpha += min over S of ((y[n] + w + alpha) - y[n']) / (q[n'] - (q[n] + 1)).
    Not exact: it may return a dearer chain than `exact` (measured in bench/dual_ascent_gap.py).
    It returns None only when no chain with <= max_hops hops exists: S is empty exactly when
    every tree depth equals the BFS hop distance (q[n'] <= q[n] + 1 on every edge), i.e. the
    target's depth is its minimum hop count. ("stalled", a floating-point guard, never fired
    in the measurements.)
    Which chain it returns (measured to agree in every one of ~12,000 cases in
    bench/dual_ascent_gap.py): with D_h the best cost with <= h hops, the D_h of the largest
    h <= max_hops that is a vertex of the lower convex hull of the points (h, D_h). It is optimal
    exactly when D_{max_hops} is on that hull as a vertex (a hull edge's interior points tie at
    the breakpoint, and the tie goes to fewer hops, so they are skipped as well).
    Cost: one Dijkstra per alpha step, and alpha steps through every breakpoint of every node
    (eps is a minimum over the whole graph), so large maps with large K need thousands of trees.
    """
    return dual_ascent_detailed(indptr, indices, w, source, target, max_hops, alpha0).chain


# ---------------------------------------------------------------------------------------------
# Exact: layered Bellman-Ford (exact.py)


def exact_all(indptr: ArrayLike, indices: ArrayLike, w: ArrayLike, source: int,
              max_hops: int) -> ChainTable:
    """Layered Bellman-Ford: K rounds, round k reading only layer k-1 (exact.py: the rule, the
    tie-break, why the chains are simple paths, and the windowing)."""
    indptr, indices, w = _check_inputs(indptr, indices, w, source, max_hops)
    edges = in_edges(indptr, indices)
    return layered_table(edges, EdgeArrayWeights(w, edges.order), source, max_hops,
                         partial(chain_cost, indptr, indices, w))


def exact(indptr: ArrayLike, indices: ArrayLike, w: ArrayLike, source: int, target: int,
          max_hops: int) -> Chain | None:
    """The minimum-cost chain source -> target with <= max_hops hops (fewest hops on ties)."""
    if source == target:
        _check_inputs(indptr, indices, w, source, max_hops)
        return Chain((source,), 0.0)
    return exact_all(indptr, indices, w, source, max_hops).chain_to(target)


# ---------------------------------------------------------------------------------------------
# Reference


def csr_to_networkx(indptr: NDArray[np.int64], indices: NDArray[np.int64], w: NDArray[np.float64]) -> nx.DiGraph[int]:
    """DiGraph with edge attribute `weight` (parallel edges keep the cheapest)."""
    g: nx.DiGraph[int] = nx.DiGraph()
    n = len(indptr) - 1
    g.add_nodes_from(range(n))
    for u in range(n):
        for e in range(int(indptr[u]), int(indptr[u + 1])):
            v, c = int(indices[e]), float(w[e])
            if not g.has_edge(u, v) or g[u][v]["weight"] > c:
                g.add_edge(u, v, weight=c)
    return g


def reference_networkx(g: nx.DiGraph[int], source: int, target: int, max_hops: int,
                       weight: str = "weight") -> Chain | None:
    """Plain Dijkstra over states (node, hops used), hops <= max_hops. Slow, obviously right.

    States are ordered by (cost, hops), so the first time the target is popped its chain is the
    cheapest with <= max_hops hops, and the one with fewest hops among the cheapest.
    """
    if source == target:
        return Chain((source,), 0.0)
    best: dict[tuple[int, int], float] = {(source, 0): 0.0}
    parent: dict[tuple[int, int], tuple[int, int]] = {}
    heap: list[tuple[float, int, int]] = [(0.0, 0, source)]
    done: set[tuple[int, int]] = set()
    while heap:
        c, h, u = heapq.heappop(heap)
        if (u, h) in done:
            continue
        done.add((u, h))
        if u == target:
            nodes = [u]
            state = (u, h)
            while state in parent:
                state = parent[state]
                nodes.append(state[0])
            return Chain(tuple(reversed(nodes)), c)
        if h == max_hops:
            continue
        for v, attrs in g[u].items():
            nc = c + float(attrs[weight])
            if nc < best.get((v, h + 1), math.inf):
                best[(v, h + 1)] = nc
                parent[(v, h + 1)] = (u, h)
                heapq.heappush(heap, (nc, h + 1, v))
    return None
