"""The retracted move, the array certificate and big swarms of the transition rule, checked
against brute force: the straight synchronised moves sampled densely, every sample's links
flood-filled from the base and every pair's distance measured."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core.transition import (
    Point,
    Stage,
    TransitionPlan,
    connected,
    links_certified,
    plan_transition,
    retracted,
    stops_extra_m,
)
from swarmctl.core.transition_check import Ends

from .test_transition import arrival, fly

R = 10.0


def reach(points: dict[str, Point], base: Point, master: str, range_m: float, planar: bool = False) -> bool:
    def d(p: Point, q: Point) -> float:
        return math.dist(p[:2], q[:2]) if planar else math.dist(p, q)

    reached, frontier = set(), [base]
    while frontier:
        p = frontier.pop()
        for u, q in points.items():
            if u not in reached and d(p, q) <= range_m + 1e-9:
                reached.add(u)
                frontier.append(q)
    return master in reached


def min_pair_m(points: dict[str, Point]) -> float:
    vals = list(points.values())
    return min((math.dist(a, b) for i, a in enumerate(vals) for b in vals[i + 1:]), default=math.inf)


def chain_swarm(draw: st.DrawFn, n: int, layers: list[float], spread_m: float) -> dict[str, Point]:
    """A base -> ... walk of relays each within range of the one before (horizontally), plus
    spares scattered near the walk: connected in the plane, often in 3D too."""
    pts: dict[str, Point] = {}
    x = y = 0.0
    for i in range(n):
        ang = draw(st.floats(0, 2 * math.pi))
        step = draw(st.floats(0.3, spread_m))
        x, y = round(x + step * math.cos(ang), 2), round(y + step * math.sin(ang), 2)
        pts[f"u{i}"] = (x, y, layers[i % len(layers)])
    return pts


@st.composite
def configurations(draw: st.DrawFn) -> tuple[dict[str, Point], Point, bool]:
    n = draw(st.integers(2, 7))
    layers = draw(st.sampled_from([[0.0], [2.0, 4.0, 6.0], [10.0, 12.0, 14.0, 16.0, 18.0]]))
    antenna = draw(st.sampled_from([0.0, 2.0]))
    return chain_swarm(draw, n, layers, 8.0), (0.0, 0.0, antenna), draw(st.booleans())


@settings(max_examples=200, deadline=None)
@given(configurations(), st.floats(0.05, 0.95))
def test_a_retract_shortens_every_link_and_is_certified(conf, factor) -> None:  # type: ignore[no-untyped-def]
    """The claim behind the retracted move, in 3D (base antenna above the ground, UAVs on their
    layers) and in the plane: scaling every horizontal offset from the base by the same factor
    along synchronised straight lines never lengthens a UAV-UAV or UAV-base distance, so a
    connected configuration stays connected all the way (brute force) and the stage check
    certifies the retract."""
    points, base, planar = conf
    names = list(points)
    a = np.array([points[u] for u in names])
    b = retracted(a, np.ones(len(names), dtype=bool), base, factor)
    end = {u: (float(p[0]), float(p[1]), float(p[2])) for u, p in zip(names, b, strict=True)}
    for master in names:
        if not reach(points, base, master, R, planar):
            continue
        if not planar:
            assert links_certified(points, end, base, master, R)
        plan = TransitionPlan((Stage(tuple(names), {}, 0.0),), "direct")
        before = {u: math.dist(points[u], base) for u in names}
        for sample in fly(plan, points, end, steps=40):
            assert reach(sample, base, master, R, planar)
            for u in names:  # distances to the base only shrink
                now = math.dist(sample[u], base)
                assert now <= before[u] + 1e-9
                before[u] = now


@st.composite
def transitions(draw: st.DrawFn) -> tuple[dict[str, Point], dict[str, Point], str, Point, float]:
    n = draw(st.integers(2, 7))
    layers = draw(st.sampled_from([[0.0], [2.0, 4.0, 6.0], [4.0, 6.0, 8.0, 10.0]]))
    base = (0.0, 0.0, draw(st.sampled_from([0.0, 2.0])))
    start = chain_swarm(draw, n, layers, 9.5)
    # the same UAVs elsewhere: a new walk, its order shuffled (the worst case of a hop swap)
    walk = list(chain_swarm(draw, n, layers, 9.5).values())
    perm = draw(st.permutations(range(n)))
    end = {u: (walk[perm[i]][0], walk[perm[i]][1], start[u][2]) for i, u in enumerate(start)}
    return start, end, draw(st.sampled_from(list(start))), base, draw(st.sampled_from([0.0, 1.5]))


@settings(max_examples=300, deadline=None)
@given(transitions())
def test_every_certified_plan_holds_in_every_sample_retracted_ones_included(case) -> None:  # type: ignore[no-untyped-def]
    """Property: a plan the rule calls certified (any rule but uncertified) keeps the base
    joined to the master in its link model, and every pair at least min_separation_m apart when
    the start and the end are, at every sampled instant; everyone ends at its target."""
    start, end, master, base, sep = case
    plan = plan_transition(start, end, master, base, R, 5.0, min_separation_m=sep)
    assert arrival(plan, start, end) == end
    if plan.rule in ("uncertified",) or plan.links == "none":
        return
    planar = plan.links == "horizontal"
    keep_sep = sep > 0 and min(min_pair_m(start), min_pair_m(end)) >= sep
    for sample in fly(plan, start, end, steps=50):
        assert reach(sample, base, master, R, planar)
        if keep_sep:
            assert min_pair_m(sample) >= sep - 1e-9
    if plan.rule == "retracted" and not plan.everyone:
        # it is only tried when no stage, two stages nor groups one after the other are certified
        # (for the master; a plan that keeps everyone joined asks more of a stage)
        assert not links_certified(start, end, base, master, R) or sep > 0
    if plan.everyone:
        for sample in fly(plan, start, end, steps=50):
            assert all(reach(sample, base, u, R, planar) for u in sample)


def test_a_move_no_stage_certifies_is_retracted_and_holds() -> None:
    # found by random search: the rule before the retract flew this one uncertified
    start = {"u0": (-10.3, -2.2, 0.0), "u1": (13.3, 6.6, 2.0), "u2": (8.5, -0.1, 4.0)}
    end = {"u0": (-3.2, 4.1, 0.0), "u1": (-3.5, 10.4, 2.0), "u2": (1.3, 14.8, 4.0)}
    base = (0.0, 0.0, 0.0)
    assert connected(start, base, "u2", R) and connected(end, base, "u2", R)
    assert not links_certified(start, end, base, "u2", R)
    plan = plan_transition(start, end, "u2", base, R, 5.0)
    assert plan.rule == "retracted" and plan.links == "3d"
    assert plan.stages[0].waypoints_m and not plan.stages[-1].waypoints_m
    assert all(reach(p, base, "u2", R) for p in fly(plan, start, end))
    # the way in and out is flown: the simulator adds it to the round's metres (dense walk oracle)
    walk = list(fly(plan, start, end, steps=400))
    flown_m = sum(math.dist(a[u][:2], b[u][:2]) for a, b in zip(walk, walk[1:], strict=False) for u in start)
    straight_m = sum(math.dist(start[u][:2], end[u][:2]) for u in start)
    assert stops_extra_m(plan, start, end) == pytest.approx(flown_m - straight_m, abs=1e-6)
    assert stops_extra_m(plan, start, end) > 1.0
    direct = plan_transition(start, start, "u2", base, R, 5.0)
    assert stops_extra_m(direct, start, start) == 0.0
    # a leg that is not clear (a box, the fence) rules the retract out
    blocked = plan_transition(start, end, "u2", base, R, 5.0, segment_free=lambda u, p, q: False)
    assert blocked.rule == "uncertified"


masks = st.lists(st.sampled_from([0, 1, 2]), min_size=2, max_size=7)


@settings(max_examples=300, deadline=None)
@given(transitions(), masks, st.booleans())
def test_the_array_certificate_against_brute_force(case, roles, planar) -> None:  # type: ignore[no-untyped-def]
    """Ends.stage_ok for any stage between mixtures (0: stands at a, 1: moves a -> b, 2: stands
    at b): a certified stage is connected in every sample, and the separation it reports is the
    sampled minimum (to the sampling's resolution)."""
    start, end, master, base, _ = case
    names = list(start)
    roles = (roles * len(names))[:len(names)]
    a, b = np.array([start[u] for u in names]), np.array([end[u] for u in names])
    e = Ends(a, b, np.array(base), R, planar, 0.5)
    done = np.array([r == 2 for r in roles])
    moving = np.array([r == 1 for r in roles])
    frm = {u: start[u] if r != 2 else end[u] for u, r in zip(names, roles, strict=True)}
    steps = 200
    samples = [{u: tuple(frm[u][i] + k / steps * (end[u][i] - frm[u][i]) for i in range(3)) if moving[j] else frm[u]
                for j, u in enumerate(names)} for k in range(steps + 1)]
    # the batch form (the subset search's) agrees with the single one
    assert bool(e.stages_ok(done[None, :], moving[None, :], names.index(master))[0]) == \
        e.stage_ok(done, moving, names.index(master))
    if e.stage_links_ok(done, moving, names.index(master)):
        assert all(reach(s, base, master, R, planar) for s in samples)
    sampled = min(min_pair_m(s) for s in samples)
    got = e.stage_separation_m(done, moving)
    assert got <= sampled + 1e-9
    assert got >= sampled - 30.0 / steps  # the closest instant lies between two samples


@st.composite
def big_swarms(draw: st.DrawFn) -> tuple[dict[str, Point], dict[str, Point], str]:
    n = draw(st.integers(12, 30))
    layers = [2.0 + 0.5 * k for k in range(n)]
    start = chain_swarm(draw, n, layers, 9.0)
    walk = list(chain_swarm(draw, n, layers, 9.0).values())
    perm = draw(st.permutations(range(n)))
    end = {u: (walk[perm[i]][0], walk[perm[i]][1], start[u][2]) for i, u in enumerate(start)}
    return start, end, draw(st.sampled_from(list(start)))


@settings(max_examples=40, deadline=None)
@given(big_swarms())
def test_big_swarms_grouped_stages_hold_in_every_sample(case) -> None:  # type: ignore[no-untyped-def]
    """Past MAX_SUBSET_MOVERS the rule groups movers: still certified, at most one stage per
    mover (and each UAV's last stage takes it to its target)."""
    start, end, master = case
    plan = plan_transition(start, end, master, (0.0, 0.0, 0.0), R, 5.0, min_separation_m=0.4)
    assert arrival(plan, start, end) == end
    if plan.rule == "uncertified" or plan.links == "none":
        return
    if plan.rule != "retracted":
        assert len(plan.stages) <= len(start) + 1
    planar = plan.links == "horizontal"
    for sample in fly(plan, start, end, steps=30):
        assert reach(sample, (0.0, 0.0, 0.0), master, R, planar)
        assert min_pair_m(sample) >= 0.4 - 1e-9 or min(min_pair_m(start), min_pair_m(end)) < 0.4
