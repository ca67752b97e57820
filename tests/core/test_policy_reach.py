"""The `reach` policy: its step is the best configuration over every node the pool reaches,
checked by brute force (every candidate's chain from the exact solver, its spares, its
hop-weighted gain), on small hand-built maps."""

from __future__ import annotations

from unittest import mock

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core import policy as policy_mod
from swarmctl.core import spares as spares_mod
from swarmctl.core.graph import LinearCommModel, build_map_graph
from swarmctl.core.policy import LookaheadPolicy
from swarmctl.core.policy_reach import ReachPolicy
from swarmctl.core.rounds import PlannerConfig, RoundPlanner

from .test_policy import GRID, ctx_for

GRID6 = build_map_graph((30, 30), 5, (2.5, 2.5), (), LinearCommModel(range_m=7.5))


def brute_gain(g, ctx, node):
    """The hop-weighted count of least-visited reachable targets in the configuration to `node`."""
    chain = ctx.chain_to(node)
    if chain is None:
        return None
    nodes = list(chain[1:])
    spares = ReachPolicy().spares(ctx, nodes, ctx.max_hops - len(nodes))
    config = set(nodes) | set(spares)
    config.discard(g.base)
    reach = ctx.targets & (g.hop_from_base <= ctx.max_hops)
    low = ctx.counts[reach].min()
    return sum(int(g.hop_from_base[n]) for n in config if reach[n] and ctx.counts[n] == low)


@settings(max_examples=60, deadline=None)
@given(counts=st.lists(st.integers(0, 2), min_size=36, max_size=36), master=st.integers(1, 35),
       k=st.integers(2, 6), seed=st.integers(0, 1000))
def test_the_step_maximises_the_hop_weighted_gain_over_every_reachable_node(counts, master, k, seed):
    g = GRID6
    counts[0] = 0
    master = master if g.hop_from_base[master] <= k else 1
    ctx = ctx_for(g, counts, master, k, seed=seed)
    # spares break their ties with the generator: draw the first option, so that the policy's
    # configurations and the brute force's are the same ones
    first = lambda rng, options: int(options[0])  # noqa: E731
    with mock.patch.object(policy_mod, "_draw", first), mock.patch.object(spares_mod, "draw", first):
        step = ReachPolicy().master_step(ctx)
        gains = {n: brute_gain(g, ctx, n) for n in range(g.n_nodes)
                 if n != g.base and g.hop_from_base[n] <= k}
        assert step != g.base and g.hop_from_base[step] <= k
        assert brute_gain(g, ctx, step) == max(v for v in gains.values() if v is not None)


def test_its_choice_is_never_worse_than_defaults_by_the_same_measure():
    """Default's candidates (neighbours of pool UAVs) are a subset of reach's."""
    rng = np.random.default_rng(4)
    first = lambda rng, options: int(options[0])  # noqa: E731
    with mock.patch.object(policy_mod, "_draw", first), mock.patch.object(spares_mod, "draw", first):
        _never_worse(rng)


def _never_worse(rng):
    for trial in range(40):
        counts = rng.integers(0, 2, 36)
        counts[0] = 0
        ctx = ctx_for(GRID6, counts, master_node=int(rng.integers(1, 8)), k=4, seed=trial)
        d = LookaheadPolicy().master_step(ctx)
        r = ReachPolicy().master_step(ctx_for(GRID6, counts, ctx.master_node, 4, seed=trial))
        assert brute_gain(GRID6, ctx, r) >= brute_gain(GRID6, ctx, d)


def test_ties_go_to_the_node_nearest_the_master():
    ctx = ctx_for(GRID, np.zeros(16), master_node=15, k=5)
    a = ReachPolicy().master_step(ctx)
    assert np.linalg.norm(GRID.xy_m[a] - GRID.xy_m[15]) <= 5.0 * 2 ** 0.5 + 1e-9


def test_the_planner_runs_it_by_name_and_covers_a_map():
    p = RoundPlanner(GRID6, ("a", "b", "c", "d"), PlannerConfig(policy="reach", seed=1))
    assert isinstance(p.policy, ReachPolicy)
    for _ in range(200):
        plan = p.plan()
        if p.commit(plan, dict(plan.assignment)).covered:
            break
    assert p.covered()
