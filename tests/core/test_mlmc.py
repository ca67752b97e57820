"""Dual ascent's loops (core/mlmc.py): the compiled tree and step against their Python / numpy
twins, the tree's early stop against the whole tree, and dual ascent against the plain
Algorithm 1 as it was before them (all in Python over whole trees), result for result."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmctl.core import kernels, mlmc
from swarmctl.core.chain import Chain, DualAscentOutcome, chain_cost, dual_ascent_detailed
from swarmctl.core.graph import LinearCommModel, build_map_graph
from swarmctl.core.rounds import PlannerConfig, RoundPlanner

from .test_chain import SETTINGS, csr, graphs

needs_numba = pytest.mark.skipif(not kernels.ENABLED, reason="numba is not installed")
ALPHAS = st.one_of(st.just(0.0), st.sampled_from([0.1, 1 / 3, 2.5]), st.floats(0, 20, allow_nan=False))
# weights whose sums tie only within the tolerance (0.1 + 0.2 > 0.3, a hair below 0.3 + 1 ulp),
# where the tie-break, not the arithmetic, picks the label
NEAR_TIES = st.sampled_from([0.0, 0.1, 0.2, 0.3, 0.1 + 0.2, math.nextafter(0.3, 1.0), math.nextafter(0.3, 0.0),
                             0.4, 0.5, 0.7, 1 / 3, 2 / 3, 1.0])


@st.composite
def tie_graphs(draw, max_n=10):
    """Random digraphs with self loops and near-tie weights (test_chain.graphs' shape)."""
    n = draw(st.integers(1, max_n))
    pairs = [(u, v) for u in range(n) for v in range(n)]
    chosen = draw(st.lists(st.sampled_from(pairs), unique=True, max_size=len(pairs)))
    return n, [(u, v, draw(NEAR_TIES)) for u, v in chosen], draw(st.integers(0, n - 1)), draw(st.integers(1, 5))


GRAPHS = st.one_of(graphs(min_n=1, max_n=12, self_loops=True), tie_graphs())


def plain_dual_ascent(indptr, indices, w, source, target, max_hops, alpha0=0.0) -> DualAscentOutcome:
    """Algorithm 1 as chain.py had it before issue 25: whole Python trees, numpy steps."""
    n = len(indptr) - 1
    if source == target:
        return DualAscentOutcome(Chain((source,), 0.0), "source", 0, alpha0)
    indptr_l, indices_l, w_l = indptr.tolist(), indices.tolist(), w.tolist()
    tails = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    alpha, iterations, prev = float(alpha0), 0, None
    while True:
        y_l, q_l, pred = mlmc.mlmc_tree(indptr_l, indices_l, w_l, n, source, alpha)
        iterations += 1
        if q_l[target] < 0:
            return DualAscentOutcome(None, "unreachable", iterations, alpha)
        path = mlmc.tree_path(np.asarray(pred, dtype=np.int64), source, target)
        if path is not None and len(path) - 1 <= max_hops:
            return DualAscentOutcome(Chain(path, chain_cost(indptr, indices, w, path)), "found", iterations, alpha)
        y, q = np.asarray(y_l), np.asarray(q_l, dtype=np.int64)
        in_s = (q[tails] >= 0) & (q[indices] > q[tails] + 1)
        if not in_s.any():
            return DualAscentOutcome(None, "no-improving-edge", iterations, alpha)
        depth_sum = int(q[q > 0].sum())
        if prev is not None and depth_sum >= prev:
            return DualAscentOutcome(None, "stalled", iterations, alpha)
        prev = depth_sum
        u_s, v_s = tails[in_s], indices[in_s]
        slack = (y[u_s] + (w[in_s] + alpha)) - y[v_s]
        alpha += max(float(np.min(slack / (q[v_s] - (q[u_s] + 1)))), 0.0)


def both_trees(indptr, indices, w, source, alpha, target, monkeypatch):
    got = []
    for enabled in (False, True):
        monkeypatch.setattr(kernels, "ENABLED", enabled)
        got.append(mlmc.tree(indptr, indices, w, source, alpha, target))
    return got


def assert_same_tree(a, b):
    for x, y in zip(a, b, strict=True):
        assert x.dtype == y.dtype and np.array_equal(x, y)


@needs_numba
@SETTINGS
@given(GRAPHS, ALPHAS, st.integers(-1, 11))
def test_compiled_tree_is_the_python_tree(case, alpha, target):
    """Labels, depths and predecessors, bit for bit, with and without the stop at a target."""
    n, edges, source, _ = case
    indptr, indices, w = csr(n, edges)
    target = min(target, n - 1)
    with pytest.MonkeyPatch.context() as mp:
        plain, compiled = both_trees(indptr, indices, w, source, alpha, target, mp)
    assert_same_tree(plain, compiled)


@SETTINGS
@given(GRAPHS, ALPHAS, st.data())
def test_the_stopped_tree_has_the_whole_trees_chain(case, alpha, data):
    n, edges, source, _ = case
    indptr, indices, w = csr(n, edges)
    target = data.draw(st.integers(0, n - 1))
    n_l, i_l, w_l = indptr.tolist(), indices.tolist(), w.tolist()
    y_all, q_all, pred_all = mlmc.mlmc_tree(n_l, i_l, w_l, n, source, alpha)
    y, q, pred = mlmc.mlmc_tree(n_l, i_l, w_l, n, source, alpha, target)
    assert q[target] == q_all[target]
    if q_all[target] < 0:
        assert (y, q, pred) == (y_all, q_all, pred_all)  # never reached: the whole tree was grown
        return
    path = mlmc.tree_path(np.asarray(pred), source, target)
    assert path == mlmc.tree_path(np.asarray(pred_all), source, target)
    assert path is not None and all(y[v] == y_all[v] and q[v] == q_all[v] for v in path)


@needs_numba
@SETTINGS
@given(GRAPHS, ALPHAS)
def test_compiled_step_is_the_numpy_step(case, alpha):
    n, edges, source, _ = case
    indptr, indices, w = csr(n, edges)
    y, q, _ = mlmc.tree(indptr, indices, w, source, alpha)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(kernels, "ENABLED", False)
        plain = mlmc.dual_step(indptr, indices, w, y, q, alpha)
    compiled = mlmc.dual_step(indptr, indices, w, y, q, alpha)
    assert plain[:2] == compiled[:2]
    if plain[0]:
        assert plain[2] == compiled[2]


@SETTINGS
@given(GRAPHS, st.data())
def test_dual_ascent_is_the_plain_algorithm(case, data):
    """Chain, cost, reason, iterations and alpha, as exact floats, compiled or not."""
    n, edges, source, k = case
    indptr, indices, w = csr(n, edges)
    target = data.draw(st.integers(0, n - 1))
    alpha0 = data.draw(st.sampled_from([0.0, 0.5]))
    want = plain_dual_ascent(indptr, indices, w, source, target, k, alpha0)
    for enabled in (False, True) if kernels.ENABLED else (False,):
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(kernels, "ENABLED", enabled)
            assert dual_ascent_detailed(indptr, indices, w, source, target, k, alpha0) == want


@pytest.fixture(scope="module")
def mid_map():
    return build_map_graph((250, 250), 5, (127.5, 127.5), (), LinearCommModel(range_m=25))


@needs_numba
@pytest.mark.parametrize("alpha", [0.0, 0.7, 6.0])
def test_compiled_tree_on_a_map_is_the_python_tree(mid_map, alpha, monkeypatch):
    """2,500 nodes and 100k links: the compiled heap grows past its first size many times."""
    g = mid_map
    w = g.c_comm + np.random.default_rng(1).integers(0, 3, g.n_edges)
    for target in (-1, g.n_nodes - 1, g.base + 3):
        plain, compiled = both_trees(g.indptr, g.indices, w, g.base, alpha, target, monkeypatch)
        assert_same_tree(plain, compiled)


@pytest.mark.parametrize("hops", [3, 5, 20])
def test_dual_ascent_on_a_map_is_the_plain_algorithm(hops):
    g = build_map_graph((100, 100), 5, (47.5, 47.5), (), LinearCommModel(range_m=12))
    w = g.c_comm + 2.0 * np.random.default_rng(2).integers(0, 3, g.n_edges)
    steps = []
    for target in (g.n_nodes - 1, 0, 250, 215, 20):
        want = plain_dual_ascent(g.indptr, g.indices, w, g.base, target, hops)
        got = dual_ascent_detailed(g.indptr, g.indices, w, g.base, target, hops)
        assert got == want
        steps.append(got.iterations)
    if hops <= 6:
        assert max(steps) > 1  # far targets for few hops: alpha stepped, whole trees were read


def test_the_weights_kept_between_rounds_are_the_whole_map_expression():
    """Round after round (a few counts change, then many), the same floats as c_comm + term[head]."""
    g = build_map_graph((70, 70), 5, (32.5, 32.5), (), LinearCommModel(range_m=12))
    # lookahead: its rounds solve the chain on these weights (reach-cheap's trees solve none)
    p = RoundPlanner(g, tuple(f"u{i}" for i in range(5)), PlannerConfig(beta=1.0, policy="lookahead"))
    seen = set()
    for r in range(14):
        if r == 10:
            p.counts.total[:] += 1  # every head's term changes: the whole-map rewrite
        chains = p._chains(5, None)
        assert chains.term is not None
        full = chains.full_weights()
        assert np.array_equal(full, g.c_comm + chains.term[g.indices]) and not full.flags.writeable
        seen.add(full.tobytes())
        plan = p.plan()
        p.commit(plan, dict(plan.assignment))
    assert len(seen) >= 10  # the weights did change from round to round


@needs_numba
@pytest.mark.parametrize("policy", ["lookahead", "chapter"])
def test_a_dual_ascent_planner_plans_the_same_with_and_without_numba(policy, monkeypatch):
    g = build_map_graph((70, 70), 5, (32.5, 32.5), (), LinearCommModel(range_m=12))
    runs = []
    for enabled in (True, False):
        monkeypatch.setattr(kernels, "ENABLED", enabled)
        p = RoundPlanner(g, ("a", "b", "c", "d", "e", "f"), PlannerConfig(beta=1.0, policy=policy, seed=4))
        plans = []
        for _ in range(40):
            plan = p.plan()
            p.commit(plan, dict(plan.assignment))
            plans.append((plan.chain, plan.solver, sorted(plan.assignment.items()), plan.spares, plan.total_cost))
        runs.append((plans, p.snapshot()))
    assert runs[0] == runs[1]
    assert {solver for _, solver, *_ in runs[0][0]} == {"dual-ascent"}
