"""The `reach-cheap` policy: `reach-ahead`'s trees, each round's master named where
its chain is cheapest; `lookahead`'s rounds on maps too big for a cover cycle, and where a trial
of each says `lookahead`'s cover sooner (the race, below).

`reach` covers within a few per cent of the best lower bound on every map shape of the family
bench, but its chains cost about twice `lookahead`'s: it names the deep end of each round's tree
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
1 km map of `swarmctl bench planner`, 20 UAVs, 1.3-2.6 s a round against `lookahead`'s 20-40 ms;
200 m at 5 m with 250 UAVs, 2.1-2.6 s against 1.2 s). There this policy flies `lookahead`'s rounds
(its step, its chain solve, its spares, its seeded draws: the same rounds bit for bit), and asks
no cycle ahead for the smaller pools either (a pool that shrinks into a cycle's size asks for
its cycle then, due AHEAD_ROUNDS rounds later, as `reach-ahead` does).

A flight may fly another round than the one planned (a short step or a hand-round, when the
planned move cannot keep every UAV heard); the cycle's play rule then picks the same tree again,
its targets not visited, and a tree that cannot be flown from where the swarm stands is asked
for forever (seen on missions/demo.yaml: `reach` and `reach-ahead` stepped the master between two
nodes by the base for hundreds of rounds in a fake flight). So when the tree is the one this
policy gave last and the UAVs do not stand on it, this round is `lookahead`'s (its lookahead reads
the counts and the UAVs where they are), and the next asks the tree again. In the simulator every
round is flown as planned, so this never happens there without a busy master in between.

The trees planned round by round break value ties by the distance from where `reach` would
have its master, the deep end of the last tree this policy planned (kept here; a planner made
anew or resumed starts from its master's node, as `reach` does).

A cycle is a cover found by a greedy and a programme over a few hundred columns, not the
shortest there is, and on a small tight map `lookahead`'s lookahead can cover in fewer rounds
than the cycle plays: missions/demo.yaml (34 targets, 5 UAVs, a tether bound of 7 rounds, and
seven hop-1 nodes, so a 7-round cover takes a fresh hop-1 node every round) has a cycle of 8
trees, its columns' best integer cover 8 (the programme's optimum 6.8), and after the tree
that finds the target a round held by the busy master to the target node; the simulator covers
in 9 rounds against `lookahead`'s 7. So in a visits run (single coverage, or min_visits levels)
the policy races the two, off the round loop: right after the starting pool's cycle the
worker runs a trial of this policy's own rounds from nothing (the cycle played as the
simulator flies it, RoundPlanner.cover_trial) and one of `lookahead`'s, stopped once it cannot
be shorter; when `lookahead`'s covers in fewer rounds the mission flies `lookahead`'s rounds bit
for bit, as on a map too big for a cycle, else this policy's (ties: the cycle's, its chains
are cheaper). The first round waits for the race as it waits for the starting cycle; the
trials are a cycle's play and `lookahead`'s rounds (measured: a family map's `lookahead` coverage
0.03-0.15 s). Measured on the 45 maps of the family bench (seeds 0-4) the cycle wins or ties
on every map, so the figures there are the cycle's; on the demo `lookahead`'s wins (7 rounds
against 9), as on missions/px4_sitl.yaml. A patrol keeps the cycle (its worst idleness is the
cycle's length), and the choice is made once, for the starting pool: a pool that changes size
later keeps it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from .cover_cycle import tree_nodes
from .graph import MapGraph
from .policy import LookaheadPolicy, Policy, StepContext
from .policy_reach import MAX_CYCLE_TARGETS
from .policy_reach_ahead import Job, Jobs, ReachAheadPolicy
from .tree_master import cheapest_master
from .tree_plan import Tree

__all__ = ["CheapTreePolicy", "ReachCheapPolicy", "Trial", "cycle_sized", "lookahead_covers_sooner"]

# the rounds a policy takes to cover from nothing, None when not within the rounds given
# (None: the trial's own cap); RoundPlanner.cover_trial
Trial = Callable[[Policy, int | None], int | None]


class CheapTreePolicy(ReachAheadPolicy):
    """The cycle's trees with the master named where the chain is cheapest (the module), without
    the race against `lookahead`: what ReachCheapPolicy flies when its cycle wins, and its trial."""

    name = "reach-cheap"

    def __init__(self, jobs: Jobs | None = None) -> None:
        super().__init__(jobs)
        self._deep_end: int | None = None  # the last tree's master as `reach` names it
        self._lookahead_rounds = LookaheadPolicy()  # the rounds of a map too big for a cycle, and of a stuck tree
        self._last: frozenset[int] | None = None  # the nodes of the tree this policy gave last

    def prepare(self, g: MapGraph, k: int, targets: NDArray[np.bool_]) -> None:
        if cycle_sized(g, k, targets):
            super().prepare(g, k, targets)

    def configuration(self, ctx: StepContext) -> Tree | None:
        """None (the planner then asks `master_step` and `spares`: `lookahead`'s) on a map too big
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
            self._last = None  # the flight flew another round instead (see the module): `lookahead`'s now
            return None
        self._last = nodes
        wanted = self._wanted(ctx)
        eligible = [n for n in tree_nodes(tree) if wanted[n] or n == tree.chain[-1]]
        return cheapest_master(ctx.graph, tree, eligible)

    def master_step(self, ctx: StepContext) -> int:
        return self._lookahead_rounds.master_step(ctx)

    def spares(self, ctx: StepContext, occupied: list[int], n_spares: int) -> list[int]:
        return self._lookahead_rounds.spares(ctx, occupied, n_spares)


def cycle_sized(g: MapGraph, k: int, targets: NDArray[np.bool_]) -> bool:
    """A pool of k makes a cover cycle on this map (reach's rule, policy_reach.MAX_CYCLE_TARGETS)."""
    return int((targets & (g.hop_from_base <= k)).sum()) <= MAX_CYCLE_TARGETS


class ReachCheapPolicy(CheapTreePolicy):
    """CheapTreePolicy's rounds, or `lookahead`'s when a trial of each says `lookahead`'s cover in
    fewer rounds (the module)."""

    def __init__(self, jobs: Jobs | None = None, trial: Trial | None = None) -> None:
        super().__init__(jobs)
        self._trial = trial  # None: no race (a patrol, or a caller without a planner's trial)
        self._race: Job[bool] | None = None
        self._lookahead = False  # the race went to `lookahead`: its rounds for the whole mission

    def _asked_start(self, g: MapGraph, k: int, targets: NDArray[np.bool_], job: Job[tuple[Tree, ...]]) -> None:
        if self._trial is not None:
            self._race = self._jobs.submit(lookahead_covers_sooner, job, g, k, targets.copy(), self._trial)

    def configuration(self, ctx: StepContext) -> Tree | None:
        if self._race is not None:
            self._lookahead = self._race.result()  # the first round's, as the starting cycle is
            self._race = None
        if self._lookahead:
            return None
        return super().configuration(ctx)


def lookahead_covers_sooner(cycle: Job[tuple[Tree, ...]], g: MapGraph, k: int, targets: NDArray[np.bool_],
                            trial: Trial) -> bool:
    """Whether `lookahead`'s rounds cover in fewer rounds than CheapTreePolicy's playing `cycle`
    (the starting pool's), each tried from nothing; `lookahead`'s trial stops once it cannot be
    shorter. False when the cycle's trial does not cover (nothing to compare)."""
    own = CheapTreePolicy()
    own.adopt(g, k, targets, cycle.result())
    ours = trial(own, None)
    if ours is None or ours <= 1:
        return False
    return trial(LookaheadPolicy(), ours - 1) is not None
