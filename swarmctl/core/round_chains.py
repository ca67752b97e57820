"""One round's relay chains: the weights c_tot = c_comm + beta * count, one layered pass shared by
the policy's lookahead and the round's own solve, and the solver choice with its fallback.

Why a module of its own (performance, issue 12; no change of behaviour):
- What does not change between rounds is built once per graph (`ChainKernel`): the edges grouped
  by head and c_comm in that order.
- What changes is a handful of counts, so a round builds no whole-map edge array: the layered
  pass reads c_comm[e] + beta * count[head] for the edges it visits (`exact.HeadTermWeights`),
  and only dual ascent, which reads every edge, gets the full array (`full_weights`), kept
  from round to round and rewritten only where the counts changed (issue 25).
- The pass itself is windowed (`exact.layered_table`): layer k visits the nodes that layer k-1
  improved and their out-neighbours, not the whole map; its predecessor table is the kernel's,
  reused round after round (a round's table is valid for that round only).
- The lookahead policy asks for the best chain to every candidate node and the round then solves
  the chain to the chosen one with the same weights and hop limit: that is one table, computed
  once, and with the exact solver the round's chain is read from it.
- The pass knows which chains are wanted (`want`, the policy's candidates; else the round's
  target), and stops carrying costs dearer than the dearest of them: far nodes that no wanted
  chain can go through cost nothing (exact.layered_table's `targets`).
Each of these gives the floats, predecessors and ties of the plain code (tests/core/
test_planner_golden.py replays rounds recorded before the change).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from . import chain as chain_mod
from .exact import ChainTable, HeadTermWeights, Workspace, in_edges, layered_table
from .graph import MapGraph

__all__ = ["ChainKernel", "RoundChains"]


class ChainKernel:
    """The per-graph part: the in-edge grouping and c_comm in its order (built once)."""

    def __init__(self, graph: MapGraph):
        self.graph = graph
        self.edges = in_edges(graph.indptr, graph.indices)
        self.c_comm_in: NDArray[np.float64] = graph.c_comm[self.edges.order]
        self.workspace = Workspace(graph.n_nodes)  # one round's table at a time
        self._full: NDArray[np.float64] | None = None  # c_tot of every edge for _full_term
        self._full_term: NDArray[np.float64] | None = None
        self._c_comm = graph.c_comm.view()
        self._c_comm.flags.writeable = False

    def full_weights(self, term: NDArray[np.float64] | None) -> NDArray[np.float64]:
        """c_comm + term[head] for every edge (CSR order), read-only and valid for one round.

        Kept from round to round and rewritten only for the in-edges of the heads whose term
        changed (a round changes the counts of a few nodes): each entry is the same
        c_comm[e] + term[head] as the whole-map expression, for ~1/1000 of its work on the 1 km map.
        """
        if term is None:
            return self._c_comm
        g = self.graph
        if self._full is None or self._full_term is None:
            self._full, self._full_term = g.c_comm + term[g.indices], term.copy()
        else:
            heads = np.flatnonzero(term != self._full_term)
            if len(heads) > g.n_nodes // 8:
                np.add(g.c_comm, term[g.indices], out=self._full)
            elif len(heads):
                starts = self.edges.indptr[heads]
                counts = self.edges.indptr[heads + 1] - starts
                offsets = np.cumsum(counts) - counts
                by_head = np.repeat(starts - offsets, counts) + np.arange(int(counts.sum()))
                edge = self.edges.order[by_head]
                self._full[edge] = g.c_comm[edge] + term[np.repeat(heads, counts)]
            self._full_term[heads] = term[heads]
        full = self._full.view()
        full.flags.writeable = False
        return full


class RoundChains:
    """Chains from the base with at most `max_hops` hops on this round's c_tot.

    `term` is the coverage part per destination node (coverage.VisitCounts.node_term), None
    when beta is 0. Nothing is computed until asked for, and nothing twice.
    """

    def __init__(self, kernel: ChainKernel, term: NDArray[np.float64] | None, max_hops: int):
        if term is not None and (np.any(~np.isfinite(term)) or np.any(term < 0)):
            raise ValueError("edge weights must be finite and nonnegative")
        self.kernel = kernel
        self.graph = kernel.graph
        self.term = term
        self.max_hops = max_hops
        self._table: ChainTable | None = None
        self._targets: set[int] = set()
        self._full: NDArray[np.float64] | None = None

    def want(self, nodes: Iterable[int]) -> None:
        """Say which nodes' chains will be asked for (before asking): the pass then stops
        carrying costs dearer than the dearest of them (exact.layered_table's `targets`)."""
        self._targets.update(int(n) for n in nodes)

    def table(self) -> ChainTable:
        """The layered pass for every node wanted so far; a node asked for later that it was
        not solved for gets a new pass (for it and the others)."""
        if self._table is None:
            k = self.kernel
            weights = HeadTermWeights(k.c_comm_in, self.term)
            self._table = layered_table(k.edges, weights, self.graph.base, self.max_hops, self.path_cost,
                                        k.workspace, self._targets)
        return self._table

    def nodes_to(self, node: int) -> tuple[int, ...] | None:
        """The best chain (base first) to `node`, or None when none has <= max_hops hops."""
        self._targets.add(int(node))
        solved = self._table
        if solved is not None and solved.targets is not None and node not in solved.targets:
            self._table = None  # solved for other nodes only: pass again, for this one too
        return self.table().nodes_to(node)

    def full_weights(self) -> NDArray[np.float64]:
        """c_tot of every edge (CSR order), as coverage.VisitCounts.edge_weights gives it
        (ChainKernel.full_weights: read-only, valid for this round)."""
        if self._full is None:
            self._full = self.kernel.full_weights(self.term)
        return self._full

    def path_cost(self, nodes: tuple[int, ...]) -> float:
        """Sum of c_tot along the chain, hop by hop (chain.chain_cost on the full weights)."""
        g = self.graph
        total = 0.0
        for u, v in zip(nodes, nodes[1:], strict=False):
            e = g.edge_index(u, v)
            if e < 0:
                raise ValueError(f"({u}, {v}) is not an edge")
            w = g.c_comm[e] if self.term is None else g.c_comm[e] + self.term[v]
            total += float(w)
        return total

    def solve(self, solver: str, target: int) -> tuple[tuple[int, ...] | None, str]:
        """The round's chain to `target` and the solver that produced it (after any fallback)."""
        g = self.graph
        if solver == "dual-ascent":
            found = chain_mod.dual_ascent_prechecked(g.indptr, g.indices, self.full_weights(), g.base, target,
                                                     self.max_hops).chain
            if found is not None:
                return found.nodes, "dual-ascent"
            # Algorithm 1 fails when S empties before a short enough chain appears although one
            # exists (ties, duality gap); the exact solver keeps the swarm flying.
            return self.nodes_to(target), "exact-fallback"
        return self.nodes_to(target), "exact"
