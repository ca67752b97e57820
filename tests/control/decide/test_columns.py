"""decide.columns: who crosses the column of a UAV climbing or landing over its home."""

from __future__ import annotations

import math

from hypothesis import example, given, settings
from hypothesis import strategies as st

from swarmctl.control.decide.columns import (
    LANDING_WAIT_S,
    Way,
    climb,
    crossing,
    descent,
    landing_step,
)
from swarmctl.core.geometry import point_segment_distance_m

coord = st.floats(-30, 30, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(coord, coord, coord, coord, coord, coord)
def test_segment_gap_is_the_least_distance_over_a_dense_walk_of_the_segment(px, py, ax, ay, bx, by) -> None:
    walk = min(math.hypot(px - (ax + (bx - ax) * k / 2000), py - (ay + (by - ay) * k / 2000)) for k in range(2001))
    gap = float(point_segment_distance_m((px, py), (ax, ay), (bx, by))[0])
    step = math.hypot(bx - ax, by - ay) / 2000
    assert gap <= walk + 1e-9 and walk <= gap + step + 1e-9  # the walk is at most half a step off


@settings(max_examples=200, deadline=None)
@example(0.0, 0.0, 0.0, 15.0, 0.5, 0.0, 0.5)  # passes 0.4997 m from the axis: a crossing the walk missed
@given(st.floats(0, 20), st.floats(0, 20), coord, coord, coord, coord, st.floats(0.5, 3))
def test_a_way_crosses_a_climb_exactly_when_some_point_of_it_comes_nearer_than_the_separation(
        alt, layer, ax, ay, bx, by, sep) -> None:
    col = climb("c", (0.0, 0.0), 0.0, layer)
    way = Way(ax, ay, alt, bx, by)
    near = any(math.hypot(ax + (bx - ax) * k / 400, ay + (by - ay) * k / 400) < sep - 0.2 for k in range(401))
    step = math.hypot(bx - ax, by - ay) / 400  # the walk's points are this far apart at most
    far = all(math.hypot(ax + (bx - ax) * k / 400, ay + (by - ay) * k / 400) >= sep + step for k in range(401))
    in_span = -sep < alt < layer + sep
    hit = crossing(col, {"w": way}, sep) == ["w"]
    if in_span and near:
        assert hit
    if not in_span or far:
        assert not hit


def test_columns_span_what_is_still_to_be_crossed_and_skip_their_own_uav() -> None:
    up = climb("c", (0.0, 0.0), 3.0, 14.0)
    assert (up.low_m, up.high_m) == (3.0, 14.0)
    down = descent("d", (0.0, 0.0), 12.0)
    assert (down.low_m, down.high_m) == (0.0, 12.0)
    over = {"a": Way(-5.0, 0.5, 6.0, 5.0, 0.5), "b": Way(-5.0, 0.5, 16.0, 5.0, 0.5), "c": Way(0, 0, 6.0, 0, 0),
            "e": Way(-5.0, 3.0, 6.0, 5.0, 3.0)}
    assert crossing(up, over, 1.5) == ["a"]  # b above the climb's top + separation, e 3 m aside, c itself
    assert crossing(down, over, 1.5) == ["a", "c"]
    assert crossing(climb("c", (0.0, 0.0), 8.0, 14.0), over, 1.5) == []  # a is below it now


def test_a_leaver_flies_over_its_home_then_holds_for_its_column_but_not_for_ever() -> None:
    home = (0.0, 0.0)
    passing = {"low": Way(-10.0, 0.2, 6.0, 10.0, 0.2)}
    assert landing_step("top", (20.0, 0.0, 14.0), home, passing, 1.5, 1.0, 0.0).action == "over"
    held = landing_step("top", (0.3, 0.0, 14.0), home, passing, 1.5, 1.0, 0.0)
    assert held.action == "hold" and held.blockers == ("low",)
    assert landing_step("top", (0.3, 0.0, 14.0), home, passing, 1.5, 1.0, LANDING_WAIT_S).action == "down"
    away = {"low": Way(-10.0, 5.0, 6.0, 10.0, 5.0)}
    assert landing_step("top", (0.3, 0.0, 14.0), home, away, 1.5, 1.0, 0.0).action == "down"
    assert landing_step("top", (20.0, 0.0, 14.0), home, passing, 0.0, 1.0, 0.0).action == "down"  # not kept
