"""transition_fold: the folded move, checked against a brute-force oracle that samples every stage
(synchronised straight legs, as the certificate models them) and asks, at each instant, whether
every UAV is joined to the base by radios within range whose segments cross no box, whether two
UAVs come closer than the separation, and whether a leg flies through a box."""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core.geometry import Box, segments_cross_boxes
from swarmctl.core.transition import plan_transition
from swarmctl.core.transition_check import Asynchrony
from swarmctl.core.transition_fold import fold, link_tree
from swarmctl.core.transition_stage import Point, TransitionPlan

BASE: Point = (0.0, 0.0, 2.0)
RANGE_M = 10.0
# a wall north of the base, taller than any radio: the chain east of it must come round to the west
WALL = (Box(-3.0, 5.0, 6.0, 25.0),)
START = {"u1": (6.0, 3.0, 5.0), "u2": (8.0, 11.0, 6.0), "u3": (8.0, 19.0, 7.0)}
WEST = {"u1": (-6.0, 3.0, 5.0), "u2": (-8.0, 11.0, 6.0), "u3": (-8.0, 19.0, 7.0)}


def joined_all(points: dict[str, Point], boxes: tuple[Box, ...], range_m: float) -> bool:
    names = list(points)
    radios = [BASE, *(points[u] for u in names)]

    def linked(i: int, j: int) -> bool:
        p, q = radios[i], radios[j]
        return math.dist(p, q) <= range_m and not (boxes and segments_cross_boxes(p[:2], q[:2], boxes)[0])
    seen, todo = {0}, [0]
    while todo:
        i = todo.pop()
        for j in range(len(radios)):
            if j not in seen and linked(i, j):
                seen.add(j)
                todo.append(j)
    return len(seen) == len(radios)


def flown(start: dict[str, Point], targets: dict[str, Point], plan: TransitionPlan, boxes: tuple[Box, ...],
          range_m: float, min_sep_m: float, samples: int = 41) -> tuple[bool, float, bool]:
    """(everyone joined at every sampled instant, closest pair seen, some leg crossed a box)."""
    here = dict(start)
    always, closest, through = True, math.inf, False
    for stage in plan.stages:
        to = {u: stage.waypoints_m.get(u, targets[u]) for u in stage.movers}
        for u in stage.movers:
            through |= bool(boxes and segments_cross_boxes(here[u][:2], to[u][:2], boxes)[0])
        for s in np.linspace(0.0, 1.0, samples):
            at = dict(here) | {u: tuple(float(a + s * (b - a)) for a, b in zip(here[u], to[u], strict=True))
                               for u in stage.movers}
            always &= joined_all(at, boxes, range_m)  # type: ignore[arg-type]
            closest = min([closest, *(math.dist(p, q) for p, q in itertools.combinations(at.values(), 2))])
        here |= to
    assert all(math.dist(here[u], targets[u]) < 1e-9 for u in targets), "the plan must end at the targets"
    return always, closest, through


def test_a_chain_swung_round_a_wall_is_folded_onto_the_base_and_unfolded_keeping_everyone() -> None:
    plan = fold(START, WEST, "u3", BASE, RANGE_M, 5.0, min_separation_m=0.9, boxes=WALL)
    assert plan is not None and plan.rule == "folded" and plan.everyone and plan.mesh
    # three levels in, three out: the stacks stand over the base between the two trees
    assert len(plan.stages) == 6, plan.stages
    over_base = plan.stages[2]
    assert set(over_base.movers) == set(START)
    assert all(math.dist(p[:2], BASE[:2]) < 1e-9 for p in over_base.waypoints_m.values())
    always, closest, through = flown(START, WEST, plan, WALL, RANGE_M, 0.9)
    assert always and closest >= 0.9 - 1e-9 and not through


def test_the_straight_move_would_break_the_chain_the_fold_keeps() -> None:
    """The oracle can fail: one synchronised stage straight across loses the far UAVs behind the
    wall (and flies through it)."""
    direct = plan_transition(START, WEST, "u3", BASE, RANGE_M, 5.0, boxes=WALL, walk=False)
    always, _, through = flown(START, WEST, direct, WALL, RANGE_M, 0.0)
    assert direct.rule == "uncertified" and not always and through


def test_a_uav_holding_still_or_cut_off_at_an_end_gets_no_fold() -> None:
    assert fold(START, {u: WEST[u] for u in ("u1", "u2")}, "u3", BASE, RANGE_M, 5.0, boxes=WALL) is None
    far = dict(WEST) | {"u3": (-8.0, 40.0, 7.0)}  # out of everyone's range at the end
    assert fold(START, far, "u3", BASE, RANGE_M, 5.0, boxes=WALL) is None


def test_stacked_layers_closer_than_the_separation_get_no_fold() -> None:
    """Over the base only the layers keep the UAVs apart: 1 m layers cannot keep 1.5 m."""
    assert fold(START, WEST, "u3", BASE, RANGE_M, 5.0, min_separation_m=1.5, boxes=WALL) is None


def test_a_leg_the_flight_may_not_fly_makes_the_fold_fail() -> None:
    def no_base(uav: str, a: Point, b: Point) -> bool:
        return math.dist(b[:2], BASE[:2]) > 1.0  # nobody may stand over the base
    assert fold(START, WEST, "u3", BASE, RANGE_M, 5.0, boxes=WALL, segment_free=no_base) is None


def test_with_the_vehicles_asynchrony_the_stages_keep_its_slack_or_there_is_no_fold() -> None:
    asy = Asynchrony(arrive_m=0.5, tracking_m=0.3, skew_s=0.05, cruise_m_s=5.0, accel_m_s2=3.0)
    plan = fold(START, WEST, "u3", BASE, RANGE_M, 5.0, accel_m_s2=3.0, min_separation_m=0.9, asynchrony=asy,
                boxes=WALL)
    assert plan is not None
    always, _, _ = flown(START, WEST, plan, WALL, RANGE_M - 2 * 0.8, 0.9)  # every link with both ends' slack
    assert always


def test_the_tree_takes_the_fewest_hops_and_the_nearest_parent() -> None:
    pts = np.array([[1.0, 0, 0], [2.0, 0, 0], [1.5, 1, 0]])
    adj = np.array([[0, 1, 1], [1, 0, 1], [1, 1, 0]], dtype=bool)
    assert link_tree(pts, adj, np.array([True, True, False])) == [-1, -1, 0]  # 2 is as near to 0 as 1: lower id
    assert link_tree(pts, adj & False, np.array([True, False, False])) is None


@st.composite
def joined(draw: st.DrawFn) -> dict[str, Point]:
    """Four UAVs on layers 1 m apart, each within range of the base or of an earlier one (a
    random tree: horizontal offsets under 8.5 m, height gaps under 5 m)."""
    out: dict[str, Point] = {}
    for i in range(4):
        anchor = draw(st.sampled_from([BASE, *out.values()]))
        dx, dy = draw(st.floats(-6, 6)), draw(st.floats(-6, 6))
        out[f"u{i}"] = (anchor[0] + dx, anchor[1] + dy, 4.0 + i)
    return out


@settings(max_examples=60, deadline=None)
@given(joined(), joined())
def test_in_open_air_a_fold_exists_between_any_two_joined_ends_and_keeps_everyone(
        start: dict[str, Point], end: dict[str, Point]) -> None:
    assert joined_all(start, (), RANGE_M) and joined_all(end, (), RANGE_M)
    plan = fold(start, end, "u3", BASE, RANGE_M, 5.0, min_separation_m=0.9)
    assert plan is not None  # tree links shrink or ride along, the layers keep the stacks apart
    always, closest, _ = flown(start, end, plan, (), RANGE_M, 0.9)
    assert always and closest >= 0.9 - 1e-9
