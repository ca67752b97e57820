"""Flight routes round tall boxes, checked against brute-force oracles.

Random maps put box walls and route ends on a 0.25 m lattice, so every blocking decision has
an exact rational answer: the oracle decides it with Fractions, independently of the float
slab test in geometry.py (with that tolerance of 1e-9 m and lattice coordinates, the two can
only disagree if the float test were wrong). Two oracles of the shortest length:
- the full visibility graph (every corner of every blocking box, start, goal; exact
  blocking test; networkx Dijkstra): the optimum, by the corner theorem in route.py;
- a 0.5 m 8-connected grid (no theorem at all): any path it finds is a real free path, so the
  router must be at least as short, and must find a route whenever the grid does.
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from swarmctl.core.geometry import Box, blocking_boxes, blocks_layer, segments_cross_boxes
from swarmctl.core.route import InsideBoxError, LayerRouter, NoRouteError, Router, path_length_m, route

Q = Fraction


def crosses_exact(p: tuple[float, float], q: tuple[float, float], box: Box) -> bool:
    """Does segment p-q meet the OPEN box? Exact: the t with p + t (q - p) strictly inside both
    slabs form an open interval (a, b) (all t for a flat axis inside its slab); the segment meets
    the box when that interval is nonempty and overlaps [0, 1]."""
    a: Fraction | None = None  # None: unbounded
    b: Fraction | None = None
    for u, v, lo, hi in ((p[0], q[0], box.x_m, box.x_max_m), (p[1], q[1], box.y_m, box.y_max_m)):
        u, v, lo, hi = Q(u), Q(v), Q(lo), Q(hi)
        d = v - u
        if d == 0:
            if not lo < u < hi:
                return False
            continue
        t0, t1 = sorted(((lo - u) / d, (hi - u) / d))
        a = t0 if a is None else max(a, t0)
        b = t1 if b is None else min(b, t1)
    if a is None or b is None:  # both axes flat and inside: the point is in the box
        return True
    return a < b and a < 1 and b > 0


def inside_exact(xy: tuple[float, float], box: Box) -> bool:
    return Q(box.x_m) < Q(xy[0]) < Q(box.x_max_m) and Q(box.y_m) < Q(xy[1]) < Q(box.y_max_m)


def free_exact(p, q, boxes) -> bool:
    return not any(crosses_exact(p, q, b) for b in boxes)


def oracle_visibility_m(boxes, s, g) -> float | None:
    """Shortest free path over all corners (none filtered) + s + g; None when there is none."""
    pts = [s, g] + [c for b in boxes for c in ((b.x_m, b.y_m), (b.x_max_m, b.y_m), (b.x_m, b.y_max_m),
                                                (b.x_max_m, b.y_max_m))]
    graph: nx.Graph[int] = nx.Graph()
    graph.add_nodes_from(range(len(pts)))
    for i, j in itertools.combinations(range(len(pts)), 2):
        if free_exact(pts[i], pts[j], boxes):
            graph.add_edge(i, j, w=math.dist(pts[i], pts[j]))
    try:
        return float(nx.dijkstra_path_length(graph, 0, 1, weight="w"))
    except nx.NetworkXNoPath:
        return None


def oracle_grid_m(boxes, s, g, lo_m=-2.0, hi_m=22.0, step_m=0.5) -> float | None:
    """Shortest path on an 8-connected grid (plus s and g joined to every grid point within
    one step), every edge tested free; an upper bound of the true optimum, or None."""
    ax = np.arange(lo_m, hi_m + step_m / 2, step_m)
    gx, gy = np.meshgrid(ax, ax)
    pts = np.vstack([np.array([s, g]), np.column_stack([gx.ravel(), gy.ravel()])])
    n_side = len(ax)
    idx = np.arange(n_side * n_side).reshape(n_side, n_side) + 2
    pairs = [np.column_stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()]),
             np.column_stack([idx[:-1, :].ravel(), idx[1:, :].ravel()]),
             np.column_stack([idx[:-1, :-1].ravel(), idx[1:, 1:].ravel()]),
             np.column_stack([idx[:-1, 1:].ravel(), idx[1:, :-1].ravel()])]
    for k, end in enumerate((s, g)):
        near = np.flatnonzero(np.max(np.abs(pts[2:] - end), axis=1) <= step_m) + 2
        pairs.append(np.column_stack([np.full(len(near), k), near]))
    e = np.vstack(pairs)
    e = e[~segments_cross_boxes(pts[e[:, 0]], pts[e[:, 1]], boxes)]
    w = np.hypot(*(pts[e[:, 0]] - pts[e[:, 1]]).T)
    m = sp.csr_matrix((w + 1e-300, (e[:, 0], e[:, 1])), shape=(len(pts), len(pts)))
    d = dijkstra(m, directed=False, indices=0)[1]
    return None if not np.isfinite(d) else float(d)


lattice = st.integers(0, 80).map(lambda k: k / 4)  # 0 .. 20 m in 0.25 m steps
west = st.integers(0, 12).map(lambda k: k / 4)  # 0 .. 3 m
east = st.integers(68, 80).map(lambda k: k / 4)  # 17 .. 20 m
box_st = st.builds(
    lambda x, y, w, h, top: Box(float(x), float(y), float(w), float(h), top),
    st.integers(0, 16), st.integers(0, 16), st.integers(1, 6), st.integers(1, 6),
    st.one_of(st.none(), st.integers(0, 20).map(float)),
)
# Walls between a west start and an east goal, so that most routes must detour.
wall_st = st.builds(
    lambda x, y, w, h, top: Box(float(x), float(y), float(w), float(h), top),
    st.integers(3, 12), st.integers(0, 14), st.integers(1, 5), st.integers(1, 12),
    st.one_of(st.none(), st.none(), st.integers(0, 20).map(float)),
)
maps = st.one_of(
    st.tuples(st.lists(box_st, max_size=5), lattice, lattice, lattice, lattice),
    st.tuples(st.lists(wall_st, min_size=1, max_size=6), west, lattice, east, lattice),
)


def check_route(boxes, s, g, layer_alt_m, clearance_m, r) -> float:
    """The route's invariants; returns its length."""
    blocking = blocking_boxes(boxes, layer_alt_m, clearance_m)
    assert r[-1] == g
    pts = [s, *r]
    for a, b in itertools.pairwise(pts):
        assert free_exact(a, b, blocking), (a, b)
    length = path_length_m(s, r)
    assert length >= math.dist(s, g) - 1e-9
    return length


@settings(max_examples=150, deadline=None)
@given(maps, st.sampled_from([6.0, 10.0, 14.0]), st.sampled_from([0.0, 2.0]), st.booleans())
def test_routes_are_free_and_shortest(case, layer_alt_m, clearance_m, backwards):
    boxes, sx, sy, gx, gy = case
    s, g = ((gx, gy), (sx, sy)) if backwards else ((sx, sy), (gx, gy))
    blocking = blocking_boxes(boxes, layer_alt_m, clearance_m)
    assume(not any(inside_exact(s, b) or inside_exact(g, b) for b in blocking))
    best = oracle_visibility_m(blocking, s, g)
    try:
        r = route(boxes, s, g, layer_alt_m, clearance_m)
    except NoRouteError:
        assert best is None
        assert oracle_grid_m(blocking, s, g) is None
        event("no route")
        return
    assert best is not None
    length = check_route(boxes, s, g, layer_alt_m, clearance_m, r)
    assert length == pytest.approx(best, abs=1e-6)
    if free_exact(s, g, blocking):
        assert r == (g,)
    event("detour" if len(r) > 1 else "straight")


@settings(max_examples=40, deadline=None)
@given(maps)
def test_no_grid_path_is_shorter_than_the_route(case):
    """Independent of the corner theorem: a fine grid path is a real free path."""
    boxes, sx, sy, gx, gy = case
    s, g = (sx, sy), (gx, gy)
    assume(not any(inside_exact(s, b) or inside_exact(g, b) for b in boxes))
    grid = oracle_grid_m(boxes, s, g)
    try:
        length = path_length_m(s, route(boxes, s, g, 10.0, 2.0))
    except NoRouteError:
        assert grid is None
        return
    assert grid is None or length <= grid + 1e-9
    event("grid path" if grid is not None else "no grid path")


@settings(max_examples=40, deadline=None)
@given(st.integers(4, 16).map(float), st.integers(4, 16).map(float), st.integers(1, 3).map(float),
       st.integers(1, 2).map(float), st.lists(box_st, max_size=3), lattice, lattice)
def test_a_walled_in_goal_has_no_route(cx, cy, r_m, t_m, extra, sx, sy):
    """Four boxes (overlapping at the corners) round the goal: NoRouteError from outside; a
    route again, over the wall, when one wall is low enough for the layer."""
    lo_x, lo_y, hi_x, hi_y = cx - r_m - t_m, cy - r_m - t_m, cx + r_m, cy + r_m
    side = 2 * r_m + 2 * t_m
    ring = [Box(lo_x, lo_y, side, t_m), Box(lo_x, hi_y, side, t_m),
            Box(lo_x, lo_y, t_m, side), Box(hi_x, lo_y, t_m, side)]
    s, g = (sx, sy), (cx, cy)
    boxes = ring + extra
    assume(not (lo_x <= sx <= hi_x + t_m and lo_y <= sy <= hi_y + t_m))  # start outside the ring
    assume(not any(inside_exact(s, b) or inside_exact(g, b) for b in boxes))
    with pytest.raises(NoRouteError):
        route(boxes, s, g, 10.0, 2.0)
    with pytest.raises(NoRouteError):
        route(boxes, g, s, 10.0, 2.0)
    low_east = Box(hi_x, lo_y, t_m, side, top_m=5.0)  # 5 m top, layer 10 m, clearance 2 m: fly over
    opened = [*ring[:3], low_east, *extra]
    best = oracle_visibility_m(blocking_boxes(opened, 10.0, 2.0), s, g)
    if best is None:  # an extra box can wall the goal in on its own
        with pytest.raises(NoRouteError):
            route(opened, s, g, 10.0, 2.0)
        return
    r = route(opened, s, g, 10.0, 2.0)
    assert check_route(opened, s, g, 10.0, 2.0, r) == pytest.approx(best, abs=1e-6)
    event("over the low wall")


@pytest.mark.parametrize("top_m, layer_alt_m, clearance_m, blocks", [
    (None, 1000.0, 2.0, True),  # unknown height: taller than every layer
    (8.0, 10.0, 2.0, False),  # exactly the clearance below the layer: flown over
    (8.001, 10.0, 2.0, True),
    (10.0, 10.0, 0.0, False),
    (3.0, 10.0, 7.5, True),
    (0.0, 2.0, 2.0, False),
])
def test_the_layer_rule(top_m, layer_alt_m, clearance_m, blocks):
    box = Box(4.0, 0.0, 2.0, 10.0, top_m)
    assert blocks_layer(box, layer_alt_m, clearance_m) is blocks
    r = route([box], (0.0, 5.0), (10.0, 5.0), layer_alt_m, clearance_m)
    assert (r == ((10.0, 5.0),)) is not blocks
    if blocks:  # round the nearer end of the wall: via (4, 0) and (6, 0), or (4, 10) and (6, 10)
        assert path_length_m((0.0, 5.0), r) == pytest.approx(2 * math.hypot(4, 5) + 2)


def test_layers_fly_over_what_is_below_them():
    """One map, three layers: the higher the layer, the fewer boxes it goes round."""
    boxes = [Box(4.0, -5.0, 2.0, 20.0, top_m=9.0), Box(10.0, -5.0, 2.0, 20.0, top_m=13.0)]
    router = Router(boxes, clearance_m=2.0)
    s, g = (0.0, 5.0), (16.0, 5.0)
    lengths = [path_length_m(s, router.route(s, g, alt)) for alt in (10.0, 12.0, 16.0)]
    assert lengths[0] > lengths[1] > lengths[2] == 16.0
    assert router.layer(16.0) is router.layer(100.0)  # same (empty) blocking set: one cached router
    assert router.layer(10.0) is not router.layer(12.0)


def test_inside_a_blocking_box_is_a_clear_error_and_a_wall_is_not():
    box = Box(0.0, 0.0, 10.0, 10.0)
    with pytest.raises(InsideBoxError, match="start .* inside an obstacle"):
        route([box], (5.0, 5.0), (20.0, 5.0), 10.0, 2.0)
    with pytest.raises(InsideBoxError, match="goal"):
        route([box], (20.0, 5.0), (5.0, 5.0), 10.0, 2.0)
    with pytest.raises(InsideBoxError):
        route([box], (5.0, 5.0), (5.0, 5.0), 10.0, 2.0)
    assert route([Box(0.0, 0.0, 10.0, 10.0, top_m=1.0)], (5.0, 5.0), (20.0, 5.0), 10.0, 2.0) == ((20.0, 5.0),)
    # on the west wall, going away from the box: free
    assert route([box], (0.0, 5.0), (-3.0, 5.0), 10.0, 2.0) == ((-3.0, 5.0),)
    assert route([box], (30.0, 1.0), (30.0, 1.0), 10.0, 2.0) == ((30.0, 1.0),)  # staying put


def test_smoothing_drops_collinear_corners():
    """Three boxes in a row with flush south walls: the shortest route runs along y = 0 past
    six corners; only the two it turns at remain."""
    boxes = [Box(2.0, 0.0, 2.0, 10.0), Box(4.0, 0.0, 2.0, 10.0), Box(6.0, 0.0, 2.0, 10.0)]
    r = route(boxes, (0.0, 1.0), (10.0, 1.0), 10.0, 2.0)
    assert r == ((2.0, 0.0), (8.0, 0.0), (10.0, 1.0))


def test_batch_routes_equal_single_routes():
    rng = np.random.default_rng(3)
    boxes = [Box(*rng.uniform(0, 15, 2), *rng.uniform(1, 5, 2)) for _ in range(6)]
    lr = LayerRouter(tuple(boxes))
    pts = rng.uniform(-2, 22, (200, 2))
    pts = pts[~np.array([any(inside_exact(tuple(p), b) for b in boxes) for p in pts])]
    s, g = pts[: len(pts) // 2], pts[len(pts) // 2: 2 * (len(pts) // 2)]
    many = lr.routes(s, g)
    assert many == [lr.route(a, b) for a, b in zip(s, g, strict=True)]
    assert any(len(r) > 1 for r in many) and any(len(r) == 1 for r in many)
