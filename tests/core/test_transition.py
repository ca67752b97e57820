"""The transition rule: hop order, synchronised speeds, staging. Fake positions and times only;
the certificates are checked against a brute-force oracle that samples the straight,
synchronised moves densely."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core.assign import assign_nodes
from swarmctl.core.graph import LinearCommModel, build_map_graph
from swarmctl.core.rounds import RoundPlanner
from swarmctl.core.transition import (
    Point,
    Stage,
    TransitionPlan,
    chain_link_margin_m,
    chain_ordered,
    connected,
    hop_holders,
    keep_hop_order,
    links_certified,
    plan_transition,
    separation_kept,
    stage_speeds_m_s,
)

BASE: Point = (0.0, 0.0, 0.0)
R = 10.0


def oracle_connected(points: dict[str, Point], master: str, range_m: float = R) -> bool:
    """Plain flood fill from the base over every pair, independent of the module's graph code."""
    reached, frontier = set(), [BASE]
    while frontier:
        p = frontier.pop()
        for u, q in points.items():
            if u not in reached and math.dist(p, q) <= range_m + 1e-9:
                reached.add(u)
                frontier.append(q)
    return master in reached


def fly(plan: TransitionPlan, start: dict[str, Point], targets: dict[str, Point], steps: int = 60):
    """Every sampled configuration of the plan: each stage a straight synchronised move of its
    movers to their waypoint of the stage, else to their target."""
    here = dict(start)
    for stage in plan.stages:
        frm = dict(here)
        to = {u: stage.waypoints_m.get(u, targets[u]) for u in stage.movers}
        for k in range(steps + 1):
            s = k / steps
            yield {u: tuple(a + s * (to[u][i] - a) for i, a in enumerate(frm[u])) if u in to else frm[u]
                   for u in frm}
        here.update(to)


def arrival(plan: TransitionPlan, start: dict[str, Point], targets: dict[str, Point]) -> dict[str, Point]:
    here = dict(start)
    for stage in plan.stages:
        here.update({u: stage.waypoints_m.get(u, targets[u]) for u in stage.movers})
    return here


def test_swapped_relays_break_the_chain_and_hop_order_keeps_it() -> None:
    # old chain base - a - b - m along a line; the new one ends 4 m further out. The least-travel
    # assignment may swap a and b (a to the far relay): flown at once, the chain breaks midway.
    start = {"a": (8.0, 0, 0), "b": (16.0, 0, 0), "m": (24.0, 0, 0)}
    swapped = {"a": (19.0, 0, 0), "b": (10.0, 0, 0), "m": (28.0, 0, 0)}
    kept = {"a": (10.0, 0, 0), "b": (19.0, 0, 0), "m": (28.0, 0, 0)}
    assert connected(start, BASE, "m", R) and connected(swapped, BASE, "m", R)
    assert not links_certified(start, swapped, BASE, "m", R)
    one_stage = TransitionPlan((Stage(("a", "b", "m"), {}, 0.0),), "direct")
    assert not all(oracle_connected(p, "m") for p in fly(one_stage, start, swapped))
    assert links_certified(start, kept, BASE, "m", R)
    assert all(oracle_connected(p, "m") for p in fly(one_stage, start, kept))


def test_hop_holders_and_keep_hop_order() -> None:
    chain = (0, 5, 6, 7)
    assignment = {"m": 7, "x": 6, "y": 5, "z": 9}
    old = hop_holders(chain, assignment, ["m", "x", "y", "z"], "m")
    assert old == ["y", "x", "m"]
    # the chain grows by one hop: hops 1 and 2 stay with y and x; the new hop 3 is free
    assert keep_hop_order(old, (0, 15, 16, 17, 18), "m", ["m", "x", "y", "z"]) == {"y": 15, "x": 16}
    # a handover to x: x leads the chain now and cannot hold hop 2
    assert keep_hop_order(old, (0, 15, 16, 17), "x", ["m", "x", "y", "z"]) == {"y": 15}
    # y has left the pool
    assert keep_hop_order(old, (0, 15, 16), "m", ["m", "x", "z"]) == {}


def test_assign_with_nothing_fixed_is_the_plain_hungarian_and_fixed_pairs_are_kept() -> None:
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 50, size=(30, 2))
    for _ in range(50):
        picks = rng.choice(30, size=9, replace=False)
        uavs = {f"u{i}": int(n) for i, n in enumerate(picks[:5])}
        nodes = [int(n) for n in picks[5:]]
        plain = assign_nodes(xy, uavs, "u0", 0, nodes)
        assert assign_nodes(xy, uavs, "u0", 0, nodes, {}) == plain
        got = assign_nodes(xy, uavs, "u0", 0, nodes, {"u3": nodes[1]})
        assert got["u3"] == nodes[1] and got["u0"] == 0
        assert sorted(n for u, n in got.items() if u != "u0") == sorted(nodes)


def test_chain_ordered_changes_only_the_assignment_and_keeps_hops() -> None:
    line = build_map_graph((40, 5), 5, (2.5, 2.5), (), LinearCommModel(range_m=6))
    p = RoundPlanner(line, ("a", "b", "c"))
    prev = p.plan()
    p.commit(prev, dict(prev.assignment))
    nxt = p.plan()
    new = chain_ordered(nxt, prev, p.last_nodes, line.xy_m)
    assert new.chain == nxt.chain and new.master == nxt.master
    assert sorted(new.assignment.values()) == sorted(nxt.assignment.values())
    old = hop_holders(prev.chain, prev.assignment, prev.available, prev.master)
    kept = hop_holders(new.chain, new.assignment, new.available, new.master)
    for i in range(min(len(old), len(kept)) - 1):
        if old[i] != new.master:
            assert kept[i] == old[i]
    assert chain_ordered(nxt, None, p.last_nodes, line.xy_m) is nxt


def test_speeds_make_every_mover_arrive_together() -> None:
    start = {"a": (0.0, 0, 10), "b": (0.0, 5, 12), "c": (1.0, 1, 14)}
    end = {"a": (20.0, 0, 10), "b": (5.0, 5, 12), "c": (1.0, 1, 14)}
    speeds, t_s = stage_speeds_m_s(start, end, ["a", "b", "c"], cruise_m_s=5.0)
    assert t_s == pytest.approx(4.0) and speeds["a"] == 5.0 and speeds["b"] == pytest.approx(1.25)
    assert speeds["c"] == 0.5  # floored: it does not move
    speeds, t_s = stage_speeds_m_s(start, end, ["a", "b"], cruise_m_s=5.0, accel_m_s2=3.0)
    for u in ("a", "b"):
        d, v = math.dist(start[u], end[u]), speeds[u]
        assert d / v + v / 3.0 == pytest.approx(t_s)  # speeding up and braking included


def test_a_growing_chain_is_staged_and_stays_connected() -> None:
    # old chain: base - a - m; the master moves one hop further out and the spare s (behind the
    # base) must become the new middle relay; flown at once, s comes too late and a-m breaks.
    start = {"a": (8.0, 0, 0), "m": (16.0, 0, 0), "s": (-5.0, 0, 0)}
    targets = {"a": (8.0, 0, 0), "m": (24.0, 0, 0), "s": (16.0, 0, 0)}
    plan = plan_transition(start, targets, "m", BASE, R, cruise_m_s=5.0)
    # everyone is heard at both ends, but no stage or two keep everyone joined (s would drop out
    # on its way): the chain to the master is kept instead, in two stages
    assert plan.rule == "staged" and not plan.everyone
    assert all(oracle_connected(p, "m") for p in fly(plan, start, targets))
    # flown at once it breaks (the oracle sees it)
    direct = plan_transition(start, targets, "m", BASE, 1e9, cruise_m_s=5.0)
    assert direct.rule == "direct"
    assert not all(oracle_connected(p, "m") for p in fly(direct, start, targets))


def test_a_disconnected_end_is_flown_directly() -> None:
    start = {"a": (5.0, 0, 0), "m": (12.0, 0, 0)}
    targets = {"a": (5.0, 0, 0), "m": (40.0, 0, 0)}
    assert plan_transition(start, targets, "m", BASE, R, 5.0).rule == "direct"


def test_separation_is_kept_when_two_paths_cross() -> None:
    # two UAVs on one layer swap places: flown at once they meet in the middle
    start = {"a": (0.0, 5, 10), "b": (6.0, 5, 10)}
    targets = {"a": (6.0, 5, 10), "b": (0.0, 5, 10)}
    assert not separation_kept(start, targets, 1.5)
    plan = plan_transition(start, targets, "a", (3.0, 5, 0), 100.0, 5.0, min_separation_m=1.5)
    assert plan.rule in ("staged", "sequential", "uncertified")
    if plan.rule != "uncertified":
        for p in fly(plan, start, targets):
            assert math.dist(p["a"], p["b"]) >= 1.5 - 1e-9


def test_link_margin() -> None:
    assert chain_link_margin_m([(3.0, 4.0, 0.0), (3.0, 10.0, 0.0)], BASE, 12.0) == pytest.approx(6.0)


coord = st.floats(-15, 15, allow_nan=False).map(lambda v: round(v, 1))
point = st.tuples(coord, coord, st.sampled_from([0.0, 2.0, 4.0]))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(point, point), min_size=2, max_size=5), st.integers(0, 4), st.booleans())
def test_certified_plans_keep_the_chain_in_every_sample(moves, m, sep) -> None:  # type: ignore[no-untyped-def]
    """Property: whatever the rule chooses, if the start and the end are connected and the rule
    calls its plan certified, the base reaches the master in every densely sampled instant; the
    plan's stages take every UAV to its target exactly once."""
    names = [f"u{i}" for i in range(len(moves))]
    start = {u: a for u, (a, _) in zip(names, moves, strict=True)}
    targets = {u: b for u, (_, b) in zip(names, moves, strict=True)}
    master = names[m % len(names)]
    plan = plan_transition(start, targets, master, BASE, R, 5.0, min_separation_m=1.5 if sep else 0.0)
    flown = list(itertools.chain.from_iterable(s.movers for s in plan.stages))
    assert set(flown) == set(names) and arrival(plan, start, targets) == targets
    if plan.rule not in ("retracted", "walked"):  # only these stop anyone short of its target
        assert sorted(flown) == sorted(names) and not any(s.waypoints_m for s in plan.stages)
    both = oracle_connected(start, master) and oracle_connected(targets, master)
    if both and plan.rule != "uncertified":
        assert plan.links == "3d"
        assert all(oracle_connected(p, master) for p in fly(plan, start, targets))

    def flat(points: dict[str, Point]) -> dict[str, Point]:
        return {u: (x, y, 0.0) for u, (x, y, _) in points.items()}

    in_plane = oracle_connected(flat(start), master) and oracle_connected(flat(targets), master)
    if not both and in_plane and plan.rule != "uncertified":
        # the layer-blind chain (horizontal distances) is the one kept when the 3D one cannot be
        assert plan.links == "horizontal"
        assert all(oracle_connected(flat(p), master) for p in fly(plan, start, targets))
    if both and plan.rule == "uncertified":
        # the oracle agrees that no single synchronised move is safe
        unsafe_links = not links_certified(start, targets, BASE, master, R)
        assert unsafe_links or (sep and not separation_kept(start, targets, 1.5))
