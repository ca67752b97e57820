"""The `reach` policy: the default policy's one round of lookahead, aimed at the tether bound.

The tether bound (graph.tether_lower_bound) is set by the far rings: a chain puts at most
K - j + 1 UAVs at hop j or more, so the rounds go where far nodes are covered, and near nodes
are covered on the way by relays. Three changes to `default`, measured on the map family
(`swarmctl bench coverage`, README "Long-term patrol"):

  candidates  every node the pool can reach (not only the neighbours of pool UAVs): a round
              costs one round however far the master flies, and the chain is re-solved anyway;
  gain        the least-visited nodes the round's configuration covers, each weighed by its hop
              distance from the base (a far node is worth what it costs to come back for it);
  ties        the candidate nearest the current master's node (less flying per round), then
              the lower count, then the seeded generator; spares take the least-visited node
              farthest from the base *in hops* first (in a corridor the straight-line distance
              misleads), then in metres.

Everything else (the chain, the spares' tree, the base excluded, the reach limit) is `default`'s.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .graph import MapGraph
from .policy import DefaultPolicy, StepContext, _draw

__all__ = ["ReachPolicy"]

_HOP_SCALE = 10**7  # cm: beyond any map a tether spans, so the hop ring decides first


class ReachPolicy(DefaultPolicy):
    name = "reach"
    hands_on_master = True

    @staticmethod
    def _far_cm(g: MapGraph) -> NDArray[np.int64]:
        far: NDArray[np.int64] = DefaultPolicy._far_cm(g) + g.hop_from_base.astype(np.int64) * _HOP_SCALE
        return far

    def master_step(self, ctx: StepContext) -> int:
        g = ctx.graph
        cands = np.flatnonzero((g.hop_from_base <= ctx.max_hops) & (np.arange(g.n_nodes) != g.base))
        if cands.size == 0:
            return int(ctx.master_node)
        wanted = self._wanted(ctx)
        weight = np.where(wanted, g.hop_from_base, 0).astype(np.int64)
        far_cm = self._far_cm(g)
        here = g.xy_m[ctx.master_node]
        near = -np.linalg.norm(g.xy_m[cands] - here, axis=1)
        best_key: tuple[int, float, int] | None = None
        best: list[int] = []
        for c, nr in zip(cands.tolist(), near.tolist(), strict=True):
            chain = ctx.chain_to(c)
            if chain is None:
                continue
            nodes = list(chain[1:])
            spares = self._grow(ctx, nodes, ctx.max_hops - len(nodes), far_cm)
            config = list(set(nodes) | set(spares))
            key = (int(weight[config].sum()), round(nr, 6), -int(ctx.counts[c]))
            if best_key is None or key > best_key:
                best_key, best = key, [c]
            elif key == best_key:
                best.append(c)
        if not best:
            return int(cands[0])
        return _draw(ctx.rng, np.asarray(best, dtype=np.int64))
