"""How the master picks its next node, and what the UAVs the chain does not need do.

Two named policies:

``chapter``  the chapter's loop as written: the master takes a Node Count step on the shared
             map (the least-visited neighbour, ties drawn with the seeded generator); UAVs the
             chain does not need hold at the base station and count nothing.
``default``  ours. The master looks one round ahead: for each neighbour it may step to, it
             evaluates the whole swarm's configuration (the best chain to that node plus the
             spare UAVs) and takes the step that brings the most least-visited nodes into the
             round; ties go to the lower count, then to the node nearest the unvisited frontier
             (so a master in a visited region walks out of it instead of wandering), then to the
             generator. Spare UAVs grow the configuration as a tree: each takes the
             least-visited node within radio range of a node already occupied this round, so
             they stay connected to the base through the chain (safe) and add coverage (useful).

Both policies exclude the base node from the master's steps (it is not a coverage target and
a master stepping onto it ping-pongs, see chapter-results.md) and only step to nodes that a
chain of the available UAVs can reach (hop distance from the base <= pool size).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np
from scipy.sparse.csgraph import dijkstra

from .graph import MapGraph

__all__ = ["StepContext", "Policy", "ChapterPolicy", "DefaultPolicy", "make_policy", "POLICIES"]


@dataclass
class StepContext:
    graph: MapGraph
    counts: np.ndarray  # total visits per node (int)
    master_node: int
    max_hops: int  # UAVs in the chain pool
    rng: np.random.Generator
    # best chain (nodes, base first) to a node with at most max_hops hops, or None
    chain_to: Callable[[int], tuple[int, ...] | None]


class Policy(Protocol):
    name: str

    def master_step(self, ctx: StepContext) -> int: ...

    def spares(self, ctx: StepContext, occupied: list[int], n_spares: int) -> list[int]: ...


def reachable_candidates(ctx: StepContext) -> np.ndarray:
    """Nodes the master may step to: its neighbours, minus the base, within the pool's reach."""
    g = ctx.graph
    nbrs = np.asarray(g.neighbors(ctx.master_node), dtype=np.int64)
    ok = (nbrs != g.base) & (g.hop_from_base[nbrs] <= ctx.max_hops)
    cands = nbrs[ok]
    if cands.size:
        return cands
    # Stranded (the pool shrank under a far master): retreat to the nearest node still in reach.
    reach = np.flatnonzero((g.hop_from_base <= ctx.max_hops) & (np.arange(g.n_nodes) != g.base))
    if reach.size == 0:
        return np.asarray([ctx.master_node], dtype=np.int64)
    d = np.linalg.norm(g.xy_m[reach] - g.xy_m[ctx.master_node], axis=1)
    return reach[d == d.min()]


def _draw(rng: np.random.Generator, options: np.ndarray) -> int:
    return int(options[0]) if options.size == 1 else int(rng.choice(options))


class ChapterPolicy:
    name = "chapter"

    def master_step(self, ctx: StepContext) -> int:
        cands = reachable_candidates(ctx)
        c = ctx.counts[cands]
        return _draw(ctx.rng, cands[c == c.min()])

    def spares(self, ctx: StepContext, occupied: list[int], n_spares: int) -> list[int]:
        return [ctx.graph.base] * n_spares


class DefaultPolicy:
    name = "default"

    def _wanted(self, ctx: StepContext) -> np.ndarray:
        """Nodes at the lowest visit level among coverage targets (the ones worth a visit now)."""
        g = ctx.graph
        mask = np.ones(g.n_nodes, dtype=bool)
        mask[g.base] = False
        level = ctx.counts[mask].min() if mask.any() else 0
        return mask & (ctx.counts == level)

    def _grow(self, ctx: StepContext, occupied: list[int], n_spares: int, wanted: np.ndarray) -> list[int]:
        g = ctx.graph
        taken = set(occupied)
        taken.add(g.base)
        frontier: set[int] = set()
        for n in occupied:
            frontier.update(int(m) for m in g.neighbors(n))
        picks: list[int] = []
        for _ in range(n_spares):
            options = np.asarray(sorted(frontier - taken), dtype=np.int64)
            if options.size == 0:
                break
            # least visited first; among equals the farthest from the base, whose nodes are
            # the costliest to reach later (they need the longest chains)
            key = ctx.counts[options] * (g.n_nodes + 1) - g.hop_from_base[options]
            best = options[key == key.min()]
            pick = _draw(ctx.rng, best)
            picks.append(pick)
            taken.add(pick)
            frontier.update(int(m) for m in g.neighbors(pick))
        return picks

    def master_step(self, ctx: StepContext) -> int:
        g = ctx.graph
        cands = reachable_candidates(ctx)
        wanted = self._wanted(ctx)
        dist = self._frontier_distance(ctx, wanted)
        best_key: tuple | None = None
        best: list[int] = []
        for c in cands.tolist():
            chain = ctx.chain_to(c)
            if chain is None:
                continue
            nodes = list(chain[1:])
            spares = self._grow(ctx, nodes, ctx.max_hops - len(nodes), wanted)
            config = set(nodes) | set(spares)
            gain = int(wanted[list(config)].sum()) if config else 0
            key = (gain, -int(ctx.counts[c]), -float(dist[c]))
            if best_key is None or key > best_key:
                best_key, best = key, [c]
            elif key == best_key:
                best.append(c)
        if not best:
            return int(cands[0])
        return _draw(ctx.rng, np.asarray(best, dtype=np.int64))

    def _frontier_distance(self, ctx: StepContext, wanted: np.ndarray) -> np.ndarray:
        src = np.flatnonzero(wanted)
        if src.size == 0:
            return np.zeros(ctx.graph.n_nodes)
        d = dijkstra(ctx.graph.as_csr(), directed=True, indices=src, unweighted=True, min_only=True)
        return np.where(np.isfinite(d), d, ctx.graph.n_nodes)

    def spares(self, ctx: StepContext, occupied: list[int], n_spares: int) -> list[int]:
        picks = self._grow(ctx, occupied, n_spares, self._wanted(ctx))
        # nothing connected left to take (tiny maps): the rest hold at the base
        return picks + [ctx.graph.base] * (n_spares - len(picks))


POLICIES: dict[str, type] = {"chapter": ChapterPolicy, "default": DefaultPolicy}


def make_policy(name: str) -> Policy:
    try:
        return POLICIES[name]()
    except KeyError:
        raise ValueError(f"unknown policy {name!r} (one of {sorted(POLICIES)})") from None
