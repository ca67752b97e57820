"""How the master picks its next node, and what the UAVs the chain does not need do.

Two named policies:

``chapter``  the chapter's loop as written: the master takes a Node Count step on the shared
             map (the least-visited neighbour, ties drawn with the seeded generator); UAVs the
             chain does not need hold at the base station and count nothing.
``lookahead`` ours (called ``default`` until reach-cheap became the default): one round of
             lookahead over the whole swarm. Candidate master nodes are the
             neighbours of every pool UAV (the master role is only logical, so it passes to the
             UAV nearest the chosen node: the chapter lets the master change at any round). For
             each candidate it builds the configuration the round would fly (the best chain to
             it, plus the spare UAVs) and takes the candidate that brings the most least-visited
             nodes into the round; ties go to the candidate nearest the least-visited frontier
             (so a swarm in a visited region walks out of it instead of wandering), then to the
             lower count, then to the seeded generator. Spare UAVs grow the configuration as a
             tree: each takes the least-visited node within radio range of the base or of a node
             already occupied this round, farthest from the base first; so they stay connected
             to the base through the chain (safe) and add coverage (useful).

Both policies exclude the base node from the master's steps (it is not a coverage target and
a master stepping onto it ping-pongs, see chapter-results.md) and only step to nodes that a
chain of the available UAVs can reach (hop distance from the base <= pool size).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from . import kernels
from .graph import MapGraph, hops_to_nearest
from .spares import NeighbourLists, SpareGrower, draw, far_cm

__all__ = ["StepContext", "Policy", "ChapterPolicy", "LookaheadPolicy", "make_policy", "POLICIES"]


@dataclass
class StepContext:
    graph: MapGraph
    counts: NDArray[np.int64]  # total visits per node
    targets: NDArray[np.bool_]  # per node: a coverage target
    master_node: int
    max_hops: int  # UAVs in the chain pool
    rng: np.random.Generator
    # best chain (nodes, base first) to a node with at most max_hops hops, or None
    chain_to: Callable[[int], tuple[int, ...] | None]
    # nodes of the other pool UAVs (a policy that hands the master role on steps from these too)
    pool_nodes: tuple[int, ...] = ()
    # a hint, before asking chain_to: the nodes whose chains will be asked for (the planner
    # then solves for those only, exactly; asking for another node costs a second pass)
    chains_wanted: Callable[[Iterable[int]], None] = lambda nodes: None
    # `counts` are a patrol's staleness levels (core.patrol), not visit counts
    staleness: bool = False
    # in a patrol: every node's period-weighted idleness (core.patrol.weighted_idleness)
    idleness: NDArray[np.float64] | None = None


class Policy(Protocol):
    name: str

    def master_step(self, ctx: StepContext) -> int: ...

    def spares(self, ctx: StepContext, occupied: list[int], n_spares: int) -> list[int]: ...


def reachable_candidates(ctx: StepContext, origins: tuple[int, ...] = ()) -> NDArray[np.int64]:
    """Nodes the master may step to: its neighbours (and those of `origins`), minus the base,
    within the pool's reach."""
    g = ctx.graph
    starts = (ctx.master_node,) + tuple(origins)
    nbrs = np.unique(np.concatenate([np.asarray(g.neighbors(n), dtype=np.int64) for n in starts]))
    ok = (nbrs != g.base) & (g.hop_from_base[nbrs] <= ctx.max_hops)
    cands: NDArray[np.int64] = nbrs[ok]
    if cands.size:
        return cands
    # Stranded (the pool shrank under a far master): retreat to the nearest node still in reach.
    reach = np.flatnonzero((g.hop_from_base <= ctx.max_hops) & (np.arange(g.n_nodes) != g.base))
    if reach.size == 0:
        return np.asarray([ctx.master_node], dtype=np.int64)
    d = np.linalg.norm(g.xy_m[reach] - g.xy_m[ctx.master_node], axis=1)
    # numpy's stubs type a comparison with a reduction as Any; the annotation keeps the dtype
    nearest: NDArray[np.int64] = reach[d == d.min()]
    return nearest


def _draw(rng: np.random.Generator, options: NDArray[np.int64]) -> int:
    return draw(rng, options.tolist())


class ChapterPolicy:
    name = "chapter"
    hands_on_master = False

    def master_step(self, ctx: StepContext) -> int:
        cands = reachable_candidates(ctx)
        c = ctx.counts[cands]
        return _draw(ctx.rng, cands[c == c.min()])

    def spares(self, ctx: StepContext, occupied: list[int], n_spares: int) -> list[int]:
        return [ctx.graph.base] * n_spares


class LookaheadPolicy:
    """See the module docstring. The lookahead's inner loop runs once per candidate master node;
    what it costs is kept out of this class: the spare trees are grown by `spares.SpareGrower`
    and, batched and compiled, `kernels.grow_untied` (`_spare_trees`), the frontier distance by
    `graph.hops_to_nearest`, the chains come from one shared table (round_chains.py)."""

    name = "lookahead"
    # the master role passes to the UAV nearest the chosen node (the role is only logical)
    hands_on_master = True

    def __init__(self) -> None:
        self._per_map_cache: tuple[MapGraph, NDArray[np.int64], NeighbourLists] | None = None

    def _wanted(self, ctx: StepContext) -> NDArray[np.bool_]:
        """Nodes at the lowest visit level among coverage targets (the ones worth a visit now)."""
        # only targets the current pool can reach: a shrunk pool must not chase the unreachable
        mask = ctx.targets & (ctx.graph.hop_from_base <= ctx.max_hops)
        if not mask.any():
            return mask
        lowest: NDArray[np.bool_] = mask & (ctx.counts == ctx.counts[mask].min())
        return lowest

    def _per_map(self, g: MapGraph) -> tuple[MapGraph, NDArray[np.int64], NeighbourLists]:
        """What the spare trees read that depends on the map only: whole centimetres from the
        base (spares.far_cm) and the neighbour lists, made once per map."""
        if self._per_map_cache is None or self._per_map_cache[0] is not g:
            self._per_map_cache = (g, far_cm(g), NeighbourLists(g))
        return self._per_map_cache

    def _grower(self, ctx: StepContext) -> SpareGrower:
        _, far, neighbours = self._per_map(ctx.graph)
        return SpareGrower(ctx.graph, ctx.counts, far, ctx.rng, neighbours)

    def master_step(self, ctx: StepContext) -> int:
        cands = reachable_candidates(ctx, ctx.pool_nodes)
        wanted = self._wanted(ctx)
        dist = self._frontier_distance(ctx, wanted, cands)
        ctx.chains_wanted(cands.tolist())
        chains = [ctx.chain_to(c) for c in cands.tolist()]
        trees = self._spare_trees(ctx, chains)
        is_wanted = wanted.tobytes()  # one byte (0 or 1) per node: cheap lookups in the loop
        best_key: tuple[int, float, int] | None = None
        best: list[int] = []
        for c, d, count, chain, spares in zip(cands.tolist(), dist.tolist(), ctx.counts[cands].tolist(), chains,
                                              trees, strict=True):
            if chain is None or spares is None:
                continue
            nodes = chain[1:]
            config = set(nodes) | set(spares)
            gain = sum(is_wanted[n] for n in config)
            key = (gain, -d, -count)
            if best_key is None or key > best_key:
                best_key, best = key, [c]
            elif key == best_key:
                best.append(c)
        if not best:
            return int(cands[0])
        return draw(ctx.rng, best)

    def _spare_trees(self, ctx: StepContext, chains: list[tuple[int, ...] | None]) -> list[list[int] | None]:
        """Each candidate's spare tree (None where it has no chain), grown as `spares` would grow
        it, the seeded draws included and in candidate order: the compiled batch
        (kernels.grow_untied) grows every tree up to its first tie, and the trees that meet one
        are grown on from there here, in order, with the draws."""
        g = ctx.graph
        grower = self._grower(ctx)
        occupied = [list(ch[1:]) for ch in chains if ch is not None]
        n_spares = [ctx.max_hops - len(nodes) for nodes in occupied]
        if kernels.ENABLED:
            picks, tied = kernels.grow_untied(g.indptr, g.indices, grower.key_array, g.base, occupied, n_spares)
        else:
            picks, tied = [[] for _ in occupied], [True] * len(occupied)
        trees: list[list[int] | None] = []
        i = 0
        for ch in chains:
            if ch is None:
                trees.append(None)
                continue
            trees.append(grower.grow(occupied[i], n_spares[i], picks[i]) if tied[i] else picks[i])
            i += 1
        return trees

    def _frontier_distance(self, ctx: StepContext, wanted: NDArray[np.bool_],
                           at: NDArray[np.int64]) -> NDArray[np.float64]:
        """Hops from each node of `at` to the nearest wanted node, moving only where the master
        may go (within the pool's reach, never through the base); n_nodes where none is reached,
        0 everywhere when nothing is wanted."""
        g = ctx.graph
        src = np.flatnonzero(wanted)
        if src.size == 0:
            return np.zeros(len(at))
        allowed = g.hop_from_base <= ctx.max_hops
        allowed[g.base] = False
        hops = hops_to_nearest(g.indptr, g.indices, src, allowed, at)
        return np.where(hops >= 0, hops, g.n_nodes).astype(np.float64)

    def spares(self, ctx: StepContext, occupied: list[int], n_spares: int) -> list[int]:
        picks = self._grower(ctx).grow(occupied, n_spares)
        # nothing connected left to take (tiny maps): the rest hold at the base
        return picks + [ctx.graph.base] * (n_spares - len(picks))


POLICIES: dict[str, Callable[[], Policy]] = {"chapter": ChapterPolicy, "lookahead": LookaheadPolicy}


def make_policy(name: str) -> Policy:
    try:
        return POLICIES[name]()
    except KeyError:
        raise ValueError(f"unknown policy {name!r} (one of {sorted(POLICIES)})") from None
