"""The exact chain solver: layered Bellman-Ford over a CSR graph, and the Chain value every solver
returns. `chain.py` is the solvers' front door (`exact`, `exact_all`, dual ascent, the reference).

Layer k holds the best chains with at most k hops: cost_k[v] = min(cost_{k-1}[v], min over
in-edges (u, v) of cost_{k-1}[u] + w). Only a strict improvement replaces the <= k-1 chain, and
among equal candidates the lowest tail id wins (the CSR order within a head), so the result is
deterministic and, among minimum-cost chains, has the fewest hops. That makes it a simple path: a
repeated node would close a cycle of weight >= 0 whose removal keeps the (floating-point,
monotone) cost and saves hops.

Performance (issue 12), each with the results of the plain pass bit for bit:
- windowed: a node's <= k value can beat its <= k-1 value only through an in-edge whose tail
  improved at layer k-1 (otherwise every candidate already stood at layer k-1), so layer k
  revisits only the heads of the edges leaving the nodes layer k-1 improved, each over all its
  in-edges (so the tie rule sees every tail). The front grows one hop per layer: a layer
  touches the nodes near it, not the map;
- weights on demand (`InEdgeWeights`): a caller whose weights are base[edge] + term[head] (c_comm
  + beta * count) passes the two parts and the pass adds them for the edges it visits;
- no whole-map table per call: one cost vector updated in place (a layer reads all its
  candidates before it writes), the improvements of each layer kept sparse (`ChainTable.cost`
  is built from them only when read), and the predecessor table can live in a reused
  `Workspace` (reset entry by entry) instead of being allocated every round;
- for a few targets (`layered_table`'s `targets`), costs dearer than every target's are not
  carried on;
- compiled: with numba, the pass runs as kernels.layered_pass, the same pass in loops (the
  numpy one, `_numpy_pass`, stays as its twin and as the path without numba).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from functools import cached_property
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import kernels

__all__ = ["Chain", "ChainTable", "EdgeArrayWeights", "HeadTermWeights", "InEdgeWeights", "InEdges",
           "Workspace", "chain_cost", "in_edges", "layered_table", "ranges"]


@dataclass(frozen=True)
class Chain:
    """A relay chain: nodes[0] is the source (base), nodes[-1] the target (master's node)."""

    nodes: tuple[int, ...]
    cost: float  # sum of the solver's edge weights w along the chain

    @property
    def hops(self) -> int:
        return len(self.nodes) - 1


def chain_cost(indptr: NDArray[np.int64], indices: NDArray[np.int64], w: NDArray[np.float64],
               nodes: tuple[int, ...]) -> float:
    """Sum of w over the chain's edges, in chain order; ValueError if a hop is not an edge."""
    total = 0.0
    for u, v in zip(nodes, nodes[1:], strict=False):
        row = indices[indptr[u]:indptr[u + 1]]
        hits = np.flatnonzero(row == v)
        if hits.size == 0:
            raise ValueError(f"({u}, {v}) is not an edge")
        total += float(np.min(w[indptr[u] + hits]))
    return total


@dataclass(frozen=True, eq=False)
class InEdges:
    """A CSR graph's edges grouped by head (within a head in CSR order, so by ascending tail), and
    the CSR itself: what the layered pass reads. It depends on the graph only, so a caller that
    solves one graph every round builds it once (`in_edges`)."""

    out_indptr: NDArray[np.int64]  # the CSR (rows = tails)
    out_indices: NDArray[np.int64]
    indptr: NDArray[np.int64]  # (N+1,) the in-edges of v are positions indptr[v]:indptr[v+1]
    tails: NDArray[np.int64]  # (E,) tail of each in-edge
    order: NDArray[np.int64]  # (E,) CSR position of each in-edge

    @property
    def n_nodes(self) -> int:
        return len(self.indptr) - 1

    @cached_property
    def segments(self) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
        """(heads, starts, lengths) of every head with an in-edge: a whole layer in one reduceat."""
        lengths = np.diff(self.indptr)
        heads = np.flatnonzero(lengths > 0).astype(np.int64)
        return heads, self.indptr[heads], lengths[heads]


def in_edges(indptr: ArrayLike, indices: ArrayLike) -> InEdges:
    indptr = np.asarray(indptr, dtype=np.int64)
    indices = np.asarray(indices, dtype=np.int64)
    n = len(indptr) - 1
    tails = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    order = np.argsort(indices, kind="stable").astype(np.int64)
    in_indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(indices, minlength=n), out=in_indptr[1:])
    return InEdges(indptr, indices, in_indptr, tails[order], order)


class InEdgeWeights(Protocol):
    def take(self, positions: NDArray[np.int64], heads: NDArray[np.int64],
             counts: NDArray[np.int64]) -> NDArray[np.float64]:
        """The weights of the in-edges at `positions` (by-head order): the in-edges of heads[0]
        (counts[0] of them), then those of heads[1], ..."""
        ...

    def base_and_term(self) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        """w of in-edge e (by-head order) as base[e] + term[head] (term None: base[e])."""
        ...


@dataclass(frozen=True)
class EdgeArrayWeights:
    """One weight per CSR edge."""

    w: NDArray[np.float64]
    order: NDArray[np.int64]

    def take(self, positions: NDArray[np.int64], heads: NDArray[np.int64],
             counts: NDArray[np.int64]) -> NDArray[np.float64]:
        taken: NDArray[np.float64] = self.w[self.order[positions]]
        return taken

    def base_and_term(self) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        return self.w[self.order], None


@dataclass(frozen=True)
class HeadTermWeights:
    """w = base[edge] + term[head] (term None: w = base), e.g. c_tot = c_comm + beta * count,
    computed for the visited edges only: the same floats the whole array would hold."""

    base_in: NDArray[np.float64]  # (E,) the base weight of each in-edge (by-head order)
    term: NDArray[np.float64] | None  # (N,)

    def take(self, positions: NDArray[np.int64], heads: NDArray[np.int64],
             counts: NDArray[np.int64]) -> NDArray[np.float64]:
        base: NDArray[np.float64] = self.base_in[positions]
        return base if self.term is None else base + np.repeat(self.term[heads], counts)

    def base_and_term(self) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        return self.base_in, self.term


def ranges(starts: NDArray[np.int64], lengths: NDArray[np.int64]) -> NDArray[np.int64]:
    """The concatenated ranges starts[i] : starts[i] + lengths[i], without a Python loop."""
    total = int(lengths.sum())
    offsets: NDArray[np.int64] = np.repeat(starts - np.cumsum(lengths) + lengths, lengths) + np.arange(total)
    return offsets


# A layer goes over every edge once the nodes it starts from are at least 1/WHOLE_LAYER_SHARE of
# the map (measured on the reference map and the 1 km map: the cheaper side of the crossover).
WHOLE_LAYER_SHARE = 8


class Workspace:
    """A predecessor table kept from one pass to the next (the planner solves one graph every
    round). A pass resets only the entries the previous one wrote; a table from the previous
    pass is then stale, and says so instead of answering."""

    def __init__(self, n_nodes: int):
        self.n_nodes = n_nodes
        self.pred = np.full((1, n_nodes), -1, dtype=np.int64)
        self.generation = 0
        self._written: list[tuple[int, NDArray[np.int64]]] = []

    def take(self, max_hops: int) -> NDArray[np.int64]:
        """A clean (max_hops + 1, N) table of -1; the previous table's entries are reset."""
        for k, nodes in self._written:
            self.pred[k, nodes] = -1
        self._written = []
        if self.pred.shape[0] < max_hops + 1:
            self.pred = np.full((max_hops + 1, self.n_nodes), -1, dtype=np.int64)
        self.generation += 1
        return self.pred[: max_hops + 1]

    def wrote(self, k: int, nodes: NDArray[np.int64]) -> None:
        self._written.append((k, nodes))


@dataclass(frozen=True, eq=False)
class ChainTable:
    """Best chains from `source` with at most k hops, for every k = 0..max_hops.

    cost[k, v]: minimum cost of a chain source -> v with <= k hops (inf if none).
    pred[k, v]: predecessor of v on that chain, reached with <= k-1 hops; -1 when the <= k-1
    chain is kept (no strict improvement at layer k) and at the source.
    `path_cost` gives a chain's cost in the weights the table was solved on.
    A table solved for `targets` (see `layered_table`) answers only for those, with max_hops.
    """

    source: int
    max_hops: int
    final: NDArray[np.float64]  # (N,) cost[max_hops]
    changes: tuple[tuple[NDArray[np.int64], NDArray[np.float64]], ...]  # layer k >= 1: (nodes, new costs)
    pred: NDArray[np.int64]  # (K+1, N)
    path_cost: Callable[[tuple[int, ...]], float]
    workspace: Workspace | None = field(default=None, repr=False)
    generation: int = 0
    targets: frozenset[int] | None = None

    @cached_property
    def cost(self) -> NDArray[np.float64]:
        """(K+1, N) costs per layer, built from the layers' improvements when first read."""
        table = np.full((self.max_hops + 1, len(self.final)), np.inf)
        table[0, self.source] = 0.0
        for k in range(1, self.max_hops + 1):
            table[k] = table[k - 1]
            if k <= len(self.changes):
                nodes, values = self.changes[k - 1]
                table[k, nodes] = values
        return table

    def best_cost(self, target: int, k: int | None = None) -> float:
        return float(self.final[target] if k is None or k == self.max_hops else self.cost[k, target])

    def nodes_to(self, target: int, k: int | None = None) -> tuple[int, ...] | None:
        """The nodes (source first) of the best chain to `target` with <= k hops, or None."""
        if self.workspace is not None and self.workspace.generation != self.generation:
            raise RuntimeError("this chain table's workspace has been reused by a later pass")
        k = self.max_hops if k is None else k
        if not 0 <= k <= self.max_hops:
            raise ValueError(f"k must be in 0..{self.max_hops}")
        if self.targets is not None and (target not in self.targets or k != self.max_hops):
            raise ValueError(f"this table was solved for chains of <= {self.max_hops} hops to {sorted(self.targets)}")
        if not math.isfinite(self.best_cost(target, k)):
            return None
        nodes = [target]
        v = target
        pred = self.pred
        while v != self.source:
            while pred[k, v] < 0:  # value unchanged from layer k-1: step down
                k -= 1
            v = int(pred[k, v])
            k -= 1
            nodes.append(v)
        return tuple(reversed(nodes))

    def chain_to(self, target: int, k: int | None = None) -> Chain | None:
        """The best chain to `target` with <= k (default max_hops) hops, or None."""
        path = self.nodes_to(target, k)
        return None if path is None else Chain(path, self.path_cost(path))


@dataclass(frozen=True)
class _Layer:
    """The in-edges one layer looks at: those of `heads` (ascending), segment by segment."""

    heads: NDArray[np.int64]
    seg_starts: NDArray[np.int64]  # where each head's segment starts in the arrays below
    seg_len: NDArray[np.int64]
    tails: NDArray[np.int64]
    w: NDArray[np.float64]
    not_source: NDArray[np.bool_] | None  # per head, when the source may be among the heads


def _whole_layer(edges: InEdges, weights: InEdgeWeights, source: int) -> _Layer:
    heads, starts, lengths = edges.segments
    w = weights.take(np.arange(len(edges.tails), dtype=np.int64), heads, lengths)
    return _Layer(heads, starts, lengths, edges.tails, w, heads != source)


def _front_layer(edges: InEdges, weights: InEdgeWeights, source: int, changed: NDArray[np.int64],
                 mark: NDArray[np.bool_]) -> _Layer | None:
    """The heads of the edges leaving `changed` (the source left out), or None when there are none."""
    starts = edges.out_indptr[changed]
    mark[edges.out_indices[ranges(starts, edges.out_indptr[changed + 1] - starts)]] = True
    mark[source] = False  # the source stays at cost 0 with no predecessor
    heads = np.flatnonzero(mark)  # ascending, each once: a scan of N booleans beats np.unique
    mark[heads] = False
    if heads.size == 0:
        return None
    seg = edges.indptr[heads]
    seg_len = edges.indptr[heads + 1] - seg  # >= 1: each head has an in-edge from `changed`
    pos = ranges(seg, seg_len)
    return _Layer(heads, np.cumsum(seg_len) - seg_len, seg_len, edges.tails[pos], weights.take(pos, heads, seg_len),
                  None)


def layered_table(edges: InEdges, weights: InEdgeWeights, source: int, max_hops: int,
                  path_cost: Callable[[tuple[int, ...]], float], workspace: Workspace | None = None,
                  targets: Collection[int] | None = None) -> ChainTable:
    """The layered pass from `source`, windowed (module docstring). With a `workspace`, the
    table's predecessors live there and are valid until the workspace's next pass.

    With `targets`, only the best chains (<= max_hops) to those are wanted, and a node whose
    cost after layer k exceeds every target's so far does not pass its layer-k value on: a chain
    through it would cost more than that target's chain (weights are >= 0), so it can neither win
    nor tie. Every node whose final cost is at most the dearest target's is still computed
    exactly, with its predecessors and ties, and so are the targets' chains; other nodes may be
    left dearer than they are, and the table answers only for the targets."""
    n = edges.n_nodes
    pred = np.full((max_hops + 1, n), -1, dtype=np.int64) if workspace is None else workspace.take(max_hops)
    goal = None if targets is None else np.unique(np.asarray(list(targets), dtype=np.int64))
    if kernels.ENABLED:  # the same pass, compiled (kernels.py)
        base_in, term = weights.base_and_term()
        cur, changes = kernels.layered_pass(edges.out_indptr, edges.out_indices, edges.indptr, edges.tails, base_in,
                                            term, source, max_hops, goal, pred)
    else:
        cur, changes = _numpy_pass(edges, weights, source, max_hops, goal, pred)
    if workspace is not None:
        for k, (nodes, _) in enumerate(changes, start=1):
            workspace.wrote(k, nodes)
    return ChainTable(source, max_hops, cur, tuple(changes), pred, path_cost, workspace,
                      0 if workspace is None else workspace.generation,
                      None if goal is None else frozenset(goal.tolist()))


Changes = list[tuple[NDArray[np.int64], NDArray[np.float64]]]  # per layer: (nodes, new costs)


def _numpy_pass(edges: InEdges, weights: InEdgeWeights, source: int, max_hops: int, goal: NDArray[np.int64] | None,
                pred: NDArray[np.int64]) -> tuple[NDArray[np.float64], Changes]:
    """The pass in numpy (the twin of kernels.layered_pass): final costs and each layer's changes."""
    n = edges.n_nodes
    cur = np.full(n, np.inf)  # cost with <= k-1 hops while layer k is computed, then <= k
    cur[source] = 0.0
    changes: Changes = []
    changed = np.array([source], dtype=np.int64)
    mark = np.zeros(n, dtype=bool)
    whole: _Layer | None = None
    for k in range(1, max_hops + 1):
        layer: _Layer | None
        if changed.size * WHOLE_LAYER_SHARE >= n:
            # The front covers much of the map: a layer over every edge costs fewer numpy calls
            # than finding the heads it can change (and a head it cannot change does not improve).
            layer = whole = whole or _whole_layer(edges, weights, source)
        else:
            layer = _front_layer(edges, weights, source, changed, mark)
        if layer is None:
            break
        cand = cur[layer.tails] + layer.w
        seg_min = np.minimum.reduceat(cand, layer.seg_starts)
        better = seg_min < cur[layer.heads]
        if layer.not_source is not None:
            better &= layer.not_source
        if not better.any():
            break  # nothing changes any more
        # First edge (lowest tail) in each head's segment that attains the minimum.
        hit = np.where(cand == np.repeat(seg_min, layer.seg_len), np.arange(len(cand)), len(cand))
        first = np.minimum.reduceat(hit, layer.seg_starts)
        changed = layer.heads[better]
        values = seg_min[better]
        cur[changed] = values
        pred[k, changed] = layer.tails[first[better]]
        changes.append((changed, values))
        if goal is not None:
            dearest = cur[goal].max(initial=-np.inf)  # inf while a target is unreached: nothing is cut
            changed = changed[values <= dearest]
    return cur, changes
