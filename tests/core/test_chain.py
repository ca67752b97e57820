"""Chain solvers against a brute-force oracle over all simple paths (hypothesis)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmctl.core import exact as exact_module
from swarmctl.core.chain import (
    Chain,
    chain_cost,
    csr_to_networkx,
    dual_ascent,
    dual_ascent_detailed,
    exact,
    exact_all,
    reference_networkx,
)


def csr(n: int, edges: list[tuple[int, int, float]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    edges = sorted(edges)
    indptr = np.zeros(n + 1, dtype=np.int64)
    for u, _, _ in edges:
        indptr[u + 1] += 1
    return np.cumsum(indptr), np.array([v for _, v, _ in edges], dtype=np.int64), np.array(
        [c for _, _, c in edges], dtype=np.float64)


def brute_force(n, edges, source, max_hops):
    """best[k][t] = (cost, hops) of the cheapest simple path with <= k hops (fewest hops on ties)."""
    adj: dict[int, list[tuple[int, float]]] = {u: [] for u in range(n)}
    for u, v, c in edges:
        adj[u].append((v, c))
    best = [[(math.inf, math.inf)] * n for _ in range(max_hops + 1)]

    def walk(u, cost, path):
        hops = len(path) - 1
        for k in range(hops, max_hops + 1):
            if (cost, hops) < best[k][u]:
                best[k][u] = (cost, hops)
        if hops == max_hops:
            return
        for v, c in adj[u]:
            if v not in path:
                path.append(v)
                walk(v, cost + c, path)
                path.pop()

    walk(source, 0.0, [source])
    return best


WEIGHTS = st.one_of(
    st.integers(0, 3).map(float),  # ties and zeros
    st.floats(0, 10, allow_nan=False, allow_infinity=False),
    st.sampled_from([0.1, 0.2, 0.3, 1 / 3, 2 / 3, 10 / 12 * 5, 10 / 12 * 5 * math.sqrt(2)]),
)


@st.composite
def graphs(draw, min_n=4, max_n=9, self_loops=False):
    n = draw(st.integers(min_n, max_n))
    pairs = [(u, v) for u in range(n) for v in range(n) if u != v or self_loops]
    chosen = draw(st.lists(st.sampled_from(pairs), unique=True, max_size=len(pairs)))
    edges = [(u, v, draw(WEIGHTS)) for u, v in chosen]
    source = draw(st.integers(0, n - 1))
    k = draw(st.integers(1, 5))
    return n, edges, source, k


def assert_valid(chain: Chain, indptr, indices, w, source, target, max_hops):
    assert chain.nodes[0] == source and chain.nodes[-1] == target
    assert chain.hops <= max_hops
    assert len(set(chain.nodes)) == len(chain.nodes), "not a simple path"
    assert chain.cost == pytest.approx(chain_cost(indptr, indices, w, chain.nodes), rel=1e-12, abs=1e-12)


SETTINGS = settings(deadline=None, max_examples=400, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(graphs(self_loops=True))
def test_exact_matches_brute_force(case):
    n, edges, source, k = case
    indptr, indices, w = csr(n, edges)
    oracle = brute_force(n, edges, source, k)
    table = exact_all(indptr, indices, w, source, k)
    integral = all(float(c).is_integer() for _, _, c in edges)
    for t in range(n):
        for kk in range(k + 1):
            want_cost, want_hops = oracle[kk][t]
            got = table.chain_to(t, kk)
            if math.isinf(want_cost):
                assert got is None and math.isinf(table.best_cost(t, kk))
                continue
            assert got is not None
            assert_valid(got, indptr, indices, w, source, t, kk)
            assert got.cost == pytest.approx(want_cost, rel=1e-9, abs=1e-12)
            assert table.best_cost(t, kk) == pytest.approx(want_cost, rel=1e-9, abs=1e-12)
            if integral:  # exact sums: fewest hops among the cheapest
                assert got.hops == want_hops
        single = exact(indptr, indices, w, source, t, k)
        assert (single is None) == math.isinf(oracle[k][t][0])
        if single is not None:
            assert single.cost == pytest.approx(oracle[k][t][0], rel=1e-9, abs=1e-12)


@SETTINGS
@given(graphs())
def test_reference_networkx_matches_brute_force(case):
    n, edges, source, k = case
    indptr, indices, w = csr(n, edges)
    g = csr_to_networkx(indptr, indices, w)
    oracle = brute_force(n, edges, source, k)
    for t in range(n):
        got = reference_networkx(g, source, t, k)
        if math.isinf(oracle[k][t][0]):
            assert got is None
        else:
            assert got is not None
            assert_valid(got, indptr, indices, w, source, t, k)
            assert got.cost == pytest.approx(oracle[k][t][0], rel=1e-9, abs=1e-12)


@SETTINGS
@given(graphs(self_loops=True))
def test_dual_ascent_valid_never_better_than_optimum(case):
    n, edges, source, k = case
    indptr, indices, w = csr(n, edges)
    oracle = brute_force(n, edges, source, k)
    for t in range(n):
        out = dual_ascent_detailed(indptr, indices, w, source, t, k)
        if out.chain is None:
            # Measured (bench/dual_ascent_gap.py) and provable: S is empty only when every
            # tree depth equals the BFS hop distance, so dual ascent fails exactly when no
            # chain with <= K hops exists. "unreachable" when no path exists at all.
            assert out.reason in ("unreachable", "no-improving-edge")
            assert math.isinf(oracle[k][t][0])
            if out.reason == "unreachable":
                assert math.isinf(brute_force(n, edges, source, n)[n][t][0])
            continue
        assert_valid(out.chain, indptr, indices, w, source, t, k)
        assert out.chain.cost >= oracle[k][t][0] - 1e-9 * max(1.0, oracle[k][t][0])


def test_source_is_target_and_unreachable():
    indptr, indices, w = csr(3, [(0, 1, 1.0)])
    for solver in (exact, dual_ascent):
        assert solver(indptr, indices, w, 0, 0, 3) == Chain((0,), 0.0)
        assert solver(indptr, indices, w, 0, 2, 3) is None
    assert exact(indptr, indices, w, 0, 1, 0) is None  # zero hops allowed: only the source
    assert dual_ascent_detailed(indptr, indices, w, 0, 2, 3).reason == "unreachable"


def test_dual_ascent_shortens_when_needed():
    # Cheap long way 0-1-2-3 (cost 3) versus dear short way 0-3 (cost 5).
    indptr, indices, w = csr(4, [(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0), (0, 3, 5.0), (0, 2, 2.5)])
    assert dual_ascent(indptr, indices, w, 0, 3, 3).nodes == (0, 1, 2, 3)
    two = dual_ascent_detailed(indptr, indices, w, 0, 3, 2)
    assert two.chain.nodes == (0, 2, 3) and two.chain.cost == 3.5 and two.alpha > 0
    assert exact(indptr, indices, w, 0, 3, 2).nodes == (0, 2, 3)
    assert exact(indptr, indices, w, 0, 3, 1).nodes == (0, 3)
    assert dual_ascent(indptr, indices, w, 0, 3, 1).nodes == (0, 3)


def test_zero_weight_cycles_give_simple_chains():
    # Everything free: any chain has cost 0; the solvers must still return simple chains with
    # the fewest hops.
    edges = [(u, v, 0.0) for u in range(5) for v in range(5)]
    indptr, indices, w = csr(5, edges)
    assert exact(indptr, indices, w, 0, 4, 4).nodes == (0, 4)
    assert dual_ascent(indptr, indices, w, 0, 4, 4).nodes == (0, 4)


def test_dual_ascent_ties_within_tolerance():
    # 0.1 + 0.2 != 0.3 in floating point; dual ascent must see the tie and take fewer hops.
    indptr, indices, w = csr(3, [(0, 1, 0.1), (1, 2, 0.2), (0, 2, 0.3)])
    assert dual_ascent(indptr, indices, w, 0, 2, 1).nodes == (0, 2)
    assert dual_ascent(indptr, indices, w, 0, 2, 2).nodes == (0, 2)


def test_input_validation():
    indptr, indices, w = csr(2, [(0, 1, 1.0)])
    with pytest.raises(ValueError):
        exact(indptr, indices, -w, 0, 1, 1)
    with pytest.raises(ValueError):
        dual_ascent(indptr, indices, np.array([np.nan]), 0, 1, 1)
    with pytest.raises(ValueError):
        exact_all(indptr, indices, np.ones(3), 0, 1)


def full_layered_pass(indptr, indices, w, source, max_hops):
    """The layered pass as it was before the windowing of issue 12: every edge at every layer."""
    n = len(indptr) - 1
    tails = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    by_head = np.argsort(indices, kind="stable")
    heads_s, tails_s, w_s = indices[by_head], tails[by_head], w[by_head]
    seg_heads, seg_starts = np.unique(heads_s, return_index=True)
    seg_len = np.diff(np.append(seg_starts, len(heads_s)))
    position = np.arange(len(heads_s))
    cost = np.full((max_hops + 1, n), np.inf)
    pred = np.full((max_hops + 1, n), -1, dtype=np.int64)
    cost[0, source] = 0.0
    for k in range(1, max_hops + 1):
        prev = cost[k - 1]
        cost[k] = prev
        if len(heads_s) == 0:
            continue
        cand = prev[tails_s] + w_s
        seg_min = np.minimum.reduceat(cand, seg_starts)
        better = (seg_min < prev[seg_heads]) & (seg_heads != source)
        if not better.any():
            cost[k + 1:] = prev
            break
        hit = np.where(cand == np.repeat(seg_min, seg_len), position, len(heads_s))
        first = np.minimum.reduceat(hit, seg_starts)
        v = seg_heads[better]
        cost[k, v] = seg_min[better]
        pred[k, v] = tails_s[first[better]]
    return cost, pred


@pytest.mark.parametrize("share", [0, 8, 10**9])  # layers windowed always, as shipped, never
@SETTINGS
@given(graphs(min_n=1, max_n=12, self_loops=True), st.integers(1, 12))
def test_windowed_pass_is_the_full_pass_bit_for_bit(share, case, k):
    """Windowing skips only work whose result is known: the same costs (exact floats) and the
    same predecessors as visiting every edge at every layer."""
    n, edges, source, _ = case
    indptr, indices, w = csr(n, edges)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(exact_module, "WHOLE_LAYER_SHARE", share)
        table = exact_all(indptr, indices, w, source, k)
    cost, pred = full_layered_pass(indptr, indices, w, source, k)
    assert np.array_equal(table.cost, cost)
    assert np.array_equal(table.pred, pred)


@SETTINGS
@given(graphs(min_n=1, max_n=12, self_loops=True), st.integers(1, 12), st.data())
def test_a_pass_for_some_targets_finds_their_chains_exactly(case, k, data):
    """Cutting the costs dearer than every target's changes none of the targets' chains: the
    same nodes and the same cost as the whole pass, and the table refuses other nodes."""
    from swarmctl.core.exact import EdgeArrayWeights, in_edges, layered_table

    n, edges, source, _ = case
    indptr, indices, w = csr(n, edges)
    targets = data.draw(st.sets(st.integers(0, n - 1), min_size=1, max_size=4))
    full = exact_all(indptr, indices, w, source, k)
    ie = in_edges(indptr, indices)
    cut = layered_table(ie, EdgeArrayWeights(w, ie.order), source, k, lambda p: chain_cost(indptr, indices, w, p),
                        targets=targets)
    for t in targets:
        assert cut.nodes_to(t) == full.nodes_to(t)
        assert cut.best_cost(t) == full.best_cost(t)
    others = set(range(n)) - targets
    if others:
        with pytest.raises(ValueError, match="this table was solved for"):
            cut.nodes_to(min(others))
