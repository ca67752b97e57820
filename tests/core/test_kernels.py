"""The compiled kernels (core/kernels.py) against their numpy / Python twins, result for result."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core import exact, kernels
from swarmctl.core.graph import LinearCommModel, build_map_graph
from swarmctl.core.rounds import PlannerConfig, RoundPlanner
from swarmctl.core.spares import FAR_SCALE, far_cm

from .test_chain import SETTINGS, csr, graphs
from .test_policy import BOXED, plain_grow

pytestmark = pytest.mark.skipif(not kernels.ENABLED, reason="numba is not installed")


@SETTINGS
@given(graphs(min_n=1, max_n=12, self_loops=True), st.integers(1, 12), st.data())
def test_compiled_pass_is_the_numpy_pass(case, k, data):
    """The whole pass: the same costs, predecessors and layer changes. A pass for some targets:
    the same chains to those (the two may cut other nodes differently; neither answers for them)."""
    n, edges, source, _ = case
    indptr, indices, w = csr(n, edges)
    ie = exact.in_edges(indptr, indices)
    weights = exact.EdgeArrayWeights(w, ie.order)
    goal = data.draw(st.none() | st.sets(st.integers(0, n - 1), min_size=1, max_size=4))
    tables = []
    for enabled in (False, True):
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(kernels, "ENABLED", enabled)
            tables.append(exact.layered_table(ie, weights, source, k, lambda p: 0.0, targets=goal))
    a, b = tables
    if goal is None:
        assert np.array_equal(a.final, b.final) and np.array_equal(a.pred, b.pred)
        assert len(a.changes) == len(b.changes)
        for (a_nodes, a_vals), (b_nodes, b_vals) in zip(a.changes, b.changes, strict=True):
            assert np.array_equal(a_nodes, b_nodes) and np.array_equal(a_vals, b_vals)
    else:
        for t in goal:
            assert a.nodes_to(t) == b.nodes_to(t) and a.best_cost(t) == b.best_cost(t)


def test_compiled_pass_with_a_node_term_is_the_numpy_pass():
    g = build_map_graph((60, 60), 5, (27.5, 27.5), (), LinearCommModel(range_m=12))
    ie = exact.in_edges(g.indptr, g.indices)
    term = 1.5 * np.random.default_rng(3).integers(0, 4, g.n_nodes).astype(float)
    weights = exact.HeadTermWeights(g.c_comm[ie.order], term)
    for goal in (None,):
        pred_np = np.full((9, g.n_nodes), -1, dtype=np.int64)
        cur_np, _ = exact._numpy_pass(ie, weights, g.base, 8, goal, pred_np)
        pred_jit = np.full((9, g.n_nodes), -1, dtype=np.int64)
        cur_jit, _ = kernels.layered_pass(ie.out_indptr, ie.out_indices, ie.indptr, ie.tails, *weights.base_and_term(),
                                          g.base, 8, goal, pred_jit)
        assert np.array_equal(cur_np, cur_jit) and np.array_equal(pred_np, pred_jit)


@settings(max_examples=100, deadline=None)
@given(data=st.data(), seed=st.integers(0, 10**6))
def test_untied_trees_are_the_plain_trees_and_ties_are_where_the_plain_code_draws(data, seed):
    g = BOXED
    counts = np.asarray(data.draw(st.lists(st.integers(0, 2), min_size=g.n_nodes, max_size=g.n_nodes)))
    counts[g.base] = 0
    node = st.integers(0, g.n_nodes - 1).filter(lambda n: n != g.base)
    occupied = data.draw(st.lists(st.lists(node, unique=True, max_size=6), min_size=1, max_size=8))
    n_spares = data.draw(st.lists(st.integers(0, 25), min_size=len(occupied), max_size=len(occupied)))
    key = counts * FAR_SCALE - far_cm(g)
    picks, tied = kernels.grow_untied(g.indptr, g.indices, key, g.base, occupied, n_spares)
    for occ, n, got, tie in zip(occupied, n_spares, picks, tied, strict=True):
        rng = np.random.default_rng(seed)
        before = rng.bit_generator.state
        want = plain_grow(g, counts, rng, occ, n)
        if tie:
            assert rng.bit_generator.state != before  # the plain code drew on the way
            assert want[:len(got)] == got  # and picked these first
            assert len(got) < n
        else:
            assert got == want and rng.bit_generator.state == before  # and drew nothing


@pytest.mark.parametrize("policy", ["lookahead", "chapter"])
def test_a_planner_with_the_kernels_plans_what_one_without_plans(policy, monkeypatch):
    g = build_map_graph((70, 70), 5, (32.5, 32.5), (), LinearCommModel(range_m=12))
    runs = []
    for enabled in (True, False):
        monkeypatch.setattr(kernels, "ENABLED", enabled)
        p = RoundPlanner(g, ("a", "b", "c", "d", "e", "f"), PlannerConfig(beta=1.0, policy=policy, solver="exact",
                                                                          seed=4))
        plans = []
        for _ in range(40):
            plan = p.plan()
            p.commit(plan, dict(plan.assignment))
            plans.append((plan.chain, sorted(plan.assignment.items()), plan.spares, plan.total_cost))
        runs.append((plans, p.snapshot()))
    assert runs[0] == runs[1]
