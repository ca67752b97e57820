"""core.idleness against brute force: the idleness of every node sampled on a fine clock."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core.idleness import Idleness

SAMPLES = 4000


def brute(visits: list[tuple[int, ...]], ends: list[float], n: int, periods: list[float], start: int):
    """(mean_s, max_s, ok fraction, mean_rounds, max_rounds) by sampling from round `start` on."""
    t0, t1 = ([0.0] + ends)[start], ends[-1]
    times = np.linspace(t0, t1, SAMPLES + 1)[1:] - 1e-9  # just before each instant (a visit resets)
    idle = np.zeros((n, times.size))
    worst_s = 0.0
    for v in range(n):
        seen = [0.0] + [ends[r] for r, nodes in enumerate(visits) if v in nodes]
        last = np.asarray(seen)[np.searchsorted(seen, times, side="right") - 1]
        idle[v] = times - last
        gaps = np.diff(seen + [t1])
        ends_of_gaps = np.asarray(seen[1:] + [t1])
        worst_s = max(worst_s, float(gaps[ends_of_gaps > t0].max()))
    p = np.asarray(periods)[:, None]
    timed = np.isfinite(p[:, 0])
    ok = float((idle[timed] <= p[timed]).mean()) if timed.any() else None
    worst_r = 0
    for v in range(n):
        seen_r = [0] + [r + 1 for r, nodes in enumerate(visits) if v in nodes] + [len(visits)]
        worst_r = max(worst_r, max(b - a for a, b in zip(seen_r, seen_r[1:], strict=False) if b > start))
    rounds = np.arange(start, len(visits)) + 0.5  # mid-round samples of the round-clock idleness
    idle_r = []
    for v in range(n):
        seen_r = [0] + [r + 1 for r, nodes in enumerate(visits) if v in nodes]
        last = np.asarray(seen_r)[np.searchsorted(seen_r, rounds, side="right") - 1]
        idle_r.append(rounds - last)
    return float(idle.mean()), worst_s, ok, float(np.mean(idle_r)), worst_r


rounds_st = st.integers(2, 25).flatmap(lambda r: st.tuples(
    st.lists(st.frozensets(st.integers(0, 3)), min_size=r, max_size=r),
    st.lists(st.floats(0.5, 5.0), min_size=r, max_size=r)))


@settings(max_examples=60, deadline=None)
@given(rounds_st, st.lists(st.sampled_from([np.inf, 2.0, 7.5, 30.0]), min_size=4, max_size=4),
       st.booleans())
def test_idleness_matches_a_sampled_clock(sched, periods, steady):
    sets, durations = sched
    visits = [tuple(sorted(s)) for s in sets]
    ends = list(np.cumsum(durations))
    idl = Idleness(np.ones(4, dtype=bool), np.asarray(periods))
    for v, t in zip(visits, ends, strict=True):
        idl.visit(v, t)
    s = idl.stats(steady=steady)
    start = s.from_round
    if steady and s.steady:
        seen: set[int] = set()
        firsts = [i for i, v in enumerate(visits, start=1) if seen.update(v) or len(seen) == 4]
        assert start == firsts[0]
    else:
        assert start == 0
    if start >= len(visits):
        return  # covered only at the very end: an empty window
    mean_s, max_s, ok, mean_r, max_r = brute(visits, ends, 4, periods, start)
    assert s.max_s == pytest.approx(max_s, abs=1e-3)
    assert s.max_rounds == max_r
    assert s.mean_s == pytest.approx(mean_s, rel=5e-3, abs=5e-3)
    assert s.mean_rounds == pytest.approx(mean_r, rel=1e-3, abs=1e-3)
    if ok is None:
        assert s.revisit_ok_fraction is None
    else:
        assert s.revisit_ok_fraction == pytest.approx(ok, abs=2e-3)


def test_non_targets_are_not_counted_and_snapshot_round_trips():
    idl = Idleness(np.array([True, False, True]), np.full(3, np.inf))
    idl.visit((0, 1), 2.0)
    idl.visit((2,), 5.0)
    assert idl.current() == (1, 3.0)
    again = Idleness(np.array([True, False, True]), np.full(3, np.inf))
    again.restore(idl.snapshot())
    idl.visit((0,), 9.0)
    again.visit((0,), 9.0)
    assert idl.stats(steady=True) == again.stats(steady=True)
    assert idl.stats(steady=True).revisit_ok_fraction is None


def test_a_planner_checkpoint_keeps_idleness_and_the_leave_counts():
    import json

    from swarmctl.core.graph import LinearCommModel, build_map_graph
    from swarmctl.core.rounds import PlannerConfig, RoundPlanner

    g = build_map_graph((20, 20), 5, (2.5, 2.5), (), LinearCommModel(range_m=7.5))
    cfg = PlannerConfig(mode="patrol", seed=2)
    a = RoundPlanner(g, ("u1", "u2", "u3"), cfg)
    for i in range(12):
        plan = a.plan()
        a.commit(plan, dict(plan.assignment), t_s=3.0 * (i + 1))
    a.apply_event("u2", "leave")
    b = RoundPlanner(g, ("u1", "u2", "u3"), cfg)
    b.restore(json.loads(json.dumps(a.snapshot())))
    assert b.idleness.stats(steady=True) == a.idleness.stats(steady=True)
    assert (b.leaves, b.rejoins) == (a.leaves, a.rejoins) == (1, 0)
    pa, pb = a.plan(), b.plan()  # the staleness levels the next plan reads are the same too
    assert (pa.chain, pa.assignment) == (pb.chain, pb.assignment)
