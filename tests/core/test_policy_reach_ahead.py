"""The `reach-ahead` policy (core/policy_reach_ahead.py): `reach`'s rounds, bit for bit, while the
pool keeps its size or changes it once that size's cycle is due; a pool size before its cycle is
due planned on its own (checked against core.tree_plan on the planner's state) and then from
the due round the cycle (checked against cover_cycle made at once); the round loop never waits
for a cycle being made, and a slow worker changes no round."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from swarmctl.bench.coverage import FAMILIES, family_mission, load_families
from swarmctl.control.cycle_jobs import ThreadJobs
from swarmctl.core import policy_reach_ahead
from swarmctl.core.cover_cycle import cover_cycle, tree_nodes
from swarmctl.core.graph import MapGraph
from swarmctl.core.policy_reach_ahead import AHEAD_ROUNDS, ReachAheadPolicy
from swarmctl.core.rounds import PlannerConfig, RoundPlan, RoundPlanner
from swarmctl.core.tree_plan import Layers, plan_tree, ring_value
from swarmctl.mission import parse_mission
from swarmctl.sim import simulate
from swarmctl.world import build_world

FAMS = {f["name"]: f for f in load_families(FAMILIES)}


def graph_of(family: str, seed: int) -> tuple[MapGraph, int]:
    m = family_mission(FAMS[family], seed)
    return build_world(m, 0).graph, len(m.uavs)


def fly(p: RoundPlanner, rounds: int, leave_at: int | None = None, leaving: tuple[str, ...] = ("u1",),
        before: Callable[[int, RoundPlanner], None] = lambda r, p: None,
        rejoin_at: int | None = None) -> list[RoundPlan]:
    """Plan and commit `rounds` rounds (every UAV reaches its node), `leaving` leaving at
    `leave_at` and rejoining at `rejoin_at`."""
    plans = []
    for r in range(rounds):
        for u in leaving if r == leave_at else ():
            assert p.apply_event(u, "leave")
        for u in leaving if r == rejoin_at else ():
            assert p.apply_event(u, "rejoin")
        before(r, p)
        plan = p.plan()
        plans.append(plan)
        p.commit(plan, dict(plan.assignment), t_s=10.0 * (r + 1))
    return plans


def configs(plans: list[RoundPlan]) -> list[tuple[tuple[int, ...], tuple[int, ...], dict[str, int]]]:
    return [(pl.chain, pl.spares, pl.assignment) for pl in plans]


def round_tree_of(p: RoundPlanner) -> frozenset[int]:
    """The round planned on its own from the planner's state (visits mode), as core.tree_plan
    plans it: the ring pressure of the least-visited targets the pool reaches."""
    g = p.graph
    k = len(p.pool())
    counts = p.counts.total
    reach = p.counts.targets() & (g.hop_from_base <= k)
    wanted = reach & (counts == counts[reach].min())
    t = plan_tree(g, Layers.of(g), ring_value(g.hop_from_base, wanted, k), np.asarray(counts, dtype=np.int64), k,
                  p.last_nodes[p.master])
    assert t is not None
    return tree_nodes(t)


@pytest.mark.parametrize(("family", "seed", "mode"), [("corner-open", 0, "visits"), ("corner-corridor", 1, "patrol")])
def test_with_a_steady_pool_the_rounds_are_reachs(family, seed, mode):
    g, k = graph_of(family, seed)
    uavs = tuple(f"u{i}" for i in range(k))
    a = RoundPlanner(g, uavs, PlannerConfig(policy="reach", mode=mode, seed=seed))
    b = RoundPlanner(g, uavs, PlannerConfig(policy="reach-ahead", mode=mode, seed=seed))
    assert isinstance(b.policy, ReachAheadPolicy)
    assert configs(fly(a, 40)) == configs(fly(b, 40))


@pytest.mark.parametrize("leaving", [("u1",), ("u1", "u3")])
def test_a_pool_that_changes_size_once_its_cycle_is_due_flies_reachs_rounds(leaving):
    """The cycles were made ahead: no round is planned on its own, at the leave or the rejoin (on
    this map a round planned on its own is no round of `reach`'s: the test below)."""
    g, k = graph_of("edge-open", 0)
    uavs = tuple(f"u{i}" for i in range(k))
    leave = len(leaving) * AHEAD_ROUNDS
    a = fly(RoundPlanner(g, uavs, PlannerConfig(policy="reach", seed=0)), leave + 8, leave, leaving,
            rejoin_at=leave + 4)
    b = fly(RoundPlanner(g, uavs, PlannerConfig(policy="reach-ahead", seed=0)), leave + 8, leave, leaving,
            rejoin_at=leave + 4)
    assert [len(pl.available) for pl in b] == [k] * leave + [k - len(leaving)] * 4 + [k] * 4
    assert configs(a) == configs(b)


def test_a_pool_size_before_its_cycle_is_due_is_planned_on_its_own_then_plays_it():
    """u1 leaves at round 1: rounds 1 .. AHEAD_ROUNDS - 1 are the round trees of tree_plan, and
    from round AHEAD_ROUNDS on every round is a tree of the smaller pool's cycle, made at once
    here as the oracle."""
    g, k = graph_of("edge-open", 2)
    uavs = tuple(f"u{i}" for i in range(k))
    p = RoundPlanner(g, uavs, PlannerConfig(policy="reach-ahead", seed=2))
    own: dict[int, frozenset[int]] = {}

    def note(r: int, p: RoundPlanner) -> None:
        if 1 <= r < AHEAD_ROUNDS:
            own[r] = round_tree_of(p)

    plans = fly(p, 12, leave_at=1, before=note)
    cycle = {tree_nodes(t) for t in cover_cycle(g, Layers.of(g), k - 1, p.counts.targets())}
    got = [frozenset(pl.assignment.values()) - {g.base} for pl in plans]
    assert [len(pl.available) for pl in plans] == [k] + [k - 1] * 11
    for r in range(1, AHEAD_ROUNDS):
        assert got[r] == own[r], r
    assert [got[r] in cycle for r in range(AHEAD_ROUNDS, 12)] == [True] * (12 - AHEAD_ROUNDS)
    # not trivially met: `reach`, which makes the cycle in the round, flies other rounds meanwhile
    reach = fly(RoundPlanner(g, uavs, PlannerConfig(policy="reach", seed=2)), 12, leave_at=1)
    assert configs(reach[:1]) == configs(plans[:1])
    assert configs(reach[1:AHEAD_ROUNDS]) != configs(plans[1:AHEAD_ROUNDS])


def test_the_round_loop_never_waits_for_a_cycle_being_made(monkeypatch):
    """The worker is held on the smaller pools' cycles (an event nobody sets until the end): the
    rounds of a smaller pool before its cycle is due are planned at once all the same, and the
    due round takes the cycle as soon as the worker is let go."""
    g, k = graph_of("corner-open", 0)
    uavs = tuple(f"u{i}" for i in range(k))
    go = threading.Event()
    real = policy_reach_ahead.cover_cycle

    def held(g: MapGraph, layers: Layers, size: int, targets: np.ndarray) -> Any:
        if size < k:
            go.wait(60.0)
        return real(g, layers, size, targets)

    monkeypatch.setattr(policy_reach_ahead, "cover_cycle", held)
    try:
        p = RoundPlanner(g, uavs, PlannerConfig(policy="reach-ahead", seed=0), jobs=ThreadJobs())
        fly(p, 1)
        assert p.apply_event("u1", "leave")
        for _ in range(1, AHEAD_ROUNDS):
            t0 = time.monotonic()
            plan = p.plan()
            assert time.monotonic() - t0 < 5.0 and not go.is_set()
            p.commit(plan, dict(plan.assignment))
    finally:
        go.set()
    plan = p.plan()
    cycle = {tree_nodes(t) for t in real(g, Layers.of(g), k - 1, p.counts.targets())}
    assert frozenset(plan.assignment.values()) - {g.base} in cycle


def test_a_slow_worker_changes_no_round(monkeypatch):
    """A cycle's round is fixed by the round count, not by when or where it is made: the
    planner's own jobs (made at the round that plays them), a worker thread, a slow one."""
    g, k = graph_of("edge-open", 1)
    uavs = tuple(f"u{i}" for i in range(k))

    def run(jobs: ThreadJobs | None) -> list[Any]:
        p = RoundPlanner(g, uavs, PlannerConfig(policy="reach-ahead", seed=1), jobs=jobs)
        return configs(fly(p, 14, leave_at=2, leaving=("u1", "u3"), rejoin_at=9))

    fast = run(None)
    assert run(ThreadJobs()) == fast
    real = policy_reach_ahead.cover_cycle

    def slow(*args: Any) -> Any:
        time.sleep(0.5)
        return real(*args)

    monkeypatch.setattr(policy_reach_ahead, "cover_cycle", slow)
    assert run(ThreadJobs()) == fast


def test_a_mission_naming_it_simulates_with_it():
    m = family_mission(FAMS["corner-corridor"], 0)
    data = m.model_dump(mode="json")
    data["planner"]["policy"] = "reach-ahead"
    mission = parse_mission(json.dumps(data), "reach-ahead mission")
    w = build_world(mission, 0)
    assert w.planner.policy == "reach-ahead"
    assert isinstance(RoundPlanner(w.graph, mission.uav_ids, w.planner).policy, ReachAheadPolicy)
    r = simulate(w)
    assert r.covered
