"""The `reach` policy: the round's whole configuration planned as one tree, aimed at the tether bound.

The tether bound (graph.tether_lower_bound) is set by the far rings: a chain puts at most
K - j + 1 UAVs at hop j or more, so the rounds go where far nodes are covered, and near nodes
are covered on the way by relays. The planner asks `configuration` first: core.tree_plan picks
the chain (relays included, chosen for coverage rather than by the chain solver) and the spares
together, each least-visited node worth its ring pressure. Measured on the map family
(`swarmctl bench coverage`, docs/patrol.md).

On maps of at most MAX_CYCLE_TARGETS targets in reach the rounds are the trees of the pool's
cover cycle (core.cover_cycle): a short cover of the map, made once per pool size out of these
trees and the cover programme's columns. In visits mode each round flies the first tree of the
cycle still holding a least-visited target, so a single coverage takes at most the cycle's
length; in a patrol, the tree holding the stalest target, so with one revisit period and every
round arriving the worst idleness is the cycle's length. Measured on the map family: single
coverage over the tether bound, median / worst, edge-corridor 1.35 / 1.52 planned round by
round, 1.28 / 1.48 with the cycle; the patrol's worst case 1.61 chasing the stalest level round
by round, 1.48 with the cycle. The round-by-round trees stay for bigger maps (a cycle there
stalls the round loop for minutes).

`master_step` is the earlier form of this policy, kept for the case `configuration` has no tree
(no node within reach: it then holds the master's node) and for callers that only step:

  candidates  every node the pool can reach (not only the neighbours of pool UAVs): a round
              costs one round however far the master flies, and the chain is re-solved anyway;
  gain        the least-visited nodes the round's configuration covers, each weighed by its hop
              distance from the base (a far node is worth what it costs to come back for it);
  ties        the candidate nearest the current master's node (less flying per round), then
              the lower count, then the seeded generator; spares take the least-visited node
              farthest from the base *in hops* first (in a corridor the straight-line distance
              misleads), then in metres.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .cover_cycle import cover_cycle, pick, tree_nodes
from .graph import MapGraph
from .policy import LookaheadPolicy, StepContext, _draw
from .spares import NeighbourLists, far_cm
from .tree_plan import Layers, Tree, plan_tree, ring_value

__all__ = ["ReachPolicy", "MAX_CYCLE_TARGETS"]

# the cover cycle is made for maps with at most this many targets in the pool's reach: made
# once per pool size, it costs what a whole single coverage does and more (measured: 482
# targets 1.9 s, 1,370 targets 21 s, 2,418 targets 38 s for the greedy part alone), and the round
# loop waits for it; above it each round's tree is planned for that round
MAX_CYCLE_TARGETS = 600


def hop_major_far(g: MapGraph) -> NDArray[np.int64]:
    """A far-from-the-base key ordered by hop ring first, then by whole centimetres: the dense
    rank of (hops, cm), so equal pairs tie exactly and the key stays below spares.FAR_SCALE
    (the count must still dominate the spare key) on any map."""
    hops, cm = g.hop_from_base.astype(np.int64), far_cm(g)
    _, rank = np.unique(np.stack([hops, cm], axis=1), axis=0, return_inverse=True)
    out: NDArray[np.int64] = rank.reshape(-1).astype(np.int64)
    return out


class ReachPolicy(LookaheadPolicy):
    name = "reach"
    hands_on_master = True

    def __init__(self) -> None:
        super().__init__()
        self._layers: tuple[MapGraph, Layers] | None = None
        self._cycles: tuple[MapGraph, dict[tuple[int, bytes], tuple[Tree, ...]]] | None = None

    def _per_map(self, g: MapGraph) -> tuple[MapGraph, NDArray[np.int64], NeighbourLists]:
        """The lookahead's per-map keys, with the spares' far key hop-major (see the module)."""
        if self._per_map_cache is None or self._per_map_cache[0] is not g:
            self._per_map_cache = (g, hop_major_far(g), NeighbourLists(g))
        return self._per_map_cache

    def cycle(self, g: MapGraph, k: int, targets: NDArray[np.bool_]) -> tuple[Tree, ...]:
        """The cover cycle for a pool of k (core.cover_cycle), made once per pool size."""
        key = (k, targets.tobytes())
        if self._cycles is None or self._cycles[0] is not g:
            self._cycles = (g, {})
        if key not in self._cycles[1]:
            self._cycles[1][key] = cover_cycle(g, self._layers_of(g), k, targets)
        return self._cycles[1][key]

    def playable_cycle(self, g: MapGraph, k: int, targets: NDArray[np.bool_]) -> tuple[Tree, ...] | None:
        """The cycle this round plays from (empty: no target in reach), or None to plan the round
        on its own: a map with more than MAX_CYCLE_TARGETS targets in the pool's reach."""
        if int((targets & (g.hop_from_base <= k)).sum()) > MAX_CYCLE_TARGETS:
            return None
        return self.cycle(g, k, targets)

    def _layers_of(self, g: MapGraph) -> Layers:
        if self._layers is None or self._layers[0] is not g:
            self._layers = (g, Layers.of(g))
        return self._layers[1]

    def configuration(self, ctx: StepContext) -> Tree | None:
        """The round's whole tree: a tree of the pool's cover cycle (see the module; None when no
        target is in reach), else one planned for this round (core.tree_plan)."""
        g = ctx.graph
        targets = np.asarray(ctx.targets, dtype=bool)
        wanted = self._wanted(ctx)
        cycle = self.playable_cycle(g, ctx.max_hops, targets)
        if cycle is not None:
            if not cycle:
                return None
            if ctx.staleness:
                # the levels (0: stalest) stand in for the idleness when a caller gives none
                weight = ctx.idleness if ctx.idleness is not None else -np.asarray(ctx.counts, dtype=np.float64)
                return cycle[pick(cycle, weight)]
            # visits: the first tree of the cycle holding a least-visited target (the cycle holds
            # every target in the pool's reach on a connected map; else plan the round below)
            i = pick(cycle, wanted.astype(np.float64))
            if wanted[list(tree_nodes(cycle[i]))].any():
                return cycle[i]
        if ctx.staleness:
            # no cycle to play (too big a map for one, or, reach-ahead, not made yet): chase the
            # stalest level, each node weighed by its hops
            # (a few nodes that change every round: their ring pressure says little)
            value = np.where(wanted, g.hop_from_base, 0).astype(np.float64)
        else:
            value = ring_value(g.hop_from_base, wanted, ctx.max_hops)
        return plan_tree(g, self._layers_of(g), value, np.asarray(ctx.counts, dtype=np.int64), ctx.max_hops,
                         ctx.master_node)

    def master_step(self, ctx: StepContext) -> int:
        g = ctx.graph
        cands = np.flatnonzero((g.hop_from_base <= ctx.max_hops) & (np.arange(g.n_nodes) != g.base))
        if cands.size == 0:
            return int(ctx.master_node)
        wanted = self._wanted(ctx)
        weight = np.where(wanted, g.hop_from_base, 0).astype(np.int64)
        ctx.chains_wanted(cands.tolist())
        grower = self._grower(ctx)
        here = g.xy_m[ctx.master_node]
        near = -np.linalg.norm(g.xy_m[cands] - here, axis=1)
        best_key: tuple[int, float, int] | None = None
        best: list[int] = []
        for c, nr in zip(cands.tolist(), near.tolist(), strict=True):
            chain = ctx.chain_to(c)
            if chain is None:
                continue
            nodes = list(chain[1:])
            spares = grower.grow(nodes, ctx.max_hops - len(nodes))
            config = list(set(nodes) | set(spares))
            key = (int(weight[config].sum()), round(nr, 6), -int(ctx.counts[c]))
            if best_key is None or key > best_key:
                best_key, best = key, [c]
            elif key == best_key:
                best.append(c)
        if not best:
            return int(cands[0])
        return _draw(ctx.rng, np.asarray(best, dtype=np.int64))
