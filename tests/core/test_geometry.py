"""Geometry: boxes, segment blocking (slab test), distances, polygons, random boxes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core.geometry import (
    Box,
    blocking_boxes,
    blocks_layer,
    point_box_distance_m,
    points_in_area,
    points_in_boxes,
    points_in_polygon,
    random_boxes,
    segment_box_distance_m,
    segments_cross_box,
    segments_cross_boxes,
)

UNIT = Box(0.0, 0.0, 1.0, 1.0)


def cross(p, q, box=UNIT) -> bool:
    return bool(segments_cross_box(np.array([p]), np.array([q]), box)[0])


def test_box_corner_is_south_west():
    box = Box(10.0, 40.0, 8.0, 6.0)
    assert (box.x_max_m, box.y_max_m) == (18.0, 46.0)
    assert points_in_boxes(np.array([[10.0, 40.0], [18.0, 46.0], [9.9, 40.0]]), [box]).tolist() == [True, True, False]


def test_box_rejects_nonpositive_sides():
    with pytest.raises(ValueError):
        Box(0, 0, 0, 1)


@pytest.mark.parametrize(
    "p, q, blocked",
    [
        ((-1, 0.5), (2, 0.5), True),    # straight through
        ((0.5, 0.5), (0.6, 0.6), True),  # wholly inside
        ((-1, -1), (2, 2), True),       # diagonal through both corners
        ((-1, 1), (1, -1), False),      # passes through corner (0, 0) only
        ((-1, 0), (2, 0), False),       # grazes the south wall
        ((0, -1), (0, 2), False),       # grazes the west wall
        ((-1, 2), (2, -1), True),       # anti-diagonal through the interior
        ((-2, 0.5), (-0.1, 0.5), False),  # stops short
        ((1, 1), (2, 2), False),        # starts at the corner, leaves outward
        ((0.5, 1), (0.5, 3), False),    # starts on the north wall, leaves outward
        ((0.5, 1), (0.5, 0.9), True),   # starts on the wall, enters
        ((0.5, 0.5), (0.5, 0.5), True),  # degenerate segment inside
        ((2, 2), (2, 2), False),        # degenerate segment outside
        ((1, 0.5), (1, 0.5), False),    # degenerate segment on the wall
    ],
)
def test_segment_cross_cases(p, q, blocked):
    assert cross(p, q) is blocked
    assert cross(q, p) is blocked  # direction does not matter


def test_corner_touch_exact_floats():
    # A link between grid nodes passing exactly through a box corner is not blocked.
    box = Box(5.0, 5.0, 5.0, 5.0)
    assert not cross((0.0, 10.0), (10.0, 0.0), box)  # through corner (5, 5)
    assert cross((0.0, 10.1), (10.1, 0.0), box)


def test_segments_cross_boxes_vectorised_matches_scalar():
    rng = np.random.default_rng(3)
    boxes = [Box(1, 1, 2, 3), Box(5, 0, 1, 1), Box(2.5, 5, 4, 1)]
    p = rng.uniform(-1, 8, (500, 2))
    q = rng.uniform(-1, 8, (500, 2))
    got = segments_cross_boxes(p, q, boxes)
    want = np.array([any(cross(a, b, box) for box in boxes) for a, b in zip(p, q, strict=True)])
    assert (got == want).all()
    assert got.any() and not got.all()


@settings(deadline=None, max_examples=200)
@given(
    st.tuples(*[st.floats(-3, 4, allow_nan=False)] * 4),
)
def test_cross_agrees_with_dense_sampling(coords):
    # A sampled interior point implies blocked; blocked implies the distance is 0.
    p, q = np.array(coords[:2]), np.array(coords[2:])
    t = np.linspace(0, 1, 2001)[:, None]
    pts = p + t * (q - p)
    sampled = ((pts > 1e-6) & (pts < 1 - 1e-6)).all(axis=1).any()
    blocked = cross(p, q)
    if sampled:
        assert blocked
    if blocked:
        assert segment_box_distance_m(p[None], q[None], UNIT)[0] == 0.0


def test_point_box_distance():
    d = point_box_distance_m(np.array([[0.5, 0.5], [2, 0.5], [2, 2], [-3, -4]]), UNIT)
    assert np.allclose(d, [0, 1, np.sqrt(2), 5])


@pytest.mark.parametrize(
    "p, q, dist",
    [
        ((-1, 3), (2, 3), 2.0),          # parallel above the box
        ((2, 2), (3, 3), np.sqrt(2)),    # away from the corner
        ((-1, 2), (2, -1), 0.0),         # crosses the interior
        ((-1, 3.5), (3.5, -1), np.sqrt(2) / 4),  # closest to corner (1, 1)
        ((-2, 0.5), (-1, 0.5), 1.0),
    ],
)
def test_segment_box_distance(p, q, dist):
    got = segment_box_distance_m(np.array([p], float), np.array([q], float), UNIT)[0]
    assert got == pytest.approx(dist)


def test_segment_box_distance_matches_sampling():
    rng = np.random.default_rng(0)
    box = Box(1, 2, 3, 1.5)
    p = rng.uniform(-3, 7, (200, 2))
    q = rng.uniform(-3, 7, (200, 2))
    got = segment_box_distance_m(p, q, box)
    t = np.linspace(0, 1, 4001)[None, :, None]
    pts = p[:, None] + t * (q - p)[:, None]
    sampled = point_box_distance_m(pts.reshape(-1, 2), box).reshape(200, -1).min(axis=1)
    assert np.all(got <= sampled + 1e-12)
    assert np.allclose(got, sampled, atol=5e-3)


def test_polygon_square_and_l_shape():
    square = [(0, 0), (10, 0), (10, 10), (0, 10)]
    pts = np.array([[5, 5], [11, 5], [-1, -1], [9.9, 0.1]])
    assert points_in_polygon(pts, square).tolist() == [True, False, False, True]
    ell = [(0, 0), (10, 0), (10, 4), (4, 4), (4, 10), (0, 10)]  # clockwise-agnostic
    pts = np.array([[2, 8], [8, 2], [8, 8], [5, 5]])
    assert points_in_polygon(pts, ell).tolist() == [True, True, False, False]
    assert points_in_polygon(pts, ell[::-1]).tolist() == [True, True, False, False]


def test_area_rectangle_vs_polygon():
    pts = np.array([[1, 1], [69, 69], [71, 5], [35, -1]])
    rect = points_in_area(pts, (70, 70))
    poly = points_in_area(pts, [(0, 0), (70, 0), (70, 70), (0, 70)])
    assert rect.tolist() == poly.tolist() == [True, True, False, False]


def test_random_boxes_seeded_inside_and_clear():
    base = (32.5, 32.5)
    a = random_boxes(70, 70, 6, 5, 15, 0, base)
    b = random_boxes(70, 70, 6, 5, 15, 0, base)
    c = random_boxes(70, 70, 6, 5, 15, 1, base)
    assert a == b and a != c and len(a) == 6
    for seed in range(50):
        for box in random_boxes(70, 70, 12, 5, 15, seed, base):
            assert 5 <= box.width_m <= 15 and 5 <= box.height_m <= 15
            assert box.x_m >= 0 and box.y_m >= 0 and box.x_max_m <= 70 and box.y_max_m <= 70
            assert not points_in_boxes(np.array([base]), [box])[0]


def test_random_boxes_clear_radius_and_impossible():
    for box in random_boxes(70, 70, 10, 5, 15, 2, (35, 35), clear_radius_m=5):
        assert point_box_distance_m(np.array([35.0, 35.0]), box)[0] > 5
    with pytest.raises(ValueError):
        random_boxes(10, 10, 1, 10, 10, 0, (5, 5))  # a 10 m box in a 10 m area always covers it


def test_box_top_is_optional_and_finite():
    assert Box(0, 0, 1, 1).top_m is None and Box(0, 0, 1, 1, 7.5).top_m == 7.5
    with pytest.raises(ValueError, match="finite"):
        Box(0, 0, 1, 1, float("nan"))
    assert Box(0, 0, 1, 1) != Box(0, 0, 1, 1, 3.0)  # a box's height is part of what it is


@given(st.lists(st.one_of(st.none(), st.floats(0, 50)), max_size=8), st.floats(1, 60), st.floats(0, 10))
def test_blocking_boxes_keeps_order_and_applies_the_rule(tops, layer_alt_m, clearance_m):
    boxes = [Box(float(i), 0.0, 1.0, 1.0, t) for i, t in enumerate(tops)]
    kept = blocking_boxes(boxes, layer_alt_m, clearance_m)
    # the rule exactly as documented (its rearrangement alt - top < clearance rounds differently)
    assert list(kept) == [b for b in boxes if b.top_m is None or b.top_m > layer_alt_m - clearance_m]
    assert all(blocks_layer(b, layer_alt_m, clearance_m) == (b in kept) for b in boxes)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 10**6), n_boxes=st.integers(2, 12))
def test_many_boxes_find_the_links_one_box_at_a_time_finds(seed, n_boxes):
    """The x window over the links (XWindow) narrows the search only: blocking and the obstacle
    penalty count come out as testing every link against every box."""
    from swarmctl.core.graph import LinearCommModel

    rng = np.random.default_rng(seed)
    p = rng.uniform(0, 60, (300, 2)).round(1)
    q = p + rng.uniform(-12, 12, (300, 2)).round(1)
    boxes = random_boxes(60, 60, n_boxes, 2, 15, seed)
    want = np.zeros(len(p), dtype=bool)
    for b in boxes:
        want |= segments_cross_box(p, q, b)
    assert np.array_equal(segments_cross_boxes(p, q, boxes), want)
    model = LinearCommModel(range_m=12, penalty_radius_m=3)
    counts = sum((segment_box_distance_m(p, q, b) <= 3).astype(np.int64) for b in boxes)
    assert np.array_equal(model.obstacle_counts(p, q, boxes), counts)
