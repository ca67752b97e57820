"""The `reach-cheap` policy: `reach-ahead`'s trees, each round's master named where
its chain is cheapest; `default`'s rounds on maps too big for a cover cycle.

`reach` covers within a few per cent of the best lower bound on every map shape of the family
bench, but its chains cost about twice `default`'s: it names the deep end of each round's tree
master, so the chain base -> master runs the whole depth of the tree (docs/policies.md, "What the
chains cost"). Which UAV of a connected tree is master changes nothing of the tree: every UAV
stays linked to the base through the others. So this policy plans the trees `reach-ahead`
plans (its cover cycles made off the round loop, the rounds before a cycle is due planned each
on its own) and names master the node whose chain within the tree costs least (core.tree_master)
among the least-visited targets the tree holds (the round is flown for them; the chapter's master
is the UAV that goes where nobody has been) and `reach`'s own master: so a round's chain never
costs more than `reach-ahead`'s (in a round it plans a tree for: see the stuck tree below). The
trees, hence the coverage, are `reach-ahead`'s round for round (tests/core/test_policy_reach_cheap.py).
Measured in docs/policies.md ("What the chains cost").

On a map whose pool's reach holds more than policy_reach.MAX_CYCLE_TARGETS targets no cycle is
made, and `reach` plans each round's tree for that round, seconds a round at scale (measured: the
1 km map of `swarmctl bench planner`, 20 UAVs, 1.3-2.6 s a round against `default`'s 20-40 ms;
200 m at 5 m with 250 UAVs, 2.1-2.6 s against 1.2 s). There this policy flies `default`'s rounds
(its step, its chain solve, its spares, its seeded draws: the same rounds bit for bit), and asks
no cycle ahead for the smaller pools either (a pool that shrinks into a cycle's size asks for
its cycle then, due AHEAD_ROUNDS rounds later, as `reach-ahead` does).

A flight may fly another round than the one planned (a short step or a hand-round, when the
planned move cannot keep every UAV heard); the cycle's play rule then picks the same tree again,
its targets not visited, and a tree that cannot be flown from where the swarm stands is asked
for forever (seen on missions/demo.yaml: `reach` and `reach-ahead` stepped the master between two
nodes by the base for hundreds of rounds in a fake flight). So when the tree is the one this
policy gave last and the UAVs do not stand on it, this round is `default`'s (its lookahead reads
the counts and the UAVs where they are), and the next asks the tree again. In the simulator every
round is flown as planned, so this never happens there without a busy master in between.

The trees planned round by round break value ties by the distance from where `reach` would
have its master, the deep end of the last tree this policy planned (kept here; a planner made
anew or resumed starts from its master's node, as `reach` does).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from .cover_cycle import tree_nodes
from .graph import MapGraph
from .policy import DefaultPolicy, StepContext
from .policy_reach import MAX_CYCLE_TARGETS
from .policy_reach_ahead import Jobs, ReachAheadPolicy
from .tree_master import cheapest_master
from .tree_plan import Tree

__all__ = ["ReachCheapPolicy", "cycle_sized"]


class ReachCheapPolicy(ReachAheadPolicy):
    name = "reach-cheap"

    def __init__(self, jobs: Jobs | None = None) -> None:
        super().__init__(jobs)
        self._deep_end: int | None = None  # the last tree's master as `reach` names it
        self._default = DefaultPolicy()  # the rounds of a map too big for a cycle, and of a stuck tree
        self._last: frozenset[int] | None = None  # the nodes of the tree this policy gave last

    def prepare(self, g: MapGraph, k: int, targets: NDArray[np.bool_]) -> None:
        if cycle_sized(g, k, targets):
            super().prepare(g, k, targets)

    def configuration(self, ctx: StepContext) -> Tree | None:
        """None (the planner then asks `master_step` and `spares`: `default`'s) on a map too big
        for a cycle, else `reach-ahead`'s tree with its master named anew (see the module)."""
        if not cycle_sized(ctx.graph, ctx.max_hops, np.asarray(ctx.targets, dtype=bool)):
            return None
        planning = ctx if self._deep_end is None else replace(ctx, master_node=self._deep_end)
        tree = super().configuration(planning)
        if tree is None:
            return None
        self._deep_end = tree.chain[-1]
        nodes = tree_nodes(tree)
        if nodes == self._last and not nodes <= {ctx.master_node, *ctx.pool_nodes}:
            self._last = None  # the flight flew another round instead (see the module): `default`'s now
            return None
        self._last = nodes
        wanted = self._wanted(ctx)
        eligible = [n for n in tree_nodes(tree) if wanted[n] or n == tree.chain[-1]]
        return cheapest_master(ctx.graph, tree, eligible)

    def master_step(self, ctx: StepContext) -> int:
        return self._default.master_step(ctx)

    def spares(self, ctx: StepContext, occupied: list[int], n_spares: int) -> list[int]:
        return self._default.spares(ctx, occupied, n_spares)


def cycle_sized(g: MapGraph, k: int, targets: NDArray[np.bool_]) -> bool:
    """A pool of k makes a cover cycle on this map (reach's rule, policy_reach.MAX_CYCLE_TARGETS)."""
    return int((targets & (g.hop_from_base <= k)).sum()) <= MAX_CYCLE_TARGETS
