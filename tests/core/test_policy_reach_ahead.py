"""The `reach-ahead` policy (core/policy_reach_ahead.py): `reach`'s rounds while the pool keeps its
size; after a change, AHEAD_ROUNDS rounds planned on their own (checked against core.tree_plan on
the planner's state) and then the new pool's cover cycle (checked against cover_cycle made at
once); the round loop never waits for a cycle being made, and a slow worker changes no round."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from swarmctl.bench.coverage import FAMILIES, family_mission, load_families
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


def fly(p: RoundPlanner, rounds: int, leave_at: int | None = None,
        before: Callable[[int, RoundPlanner], None] = lambda r, p: None) -> list[RoundPlan]:
    """Plan and commit `rounds` rounds (every UAV reaches its node), u2 leaving at `leave_at`."""
    plans = []
    for r in range(rounds):
        if r == leave_at:
            assert p.apply_event("u2", "leave")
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


def test_a_new_pool_size_is_planned_on_its_own_then_plays_its_cycle():
    """u2 leaves at round 3: rounds 3 .. 3 + AHEAD_ROUNDS - 1 are the round trees of tree_plan,
    and from then on every round is a tree of the 6-UAV cycle, made at once here as the oracle."""
    g, k = graph_of("corner-open", 2)
    uavs = tuple(f"u{i}" for i in range(k))
    p = RoundPlanner(g, uavs, PlannerConfig(policy="reach-ahead", seed=2))
    leave = 3
    own: dict[int, frozenset[int]] = {}

    def note(r: int, p: RoundPlanner) -> None:
        if leave <= r < leave + AHEAD_ROUNDS:
            own[r] = round_tree_of(p)

    plans = fly(p, 14, leave_at=leave, before=note)
    cycle = {tree_nodes(t) for t in cover_cycle(g, Layers.of(g), k - 1, p.counts.targets())}
    got = [frozenset(pl.assignment.values()) - {g.base} for pl in plans]
    for r in range(leave, leave + AHEAD_ROUNDS):
        assert len(plans[r].available) == k - 1
        assert got[r] == own[r], r
    assert [got[r] in cycle for r in range(leave + AHEAD_ROUNDS, 14)] == [True] * (14 - leave - AHEAD_ROUNDS)
    # not trivially met: `reach`, which makes the cycle in the round, flies other rounds meanwhile
    reach = fly(RoundPlanner(g, uavs, PlannerConfig(policy="reach", seed=2)), 14, leave_at=leave)
    assert configs(reach[:leave]) == configs(plans[:leave])
    assert configs(reach[leave:leave + AHEAD_ROUNDS]) != configs(plans[leave:leave + AHEAD_ROUNDS])


def test_the_round_loop_never_waits_for_a_cycle_being_made(monkeypatch):
    """The worker is held (an event nobody sets until the end): the AHEAD_ROUNDS rounds after the
    pool changes are planned at once all the same, and the round after them takes the cycle as
    soon as the worker is let go."""
    g, k = graph_of("corner-open", 0)
    uavs = tuple(f"u{i}" for i in range(k))
    p = RoundPlanner(g, uavs, PlannerConfig(policy="reach-ahead", seed=0))
    fly(p, 2)
    go = threading.Event()
    real = policy_reach_ahead.cover_cycle

    def held(*args: Any) -> Any:
        go.wait(60.0)
        return real(*args)

    monkeypatch.setattr(policy_reach_ahead, "cover_cycle", held)
    try:
        assert p.apply_event("u2", "leave")
        for _ in range(AHEAD_ROUNDS):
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
    """The cycle's round is fixed by the round count, not by when the worker is done."""
    g, k = graph_of("corner-open", 1)
    uavs = tuple(f"u{i}" for i in range(k))

    def run() -> list[Any]:
        p = RoundPlanner(g, uavs, PlannerConfig(policy="reach-ahead", seed=1))
        return configs(fly(p, 12, leave_at=2))

    fast = run()
    real = policy_reach_ahead.cover_cycle

    def slow(*args: Any) -> Any:
        time.sleep(1.5)
        return real(*args)

    monkeypatch.setattr(policy_reach_ahead, "cover_cycle", slow)
    assert run() == fast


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
