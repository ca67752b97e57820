"""Polygon obstacles against exact oracles: Fractions for blocking and simplicity, the box
functions for polygons that are boxes, and the map builder and router with a box drawn as a
polygon (they must give the box's graph and routes exactly)."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core.geometry import Box, points_in_boxes, segment_box_distance_m, segments_cross_boxes
from swarmctl.core.graph import LinearCommModel, build_map_graph
from swarmctl.core.polygons import (
    PolygonObstacle,
    point_polygon_distance_m,
    points_in_polygons,
    polygon_problem,
    segment_polygon_distance_m,
    segments_cross_polygons,
    strictly_inside_polygons,
)
from swarmctl.core.route import LayerRouter, Router

Q = Fraction
Pt = tuple[Fraction, Fraction]


def box_polygon(b: Box, top_m: float | None = None) -> PolygonObstacle:
    return PolygonObstacle(((b.x_m, b.y_m), (b.x_max_m, b.y_m), (b.x_max_m, b.y_max_m), (b.x_m, b.y_max_m)), top_m)


# --- exact oracles ---------------------------------------------------------------------------


def _cross(o: Pt, a: Pt, b: Pt) -> Fraction:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _on_segment(p: Pt, a: Pt, b: Pt) -> bool:
    return _cross(a, b, p) == 0 and min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) \
        and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])


def _strictly_inside_exact(pt: Pt, poly: list[Pt]) -> bool:
    edges = list(zip(poly, poly[1:] + poly[:1], strict=True))
    if any(_on_segment(pt, a, b) for a, b in edges):
        return False
    inside = False
    for a, b in edges:
        if (a[1] > pt[1]) != (b[1] > pt[1]):
            x = a[0] + (pt[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            if pt[0] < x:
                inside = not inside
    return inside


def blocked_exact(p: tuple[float, float], q: tuple[float, float], verts: list[tuple[float, float]]) -> bool:
    """Does segment p-q meet the polygon's open interior? Exact: cut the segment where it meets
    the boundary (edge crossings solved in Fractions, collinear overlaps by their ends) and
    test each piece's midpoint exactly."""
    P, R = (Q(p[0]), Q(p[1])), (Q(q[0]), Q(q[1]))
    poly = [(Q(x), Q(y)) for x, y in verts]
    d = (R[0] - P[0], R[1] - P[1])
    ts = {Q(0), Q(1)}
    for a, b in zip(poly, poly[1:] + poly[:1], strict=True):
        f = (b[0] - a[0], b[1] - a[1])
        den = d[0] * f[1] - d[1] * f[0]
        ap = (a[0] - P[0], a[1] - P[1])
        if den != 0:
            t = (ap[0] * f[1] - ap[1] * f[0]) / den
            u = (ap[0] * d[1] - ap[1] * d[0]) / den
            if 0 <= t <= 1 and 0 <= u <= 1:
                ts.add(t)
        elif d != (0, 0) and ap[0] * d[1] - ap[1] * d[0] == 0:  # collinear: the overlap's ends
            dd = d[0] * d[0] + d[1] * d[1]
            for v in (a, b):
                t = ((v[0] - P[0]) * d[0] + (v[1] - P[1]) * d[1]) / dd
                if 0 <= t <= 1:
                    ts.add(t)
    cuts = sorted(ts)
    if d == (0, 0):
        return _strictly_inside_exact(P, poly)
    for t0, t1 in zip(cuts, cuts[1:], strict=False):
        tm = (t0 + t1) / 2
        if _strictly_inside_exact((P[0] + tm * d[0], P[1] + tm * d[1]), poly):
            return True
    return False


def simple_exact(verts: list[tuple[int, int]]) -> bool:
    """Brute force: no two non-neighbouring edges share a point, neighbours only their vertex."""
    pts = [(Q(x), Q(y)) for x, y in verts]
    n = len(pts)
    edges = [(pts[i], pts[(i + 1) % n]) for i in range(n)]
    area2 = sum(a[0] * b[1] - a[1] * b[0] for a, b in edges)
    if area2 == 0 or any(a == b for a, b in edges):
        return False
    for i in range(n):
        for j in range(i + 1, n):
            (a, b), (c, e) = edges[i], edges[j]
            neighbours = j == i + 1 or (i == 0 and j == n - 1)
            shared = [x for x in (a, b) if x in (c, e)]
            common = [x for x in (a, b) if _on_segment(x, c, e)] + [x for x in (c, e) if _on_segment(x, a, b)]
            o = [_cross(a, b, c), _cross(a, b, e), _cross(c, e, a), _cross(c, e, b)]
            proper = o[0] * o[1] < 0 and o[2] * o[3] < 0
            if neighbours:
                if any(x not in shared for x in common):
                    return False
            elif proper or common:
                return False
    return True


# --- strategies ------------------------------------------------------------------------------


@st.composite
def star_polygons(draw: st.DrawFn) -> list[tuple[float, float]]:
    """Simple by construction: vertices at increasing angles round a centre, on a 0.5 m lattice
    (so that vertices, walls and segment ends line up often and every decision is exact)."""
    n = draw(st.integers(3, 9))
    cx, cy = draw(st.integers(-4, 4)), draw(st.integers(-4, 4))
    angles = sorted(draw(st.lists(st.floats(0, 2 * math.pi, exclude_max=True), min_size=n, max_size=n, unique=True)))
    radii = draw(st.lists(st.integers(1, 12), min_size=n, max_size=n))
    verts = []
    for a, r in zip(angles, radii, strict=True):
        v = (cx + round(2 * r * math.cos(a)) / 2, cy + round(2 * r * math.sin(a)) / 2)
        if not verts or v != verts[-1]:
            verts.append(v)
    if len(verts) >= 2 and verts[0] == verts[-1]:
        verts.pop()
    return verts


lattice = st.integers(-24, 24).map(lambda i: i / 2)
points = st.tuples(lattice, lattice)


# --- segments and points ---------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(star_polygons(), st.lists(st.tuples(points, points), min_size=1, max_size=30))
def test_segment_blocking_matches_the_exact_oracle(verts, segs):
    if polygon_problem(verts) is not None:
        return  # rounding to the lattice can make a star polygon degenerate; simplicity is tested below
    poly = PolygonObstacle(tuple(verts))
    p = np.array([s[0] for s in segs], dtype=float)
    q = np.array([s[1] for s in segs], dtype=float)
    got = segments_cross_polygons(p, q, [poly]).tolist()
    assert got == [blocked_exact(a, b, verts) for a, b in segs]


@settings(max_examples=200, deadline=None)
@given(lattice, lattice, st.integers(1, 16).map(lambda i: i / 2), st.integers(1, 16).map(lambda i: i / 2),
       st.lists(st.tuples(points, points), min_size=1, max_size=40))
def test_a_box_drawn_as_a_polygon_blocks_touches_and_is_as_far_as_the_box(x, y, w, h, segs):
    box = Box(x, y, w, h)
    poly = box_polygon(box)
    p = np.array([s[0] for s in segs], dtype=float)
    q = np.array([s[1] for s in segs], dtype=float)
    assert segments_cross_polygons(p, q, [poly]).tolist() == segments_cross_boxes(p, q, [box]).tolist()
    assert points_in_polygons(p, [poly]).tolist() == points_in_boxes(p, [box]).tolist()
    np.testing.assert_allclose(segment_polygon_distance_m(p, q, poly), segment_box_distance_m(p, q, box), atol=1e-9)


@settings(max_examples=150, deadline=None)
@given(star_polygons(), st.lists(st.tuples(points, points), min_size=1, max_size=10))
def test_segment_distance_is_the_least_distance_of_points_on_it(verts, segs):
    if polygon_problem(verts) is not None:
        return
    poly = PolygonObstacle(tuple(verts))
    p = np.array([s[0] for s in segs], dtype=float)
    q = np.array([s[1] for s in segs], dtype=float)
    got = segment_polygon_distance_m(p, q, poly)
    t = np.linspace(0, 1, 801)
    for k in range(len(segs)):
        samples = p[k] + t[:, None] * (q[k] - p[k])
        sampled = point_polygon_distance_m(samples, poly).min()
        step = float(np.hypot(*(q[k] - p[k]))) / 800
        assert sampled - step / 2 - 1e-9 <= got[k] <= sampled + 1e-9  # sampling can only overshoot
        if blocked_exact(tuple(p[k]), tuple(q[k]), verts):
            assert got[k] == 0.0


def test_strict_inside_leaves_the_boundary_out():
    tri = PolygonObstacle(((0, 0), (4, 0), (0, 4)))
    pts = np.array([[1, 1], [2, 2], [0, 2], [0, 0], [3, 3], [2, 0.5]])
    assert strictly_inside_polygons(pts, [tri]).tolist() == [True, False, False, False, False, True]
    assert points_in_polygons(pts, [tri]).tolist() == [True, True, True, True, False, True]


# --- simplicity ------------------------------------------------------------------------------


@settings(max_examples=400, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4)), min_size=3, max_size=7))
def test_simplicity_matches_the_brute_force_check(verts):
    assert (polygon_problem(verts) is None) == simple_exact(verts)


@pytest.mark.parametrize("verts, words", [
    ([(0, 0), (2, 2), (2, 0), (0, 2)], "edges 1 and 3 cross"),  # a bow tie
    ([(0, 0), (1, 1), (2, 2)], "folds back"),
    ([(0, 0), (4, 0), (2, 0), (2, 3)], "folds back"),
    ([(0, 0), (4, 0), (4, 0), (0, 3)], "coincide"),
])
def test_polygon_problems_say_what_is_wrong(verts, words):
    why = polygon_problem(verts)
    assert why is not None and words in why


# --- the map builder and the router ----------------------------------------------------------


@pytest.mark.parametrize("reference", ["segment", "midpoint"])
def test_a_box_as_a_polygon_builds_the_same_map(reference):
    comm = LinearCommModel(range_m=12, obstacle_penalty=2, penalty_radius_m=3, penalty_reference=reference)
    boxes = (Box(14, 14, 4, 4), Box(30, 5, 7.5, 12), Box(5, 30, 3, 3))
    g_box = build_map_graph((40, 40), 5, (2.5, 2.5), boxes, comm)
    g_poly = build_map_graph((40, 40), 5, (2.5, 2.5), boxes[:1], comm, [box_polygon(b) for b in boxes[1:]])
    np.testing.assert_array_equal(g_box.xy_m, g_poly.xy_m)
    np.testing.assert_array_equal(g_box.indptr, g_poly.indptr)
    np.testing.assert_array_equal(g_box.indices, g_poly.indices)
    np.testing.assert_allclose(g_box.c_comm, g_poly.c_comm, rtol=0, atol=1e-12)
    assert g_poly.polygons and g_box.base == g_poly.base


def test_a_triangle_removes_its_nodes_and_links_and_costs_nearby_links():
    tri = PolygonObstacle(((10, 10), (20, 10), (15, 19)))
    comm = LinearCommModel(range_m=12, obstacle_penalty=2, penalty_radius_m=3)
    g = build_map_graph((30, 30), 5, (2.5, 2.5), (), comm, [tri])
    free = build_map_graph((30, 30), 5, (2.5, 2.5), (), comm)
    inside = points_in_polygons(free.xy_m, [tri])
    assert inside.sum() == 2 and len(g.xy_m) == len(free.xy_m) - 2  # (12.5, 12.5) and (17.5, 12.5)
    assert not segments_cross_polygons(g.xy_m[g.tails], g.xy_m[g.indices], [tri]).any()
    d_m = np.hypot(*(g.xy_m[g.indices] - g.xy_m[g.tails]).T)
    near = segment_polygon_distance_m(g.xy_m[g.tails], g.xy_m[g.indices], tri) <= 3
    np.testing.assert_allclose(g.c_comm, 10 * d_m / 12 + 2 * near, atol=1e-12)
    assert near.any() and (~near).any()


def test_routes_round_a_box_drawn_as_a_polygon_are_the_box_routes():
    box = Box(10, 10, 10, 5)
    a, b = LayerRouter((box,)), LayerRouter((), polygons=(box_polygon(box),))
    for s, g in [((5, 12), (25, 13)), ((15, 5), (15, 20)), ((9, 9), (21, 16)), ((0, 0), (30, 30))]:
        np.testing.assert_allclose(a.route(s, g), b.route(s, g), atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(star_polygons(), points, points)
def test_routes_round_a_polygon_are_free_and_no_longer_than_round_its_bounding_box(verts, s, g):
    if polygon_problem(verts) is not None:
        return
    poly = PolygonObstacle(tuple(verts))
    ends = np.array([s, g], dtype=float)
    if strictly_inside_polygons(ends, [poly]).any():
        return
    r = LayerRouter((), polygons=(poly,)).route(s, g)
    pts = np.array([s, *r])
    assert not segments_cross_polygons(pts[:-1], pts[1:], [poly]).any()
    np.testing.assert_allclose(r[-1], g)
    x0, y0, x1, y1 = poly.bounds_m
    bb = Box(x0, y0, x1 - x0, y1 - y0)
    if not points_in_boxes(ends, [bb]).any():  # the bounding box's detour is a free route too
        around = LayerRouter((bb,)).route(s, g)
        length = sum(math.dist(u, v) for u, v in zip([s, *r], r, strict=False))
        longer = sum(math.dist(u, v) for u, v in zip([s, *around], around, strict=False))
        assert length <= longer + 1e-9


def test_a_low_polygon_blocks_only_the_low_layers():
    poly = PolygonObstacle(((10, -5), (20, -5), (15, 5)), top_m=8)
    router = Router((), clearance_m=2, polygons=[poly])
    assert len(router.route((0, 0), (30, 0), layer_alt_m=9)) > 1  # 8 > 9 - 2: round it
    assert router.route((0, 0), (30, 0), layer_alt_m=12) == ((30.0, 0.0),)  # over it
