"""MapGraph: nodes, snapping, edges, costs, pruning, views, and the tether bound."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from swarmctl.core.geometry import Box, points_in_boxes, random_boxes, segments_cross_boxes
from swarmctl.core.graph import (
    LinearCommModel,
    MapGraph,
    bfs_hops,
    build_map_graph,
    grid_points_m,
    hops_to_nearest,
    tether_lower_bound,
)

COMM = LinearCommModel(range_m=12, max_cost=10, obstacle_penalty=2, penalty_radius_m=3)
BASE = (32.5, 32.5)


def paper_graph(seed: int | None = 0, comm: LinearCommModel = COMM) -> MapGraph:
    boxes = () if seed is None else random_boxes(70, 70, 6, 5, 15, seed, BASE)
    return build_map_graph((70, 70), 5, BASE, boxes, comm)


def test_open_70x70_has_196_nodes_row_major():
    g = paper_graph(None)
    assert g.n_nodes == 196
    assert g.xy_m[0].tolist() == [2.5, 2.5] and g.xy_m[1].tolist() == [7.5, 2.5]
    assert g.xy_m[14].tolist() == [2.5, 7.5] and g.xy_m[-1].tolist() == [67.5, 67.5]
    assert g.base == 6 * 14 + 6 and g.xy_m[g.base].tolist() == [32.5, 32.5]
    assert g.spacing_m == 5 and g.range_m == 12


def test_edges_in_range_exactly_both_ways_no_self_loops():
    g = paper_graph(None)
    d = np.hypot(*(g.xy_m[g.indices] - g.xy_m[g.tails]).T)
    assert d.max() <= 12 + 1e-9 and d.min() > 0  # no zero-length (self) edges
    # Interior node: all offsets (dx, dy) in 5 m units with 25 (dx^2+dy^2) <= 144.
    offsets = [(i, j) for i in range(-2, 3) for j in range(-2, 3) if (i, j) != (0, 0) and 25 * (i * i + j * j) <= 144]
    assert len(g.neighbors(g.base)) == len(offsets) == 20
    for u, v in zip(g.tails.tolist(), g.indices.tolist(), strict=True):
        assert g.has_edge(v, u)
    assert not g.has_edge(0, 0) and not g.has_edge(0, 195)
    with pytest.raises(KeyError):
        g.edge_cost(0, 195)


def test_range_boundary_is_inclusive():
    # 10 m exactly (two grid steps) with range 10 must be an edge, despite rounding.
    g = build_map_graph((20, 5), 5, (2.5, 2.5), (), LinearCommModel(range_m=10))
    assert g.has_edge(0, 2) and not g.has_edge(0, 3)
    assert g.edge_cost(0, 2) == pytest.approx(10.0)  # max_cost at range_m


def test_costs_linear_monotone_and_max_at_range():
    g = paper_graph(None)
    d = np.hypot(*(g.xy_m[g.indices] - g.xy_m[g.tails]).T)
    assert np.allclose(g.c_comm, 10 * d / 12)  # no boxes: no penalty
    order = np.argsort(d)
    assert np.all(np.diff(g.c_comm[order]) >= -1e-12)
    assert COMM.edge_costs(np.zeros((1, 2)), np.zeros((1, 2)), ())[0] == 0.0  # 0 at distance 0
    assert COMM.edge_costs(np.zeros((1, 2)), np.array([[12.0, 0.0]]), ())[0] == pytest.approx(10.0)


def test_penalty_counts_boxes_near_link():
    box = Box(0, 2, 1, 1)  # 2 m north of a link along y=0 from x=0 to x=10
    p, q = np.array([[0.0, 0.0]]), np.array([[10.0, 0.0]])
    seg = LinearCommModel(penalty_reference="segment")
    mid = LinearCommModel(penalty_reference="midpoint")
    assert seg.obstacle_counts(p, q, [box])[0] == 1  # 2 m from the segment
    assert mid.obstacle_counts(p, q, [box])[0] == 0  # midpoint (5, 0) is 4.1 m away
    assert seg.edge_costs(p, q, [box, Box(4, -4, 2, 1)])[0] == pytest.approx(10 * 10 / 12 + 2 * 2)
    with pytest.raises(ValueError):
        LinearCommModel(penalty_reference="centre")  # type: ignore[arg-type]


@pytest.mark.parametrize("seed", range(8))
def test_obstacles_respected(seed):
    g = paper_graph(seed)
    assert not points_in_boxes(g.xy_m, g.boxes).any()
    assert not segments_cross_boxes(g.xy_m[g.tails], g.xy_m[g.indices], g.boxes).any()
    assert (g.hop_from_base >= 0).all()  # pruned to the base's component
    assert g.hop_from_base[g.base] == 0
    assert np.all(g.c_comm > 0)


def test_wall_blocks_links_and_prunes_unreachable_pocket():
    # A closed pocket in the north-east corner: its nodes are free but cut off from the base.
    walls = [Box(50, 50, 1, 20), Box(50, 50, 20, 1)]
    g = build_map_graph((70, 70), 5, (12.5, 12.5), walls, COMM)
    open_g = build_map_graph((70, 70), 5, (12.5, 12.5), (), COMM)
    pocket = (open_g.xy_m[:, 0] > 51) & (open_g.xy_m[:, 1] > 51)
    assert g.n_nodes == 196 - pocket.sum() - np.count_nonzero(points_in_boxes(open_g.xy_m, walls))
    assert not ((g.xy_m[:, 0] > 51) & (g.xy_m[:, 1] > 51)).any()
    # Compact ids keep row-major order.
    order = np.lexsort((g.xy_m[:, 0], g.xy_m[:, 1]))
    assert (order == np.arange(g.n_nodes)).all()


def test_base_snaps_to_nearest_free_node():
    g = build_map_graph((70, 70), 5, (31.0, 34.0), (), COMM)
    assert g.xy_m[g.base].tolist() == [32.5, 32.5]
    box = Box(30, 30, 5, 5)  # covers node (32.5, 32.5)
    g = build_map_graph((70, 70), 5, (32.4, 32.6), (box,), COMM)
    assert not points_in_boxes(g.xy_m[g.base][None], [box])[0]
    d = np.hypot(*(g.xy_m - [32.4, 32.6]).T)
    assert d[g.base] == pytest.approx(d.min())


def test_hops_match_networkx_and_views():
    g = paper_graph(3)
    nxg = g.to_networkx()
    assert nxg.number_of_nodes() == g.n_nodes and nxg.number_of_edges() == g.n_edges
    lengths = nx.single_source_shortest_path_length(nxg, g.base)
    assert all(g.hop_from_base[n] == h for n, h in lengths.items())
    u, v = int(g.tails[7]), int(g.indices[7])
    assert nxg[u][v]["c_comm"] == g.edge_cost(u, v) == g.c_comm[7]
    assert nxg.nodes[u]["pos"] == tuple(g.xy_m[u])
    csr = g.as_csr()
    assert csr.shape == (g.n_nodes, g.n_nodes) and csr.nnz == g.n_edges
    assert csr[u, v] == g.c_comm[7]


def test_nearest_node_and_readonly():
    g = paper_graph(None)
    assert g.nearest_node(0, 0) == 0 and g.nearest_node(70, 70) == 195
    with pytest.raises(ValueError):
        g.c_comm[0] = 1.0


def test_polygon_area():
    square = build_map_graph([(0, 0), (70, 0), (70, 70), (0, 70)], 5, BASE, (), COMM)
    assert square.n_nodes == 196
    tri = grid_points_m([(0, 0), (70, 0), (0, 70)], 5)
    assert len(tri) == 14 * 13 // 2  # nodes strictly below the diagonal x + y < 70
    assert ((tri[:, 0] + tri[:, 1]) < 70).all()


def test_bfs_hops_unreachable():
    indptr = np.array([0, 1, 1, 1])
    indices = np.array([1])
    assert bfs_hops(indptr, indices, 0).tolist() == [0, 1, -1]


def test_tether_lower_bound():
    # A line base - 1 - 2 - 3 with K = 3: nodes at hop >= 3 get 1 position per round.
    hops = np.array([0, 1, 2, 3])
    assert tether_lower_bound(hops, 3) == 1
    assert tether_lower_bound(hops, 3, min_visits=4) == 4
    # Many nodes at hop 2 with K = 2: j = 2 allows one per round.
    hops = np.array([0, 1] + [2] * 7)
    assert tether_lower_bound(hops, 2) == 7
    # Plain ceil(N / K) when everything is one hop away (base excluded).
    hops = np.array([0] + [1] * 11)
    assert tether_lower_bound(hops, 5) == math.ceil(11 / 5)
    g = paper_graph(0)
    assert tether_lower_bound(g.hop_from_base, 5) >= math.ceil((g.n_nodes - 1) / 5)


@settings(max_examples=200, deadline=None)
@given(data=st.data())
def test_hops_to_nearest_is_bfs_over_the_allowed_subgraph(data):
    """Against scipy's unweighted multi-source Dijkstra on the subgraph of allowed nodes."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra

    g = build_map_graph((40, 40), 5, (2.5, 2.5), (Box(12, 12, 9, 9),), LinearCommModel(range_m=7.5))
    allowed = np.asarray(data.draw(st.lists(st.booleans(), min_size=g.n_nodes, max_size=g.n_nodes)))
    nodes = np.flatnonzero(allowed)
    assume(nodes.size > 0)
    sources = np.asarray(data.draw(st.lists(st.sampled_from(nodes.tolist()), min_size=1, max_size=5)))
    at = np.asarray(data.draw(st.lists(st.integers(0, g.n_nodes - 1), min_size=1, max_size=20)))
    got = hops_to_nearest(g.indptr, g.indices, sources, allowed, at)
    keep = allowed[g.tails] & allowed[g.indices]
    sub = sp.csr_matrix((np.ones(int(keep.sum())), (g.tails[keep], g.indices[keep])), shape=(g.n_nodes,) * 2)
    d = dijkstra(sub, directed=True, indices=np.unique(sources), unweighted=True, min_only=True)[at]
    assert got.tolist() == np.where(np.isfinite(d), d, -1).astype(int).tolist()
