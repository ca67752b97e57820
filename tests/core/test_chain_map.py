"""Chain solvers on the reference 70x70 map with random visit counts."""

from __future__ import annotations

import numpy as np
import pytest

from swarmctl.core.chain import chain_cost, csr_to_networkx, dual_ascent, exact, exact_all, reference_networkx
from swarmctl.core.geometry import random_boxes
from swarmctl.core.graph import LinearCommModel, build_map_graph


@pytest.fixture(scope="module", params=[0, 1])
def paper(request):
    boxes = random_boxes(70, 70, 6, 5, 15, request.param, (32.5, 32.5))
    g = build_map_graph((70, 70), 5, (32.5, 32.5), boxes, LinearCommModel())
    counts = np.random.default_rng(request.param).integers(0, 12, g.n_nodes)
    return g, g.c_comm + 1.0 * counts[g.indices]


@pytest.mark.parametrize("k", [2, 5])
def test_exact_matches_reference_on_every_target(paper, k):
    g, w = paper
    nxg = csr_to_networkx(g.indptr, g.indices, w)
    table = exact_all(g.indptr, g.indices, w, g.base, k)
    for t in range(g.n_nodes):
        ref = reference_networkx(nxg, g.base, t, k)
        got = table.chain_to(t)
        assert (got is None) == (ref is None) == (g.hop_from_base[t] > k)
        if got is None:
            continue
        assert got.cost == pytest.approx(ref.cost, rel=1e-12)
        assert got.hops <= k and len(set(got.nodes)) == len(got.nodes)
        assert all(g.has_edge(a, b) for a, b in zip(got.nodes, got.nodes[1:], strict=False))
        assert exact(g.indptr, g.indices, w, g.base, t, k) == got


def test_table_is_monotone_in_k(paper):
    g, w = paper
    table = exact_all(g.indptr, g.indices, w, g.base, 8)
    assert np.all(table.cost[1:] <= table.cost[:-1])  # inf <= inf holds; diff would give nan
    reach = np.isfinite(table.cost)
    assert (reach.sum(axis=1) == [(g.hop_from_base <= k).sum() for k in range(9)]).all()


def test_dual_ascent_valid_and_close(paper):
    g, w = paper
    table = exact_all(g.indptr, g.indices, w, g.base, 5)
    for t in range(0, g.n_nodes, 3):
        got = dual_ascent(g.indptr, g.indices, w, g.base, t, 5)
        if g.hop_from_base[t] > 5:
            assert got is None
            continue
        assert got is not None and got.hops <= 5
        assert got.cost == pytest.approx(chain_cost(g.indptr, g.indices, w, got.nodes))
        assert got.cost >= table.best_cost(t) * (1 - 1e-12)
