"""Moves round boxes, one UAV at a time, and handing a round's nodes round, checked against brute
force: every stage flown as straight synchronised moves, sampled densely, every sample's links
measured between the exact positions (3D range, a segment that crosses a box is no link), and
every leg tested against the boxes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core.geometry import Box, segments_cross_boxes
from swarmctl.core.link_reach import vehicle_asynchrony
from swarmctl.core.rounds import RoundPlan
from swarmctl.core.route import LayerRouter
from swarmctl.core.transition import Point, TransitionPlan, plan_transition
from swarmctl.core.transition_assign import certified_assignment, corners_of
from swarmctl.core.transition_walk import step_orders, walk

from .test_transition import fly

BOX = Box(14.0, 14.0, 4.0, 4.0)  # the bundled demo's, taller than every layer
BASE = (2.5, 2.5, 9.0)
RANGE_M = 19.0
ASY = vehicle_asynchrony(1.0, 5.0, 3.0, 3.0)
ROUTER = LayerRouter((BOX,), margin_m=1.0)
LAYER = {"uav1": 10.0, "uav2": 12.0, "uav3": 14.0, "uav4": 16.0, "uav5": 18.0}


def blocked(p: Point, q: Point) -> bool:
    return bool(segments_cross_boxes(np.array([p[:2]]), np.array([q[:2]]), (BOX,))[0])


def joined(points: dict[str, Point], who: set[str]) -> bool:
    """Brute force: the UAVs in `who` are all reached from the base over links within range in 3D
    that cross no box."""
    reached, frontier = set(), [BASE]
    while frontier:
        p = frontier.pop()
        for u, q in points.items():
            if u not in reached and math.dist(p, q) <= RANGE_M + 1e-9 and not blocked(p, q):
                reached.add(u)
                frontier.append(q)
    return who <= reached


def route_of(u: str, a: Point, b: Point) -> tuple[tuple[float, float], ...]:
    return ROUTER.route(a[:2], b[:2])


def clear(u: str, a: Point, b: Point) -> bool:
    try:
        return len(route_of(u, a, b)) == 1
    except ValueError:
        return False


def transition(start: dict[str, Point], goals: dict[str, Point], master: str, walk_too: bool = True) -> TransitionPlan:
    return plan_transition(start, goals, master, BASE, RANGE_M, 5.0, accel_m_s2=3.0, asynchrony=ASY, boxes=(BOX,),
                           segment_free=clear, routes=corners_of(route_of, start, goals), walk=walk_too)


def legs_clear(plan: TransitionPlan, start: dict[str, Point], goals: dict[str, Point]) -> bool:
    here = dict(start)
    for stage in plan.stages:
        for u in stage.movers:
            to = stage.waypoints_m.get(u, goals[u])
            if blocked(here[u], to):
                return False
            here[u] = to
    return True


def certified_and_holds(plan: TransitionPlan, start: dict[str, Point], goals: dict[str, Point], master: str) -> None:
    assert plan.rule not in ("uncertified", "direct"), plan.rule
    assert legs_clear(plan, start, goals)
    who = set(start) if plan.everyone else {master}
    assert all(joined(p, who) for p in fly(plan, start, goals, steps=40))


# the demo's first round as flown: everyone just off the ground round the base, two of the movers
# round the box (the one on the top layer and the one under it)
START = {u: (2.5 + dx, 2.5 + dy, LAYER[u]) for u, (dx, dy) in
         {"uav1": (0, 0), "uav2": (-1.5, 0), "uav3": (0, -1.5), "uav4": (0, 1.5), "uav5": (1.5, 0)}.items()}
GOALS = {"uav1": (2.5, 7.5, 10.0), "uav2": (7.5, 17.5, 12.0), "uav3": (12.5, 27.5, 14.0),
         "uav4": (27.5, 27.5, 16.0), "uav5": (22.5, 27.5, 18.0)}


def test_a_move_round_the_box_is_flown_leg_by_leg_and_keeps_everyone() -> None:
    corners = corners_of(route_of, START, GOALS)
    assert corners, "the demo's first round routes somebody round the box"
    plan = transition(START, GOALS, "uav1")
    certified_and_holds(plan, START, GOALS, "uav1")
    assert plan.rule == "routed" and plan.everyone and plan.mesh
    # the straight synchronised stage through the box is what the rule would have flown before:
    # its legs cross the box
    assert not legs_clear(TransitionPlan(plan.stages[-1:], "direct"), START, GOALS)
    # every corner is a stop of its UAV, in its order
    for u, cs in corners.items():
        stops = [st.waypoints_m[u] for st in plan.stages if u in st.waypoints_m]
        assert all(any(math.dist(c, s) < 1e-6 for s in stops) for c in cs)


def test_the_step_orders_end_at_the_targets_and_keep_each_mover_on_its_way() -> None:
    corners = corners_of(route_of, START, GOALS)
    for steps in step_orders(START, GOALS, corners):
        assert steps[-1] == GOALS
        for u, goal in GOALS.items():
            way = [START[u], *corners.get(u, ()), goal]
            stops = [s[u] for s in steps if u in s]
            # each stop lies on the mover's polyline, in order along it
            along = []
            for p in stops:
                d, done = None, 0.0
                for a, b in zip(way, way[1:], strict=False):
                    leg = math.dist(a, b)
                    if abs(math.dist(a, p) + math.dist(p, b) - leg) < 1e-6:
                        d = done + math.dist(a, p)
                        break
                    done += leg
                assert d is not None, (u, p)
                along.append(d)
            assert along == sorted(along)


def test_handing_the_nodes_round_certifies_a_chain_swinging_across_the_box() -> None:
    # the chain runs up the west side; the next round's runs along the south and east sides,
    # the master holds its corner: with every relay keeping its hop, some relay must cross the
    # box's radio shadow, and no order of the same moves keeps the master heard
    start = {"uav1": (2.5, 7.5, 10.0), "uav2": (7.5, 17.5, 12.0), "uav3": (12.5, 27.5, 14.0),
             "uav4": (22.5, 27.5, 16.0), "uav5": (27.5, 27.5, 18.0)}
    nodes = {0: (12.5, 7.5), 1: (22.5, 12.5), 2: (22.5, 17.5), 3: (27.5, 22.5), 4: (27.5, 27.5)}

    def goal_of(u: str, n: int) -> Point:
        return nodes[n][0], nodes[n][1], LAYER[u]
    kept = {"uav1": 0, "uav2": 1, "uav3": 2, "uav4": 3, "uav5": 4}
    plan = RoundPlan(1, "uav5", 4, (9, 0, 1, 2, 3, 4), kept, (0, 1, 2, 3), (), tuple(start), 0.0, 0.0, 0.0, "test")
    goals = {u: goal_of(u, n) for u, n in kept.items()}
    assert transition(start, goals, "uav5", walk_too=False).rule == "uncertified"
    handed, moves = certified_assignment(plan, start, goal_of, lambda s, g, w: transition(s, g, "uav5", w))
    assert moves.rule != "uncertified"
    assert handed.assignment["uav5"] == 4 and sorted(handed.assignment.values()) == sorted(kept.values())
    new_goals = {u: goal_of(u, n) for u, n in handed.assignment.items()}
    certified_and_holds(moves, start, new_goals, "uav5")


def test_a_certified_move_needs_no_hand_round() -> None:
    plan = RoundPlan(0, "uav1", 0, (9, 0), {u: i for i, u in enumerate(LAYER)}, (), (), tuple(LAYER), 0, 0, 0, "t")
    spots = {i: (GOALS[u][0], GOALS[u][1]) for i, u in enumerate(LAYER)}

    def goal_of(u: str, n: int) -> Point:
        return spots[n][0], spots[n][1], LAYER[u]
    calls: list[int] = []

    def counted(s: dict[str, Point], g: dict[str, Point], w: bool) -> TransitionPlan:
        calls.append(1)
        return transition(s, g, "uav1", w)
    handed, moves = certified_assignment(plan, START, goal_of, counted)
    assert handed is plan and moves.rule == "routed" and len(calls) == 1


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 30.0), st.floats(0.0, 30.0)), min_size=3, max_size=3),
       st.lists(st.tuples(st.floats(0.0, 30.0), st.floats(0.0, 30.0)), min_size=3, max_size=3))
def test_a_walk_is_certified_stage_by_stage(frm: list[tuple[float, float]], to: list[tuple[float, float]]) -> None:
    """Whatever it is asked, a walk that comes back keeps the master joined at every sample of
    every stage (exact positions, the box in the way), flies one UAV a stage, and ends at the
    targets; legs never cross the box."""
    names = ["uav1", "uav2", "uav3"]
    start = {u: (x, y, LAYER[u]) for u, (x, y) in zip(names, frm, strict=True)}
    goals = {u: (x, y, LAYER[u]) for u, (x, y) in zip(names, to, strict=True)}
    inside = [p for p in [*start.values(), *goals.values()]
              if BOX.x_m < p[0] < BOX.x_max_m and BOX.y_m < p[1] < BOX.y_max_m]
    if inside or not (joined(start, {"uav3"}) and joined(goals, {"uav3"})):
        return
    kw = dict(accel_m_s2=3.0, min_separation_m=0.0, min_speed_m_s=0.5, segment_free=clear, asynchrony=ASY,
              boxes=(BOX,))
    ways = {u: [*((x, y, g[2]) for x, y in route_of(u, start[u], g)[:-1]), g] for u, g in goals.items()}
    plan = walk(start, ways, "uav3", BASE, RANGE_M, 5.0, kw, "3d")
    if plan is None:
        return
    assert plan.rule == "walked" and all(len(st.movers) <= 3 for st in plan.stages)
    assert all(len(st.movers) == 1 for st in plan.stages[:-1])
    assert legs_clear(plan, start, goals)
    assert all(joined(p, {"uav3"}) for p in fly(plan, start, goals, steps=30))
    end = dict(start)
    for stage in plan.stages:
        end.update({u: stage.waypoints_m.get(u, goals[u]) for u in stage.movers})
    assert all(math.dist(end[u], goals[u]) < 1e-6 for u in names)


def test_a_route_turns_its_margin_off_the_corner() -> None:
    straight = LayerRouter((BOX,))
    wide = ROUTER
    a, b = (10.0, 16.0), (22.0, 16.0)
    assert straight.route(a, b)[0] in {(14.0, 14.0), (14.0, 18.0)}
    turn = wide.route(a, b)[0]
    assert turn in {(13.0, 13.0), (13.0, 19.0)}
    # legs still only have to clear the box: the route is free and a little longer
    pts = [a, *wide.route(a, b)]
    legs = list(zip(pts, pts[1:], strict=False))
    assert not any(segments_cross_boxes(np.array([p]), np.array([q]), (BOX,))[0] for p, q in legs)
    assert sum(math.dist(p, q) for p, q in legs) == pytest.approx(2 * math.hypot(3, 3) + 6, abs=1e-6)
