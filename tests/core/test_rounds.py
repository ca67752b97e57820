"""The round planner on small hand-built maps: every plan is checked against the round rules."""

from __future__ import annotations

import json
from collections import Counter
from itertools import pairwise

import numpy as np
import pytest

from swarmctl.core.graph import LinearCommModel, build_map_graph
from swarmctl.core.rounds import SHORT_RUN, PlannerConfig, RoundPlanner, TargetSpec

UAVS = ("a", "b", "c", "d", "e")
# 6 x 6 grid, 5 m apart, range 7.5 m (8-neighbourhood), base at the south-west corner
GRID = build_map_graph((30, 30), 5, (2.5, 2.5), (), LinearCommModel(range_m=7.5))
# 8 nodes in a line, range 6 m: hop = node index
LINE = build_map_graph((40, 5), 5, (2.5, 2.5), (), LinearCommModel(range_m=6))


def records(events):  # type: ignore[no-untyped-def]
    return [e.record() for e in events]


def check_plan(planner: RoundPlanner, plan) -> None:
    """The rules every plan must keep, checked from the plan and the map alone."""
    g = planner.graph
    pool = set(plan.available)
    assert plan.master in pool
    assert plan.chain[0] == g.base
    assert plan.chain[-1] == plan.master_node
    assert all(g.has_edge(a, b) for a, b in pairwise(plan.chain))
    assert 1 <= len(plan.chain) - 1 <= len(pool)
    assert g.hop_from_base[plan.master_node] <= len(pool)
    assert plan.master_node != g.base
    assert plan.relays == plan.chain[1:-1]
    # the pool UAVs and the round's nodes (relays, spares, master node) are matched one to one
    assert plan.assignment[plan.master] == plan.master_node
    flown = {u: n for u, n in plan.assignment.items() if u in pool}
    assert set(flown) == pool
    assert Counter(flown.values()) == Counter(list(plan.relays) + list(plan.spares) + [plan.master_node])
    non_base = [n for n in flown.values() if n != g.base]
    assert len(non_base) == len(set(non_base))  # two UAVs share a node only at the base
    # UAVs outside the pool fly only if they are busy holders
    for u in set(plan.assignment) - pool:
        assert u in planner.busy and plan.assignment[u] == planner.busy[u].node
    # total cost: c_comm + beta * count before the round, over the chain's edges
    counts = planner.counts.cost_counts()
    want = sum(g.edge_cost(a, b) + planner.config.beta * counts[b] for a, b in pairwise(plan.chain))
    assert plan.total_cost == pytest.approx(want)
    assert plan.comm_cost == pytest.approx(sum(g.edge_cost(a, b) for a, b in pairwise(plan.chain)))


def step(planner: RoundPlanner, reached=None):
    """Plan, check, and commit a round in which everyone arrives (or only `reached`)."""
    before = planner.counts.total.copy()
    plan = planner.plan()
    check_plan(planner, plan)
    got = dict(plan.assignment) if reached is None else reached(plan)
    out = planner.commit(plan, got)
    want = {n for n in got.values() if n != planner.graph.base}
    diff = planner.counts.total - before
    assert set(np.flatnonzero(diff).tolist()) == want
    assert diff.max(initial=0) <= 1 and diff.min(initial=0) >= 0
    assert planner.counts.total[planner.graph.base] == 0
    assert out.visits == tuple(sorted(want))
    return plan, out


def kinds(plan, out=None):
    return [e.record()["kind"] for e in plan.events] + ([e.record()["kind"] for e in out.events] if out else [])


@pytest.mark.parametrize("policy", ["chapter", "lookahead"])
@pytest.mark.parametrize("solver", ["dual-ascent", "exact"])
@pytest.mark.parametrize("beta", [0.0, 1.0])
def test_plans_keep_the_rules_until_coverage(policy, solver, beta):
    p = RoundPlanner(GRID, UAVS, PlannerConfig(beta=beta, policy=policy, solver=solver, seed=3))
    for _ in range(200):
        step(p)
        if p.covered():
            break
    if policy == "lookahead":
        assert p.covered()  # 35 targets, 5 UAVs: the lookahead policy covers this grid fast
        assert p.round <= 15


def test_only_reached_nodes_count():
    p = RoundPlanner(GRID, UAVS, PlannerConfig(policy="lookahead"))
    # only the master gets there this round
    plan, out = step(p, reached=lambda plan: {plan.master: plan.master_node})
    assert out.visits == (plan.master_node,)


def test_busy_uav_becomes_master_holds_and_counts_its_node():
    p = RoundPlanner(GRID, UAVS, PlannerConfig(policy="lookahead", seed=1))
    for _ in range(3):
        step(p)
    node = p.last_nodes["c"]
    assert p.apply_event("c", "busy", rounds=3)
    for i in range(3):
        before = p.counts.total[node]
        plan, out = step(p)
        assert plan.master == "c" and plan.master_node == node
        assert p.counts.total[node] == before + 1
        if i == 0:
            assert {"kind": "busy", "uav": "c", "applied": True, "node": node, "rounds": 3} in records(plan.events)
    assert p.states["c"].value == "active"
    assert any(e.record()["kind"] == "free" and e.record()["uav"] == "c" for e in p._pending)
    plan, _ = step(p)
    assert "c" in plan.available


def test_two_busy_uavs_follow_the_fifo_queue():
    p = RoundPlanner(GRID, UAVS, PlannerConfig(policy="chapter", seed=2))
    for _ in range(4):
        step(p)
    # two UAVs out on the map (the chapter's spares wait at the base)
    first, second = [u for u in UAVS if p.last_nodes[u] != GRID.base][:2]
    n1 = p.last_nodes[first]
    p.apply_event(first, "busy")  # until freed
    plan, _ = step(p)
    n2 = p.last_nodes[second]  # it flew this round; it holds wherever it is when it turns busy
    assert n2 != GRID.base
    p.apply_event(second, "busy")
    for _ in range(3):
        plan, _ = step(p)
        assert plan.master == first and plan.master_node == n1  # first in, master
        assert plan.assignment[second] == n2 and second not in plan.available  # holds outside the pool
        assert len(plan.available) == 4
    p.apply_event(first, "free")
    plan, _ = step(p)
    assert plan.master == second and plan.master_node == n2  # next in the queue
    assert first in plan.available


def test_missing_master_is_replaced_by_the_nearest_pool_uav():
    p = RoundPlanner(GRID, UAVS, PlannerConfig(policy="chapter", seed=0))
    for _ in range(5):
        step(p)
    old = p.master
    ref = GRID.xy_m[p.last_master_node]
    p.apply_event(old, "missing")
    pool = [u for u in UAVS if u != old]
    d = [np.linalg.norm(GRID.xy_m[p.last_nodes[u]] - ref) for u in pool]
    expected = pool[int(np.argmin(d))]
    plan, _ = step(p)
    assert plan.master == expected
    assert old not in plan.assignment and old not in plan.available
    assert {"kind": "master_changed", "from": old, "to": expected, "reason": "missing"} in records(plan.events)


def test_missing_relay_shrinks_the_pool_and_rejoin_grows_it():
    p = RoundPlanner(LINE, UAVS, PlannerConfig(policy="chapter", seed=0))
    for _ in range(3):
        step(p)
    relay = next(u for u in UAVS if u != p.master)
    p.apply_event(relay, "missing")
    for _ in range(6):
        plan, _ = step(p)
        assert len(plan.available) == 4 and relay not in plan.assignment
        assert len(plan.chain) - 1 <= 4 and LINE.hop_from_base[plan.master_node] <= 4
    assert p.apply_event(relay, "rejoin")
    plan, _ = step(p)
    assert len(plan.available) == 5 and relay in plan.assignment


def test_planned_leave_and_events_that_do_not_apply():
    p = RoundPlanner(GRID, UAVS, PlannerConfig(policy="lookahead"))
    step(p)
    assert p.apply_event("e", "leave")
    assert not p.apply_event("e", "free")  # not busy: ignored and reported, not an error
    plan, _ = step(p)
    assert "e" not in plan.available and "e" not in plan.assignment
    assert {"uav": "e", "kind": "free", "applied": False} in records(plan.events)
    assert p.apply_event("e", "rejoin")
    plan, _ = step(p)
    assert "e" in plan.available
    with pytest.raises(KeyError):
        p.apply_event("zz", "busy")
    with pytest.raises(ValueError):
        p.apply_event("a", "explode")


def test_target_found_makes_the_finder_busy_and_master():
    target = int(GRID.nearest_node(22.5, 22.5))
    p = RoundPlanner(GRID, UAVS, PlannerConfig(policy="lookahead", seed=0, targets=(TargetSpec(target, 2),)))
    for _ in range(40):
        plan, out = step(p)
        if "target_found" in kinds(plan, out):
            break
    else:
        pytest.fail("the target node was never reached")
    found = next(e.record() for e in out.events if e.record()["kind"] == "target_found")
    finder = found["uav"]
    assert found["node"] == target and plan.assignment[finder] == target
    for _ in range(2):
        plan, out = step(p)
        assert plan.master == finder and plan.master_node == target
    assert p.states[finder].value == "active"
    # a target starts its task once
    for _ in range(5):
        plan, out = step(p)
        assert "target_found" not in kinds(plan, out)


def test_operator_target_and_unreachable_operator_target():
    p = RoundPlanner(LINE, ("a", "b", "c"), PlannerConfig(policy="chapter"))
    step(p)
    p.set_master_target(3)
    plan, _ = step(p)
    assert plan.master_node == 3 and {"kind": "operator_target", "node": 3} in records(plan.events)
    p.set_master_target(5)  # 5 hops out, 3 UAVs
    plan, _ = step(p)
    assert plan.master_node != 5 and {"kind": "operator_target_unreachable", "node": 5} in records(plan.events)
    with pytest.raises(ValueError):
        p.set_master_target(LINE.base)


def test_everyone_missing_plans_an_empty_round():
    p = RoundPlanner(GRID, ("a", "b"), PlannerConfig(policy="chapter"))
    step(p)
    p.apply_event("a", "missing")
    p.apply_event("b", "missing")
    plan = p.plan()
    assert plan.master is None and plan.chain == () and plan.assignment == {}
    assert "no_uav_available" in kinds(plan)
    p.commit(plan, {})


@pytest.mark.parametrize("normalise, window", [(True, None), (False, 3), (True, 4)])
def test_normalise_and_window_cost_terms_reach_the_chain(normalise, window):
    # check_plan recomputes total_cost from the counts the planner's cost term reads; here we
    # also recompute those counts from the plans' visits, independently of VisitCounts
    p = RoundPlanner(GRID, UAVS, PlannerConfig(beta=2.0, policy="chapter", seed=5, normalise=normalise,
                                               window_rounds=window))
    history: list[tuple[int, ...]] = []
    for _ in range(25):
        plan = p.plan()
        check_plan(p, plan)
        recent = history[-window:] if window else history
        c = np.zeros(GRID.n_nodes)
        for v in recent:
            c[list(v)] += 1
        if normalise:
            c = np.maximum(c - c[p.counts.targets()].min(), 0)
            c[GRID.base] = 0
        want = sum(GRID.edge_cost(a, b) + 2.0 * c[b] for a, b in pairwise(plan.chain))
        assert plan.total_cost == pytest.approx(want)
        out = p.commit(plan, dict(plan.assignment))
        history.append(out.visits)


def run_plans(planner: RoundPlanner, n: int, events=None) -> list:
    plans = []
    for _ in range(n):
        for uav, kind, rounds in (events or {}).get(planner.round, []):
            planner.apply_event(uav, kind, rounds)
        plan = planner.plan()
        planner.commit(plan, dict(plan.assignment))
        plans.append(plan)
    return plans


EVENTS = {3: [("b", "busy", 4)], 5: [("d", "missing", None)], 9: [("d", "rejoin", None)]}


@pytest.mark.parametrize("policy", ["chapter", "lookahead"])
def test_deterministic_for_a_seed(policy):
    mk = lambda seed: RoundPlanner(GRID, UAVS, PlannerConfig(policy=policy, seed=seed))  # noqa: E731
    assert run_plans(mk(7), 20, EVENTS) == run_plans(mk(7), 20, EVENTS)


def test_chapter_seeds_draw_different_ties():
    mk = lambda seed: RoundPlanner(GRID, UAVS, PlannerConfig(policy="chapter", seed=seed))  # noqa: E731
    runs = {tuple(p.master_node for p in run_plans(mk(s), 10)) for s in range(4)}
    assert len(runs) > 1


@pytest.mark.parametrize("policy", ["chapter", "lookahead"])
@pytest.mark.parametrize("window", [None, 3])
def test_snapshot_json_restore_continues_exactly(policy, window):
    target = int(GRID.nearest_node(17.5, 22.5))
    cfg = PlannerConfig(policy=policy, seed=11, window_rounds=window, targets=(TargetSpec(target, 3),))
    events = {2: [("c", "busy", None)], 4: [("e", "leave", None)], 7: [("c", "free", None)],
              8: [("a", "missing", None)], 12: [("e", "rejoin", None)], 14: [("a", "rejoin", None)]}
    straight = RoundPlanner(GRID, UAVS, cfg)
    plans = run_plans(straight, 30, events)
    first = RoundPlanner(GRID, UAVS, cfg)
    run_plans(first, 10, events)
    first.apply_event("d", "busy", 2)  # leave an applied event pending across the checkpoint
    snap = json.loads(json.dumps(first.snapshot()))
    straight2 = RoundPlanner(GRID, UAVS, cfg)
    run_plans(straight2, 10, events)
    straight2.apply_event("d", "busy", 2)
    resumed = RoundPlanner(GRID, UAVS, cfg)
    resumed.restore(snap)
    assert run_plans(resumed, 20, events) == run_plans(straight2, 20, events)
    assert plans[:10] == run_plans(RoundPlanner(GRID, UAVS, cfg), 10, events)


def test_restore_rejects_another_mission():
    p = RoundPlanner(GRID, UAVS)
    snap = p.snapshot()
    with pytest.raises(ValueError):
        RoundPlanner(GRID, ("a", "b")).restore(snap)
    with pytest.raises(ValueError):
        RoundPlanner(LINE, UAVS).restore(snap)


def test_short_steps_move_the_master_one_node_and_hold_the_spares():
    """The flight's fallback rounds: the master goes to a neighbour of its node (the smallest
    moves first), the chain is a valid one to it, the spares stay where they are, and nothing in
    the planner changes until one of them is committed."""
    planner = RoundPlanner(GRID, UAVS, PlannerConfig(policy="lookahead", seed=3))
    for _ in range(4):
        step(planner)
    plan = planner.plan()
    before = json.dumps(planner.snapshot(), sort_keys=True)
    steps = list(planner.short_steps(plan))
    assert json.dumps(planner.snapshot(), sort_keys=True) == before
    # never onto a node another UAV stands on (it holds there): two UAVs share only the base
    others = {n for u, n in planner.last_nodes.items() if u != plan.master}
    assert all(s.master_node not in others for s in planner.short_steps(plan, limit=100))
    g = planner.graph
    here = planner.last_nodes[plan.master]
    assert 1 <= len(steps) <= 4
    for s in steps:
        check_plan(planner, s)
        assert s.master == plan.master and s.round == plan.round
        assert s.master_node in set(g.neighbors(here).tolist()) and s.master_node != plan.master_node
        on_chain = set(s.chain)
        for u, n in s.assignment.items():
            if u != s.master and n not in on_chain:
                assert n == planner.last_nodes[u]  # a spare holds
        assert records(s.events)[-1] == {"kind": "short_step", "uav": plan.master, "planned_node": plan.master_node,
                                         "node": s.master_node}
    xy = g.xy_m

    def travel(s):  # type: ignore[no-untyped-def]
        return sum(float(np.linalg.norm(xy[n] - xy[planner.last_nodes[u]])) for u, n in s.assignment.items())
    goal = xy[plan.master_node]

    def key(s):  # type: ignore[no-untyped-def]  # nearer the policy's node first, then the smallest move
        return (not np.linalg.norm(xy[s.master_node] - goal) < np.linalg.norm(xy[here] - goal), travel(s))
    assert [key(s) for s in steps] == sorted(key(s) for s in steps)
    # brute force over every neighbour: none left out ranks before the last one yielded
    every = list(planner.short_steps(plan, limit=100))
    assert {s.master_node for s in steps} <= {s.master_node for s in every}
    assert all(key(s) >= key(steps[-1]) for s in every if s.master_node not in {t.master_node for t in steps})
    chosen = steps[-1]
    planner.commit(chosen, dict(chosen.assignment))
    assert planner.last_master_node == chosen.master_node


def test_short_steps_stop_after_short_run_in_a_row_and_a_policy_round_resets_them():
    """A policy that asks for the same far node round after round would have the master step
    beside it forever: after SHORT_RUN short steps in a row the planner offers none, and the
    count survives a checkpoint."""
    planner = RoundPlanner(GRID, UAVS, PlannerConfig(policy="lookahead", seed=3))
    step(planner)
    for i in range(SHORT_RUN):
        plan = planner.plan()
        steps = list(planner.short_steps(plan))
        assert steps, i
        planner.commit(steps[0], dict(steps[0].assignment))
    plan = planner.plan()
    assert list(planner.short_steps(plan)) == []
    back = RoundPlanner(GRID, UAVS, PlannerConfig(policy="lookahead", seed=3))
    back.restore(json.loads(json.dumps(planner.snapshot())))
    assert list(back.short_steps(plan)) == []
    planner.commit(plan, dict(plan.assignment))  # the policy's own round
    assert list(planner.short_steps(planner.plan()))


def test_no_short_step_for_a_busy_master():
    planner = RoundPlanner(GRID, UAVS, PlannerConfig(policy="lookahead"))
    step(planner)
    planner.apply_event("b", "busy", rounds=3)
    plan = planner.plan()
    assert plan.master == "b"
    assert list(planner.short_steps(plan)) == []


def test_a_short_step_may_keep_the_chain_flown_and_move_the_masters_hop_alone():
    planner = RoundPlanner(GRID, UAVS, PlannerConfig(policy="lookahead", seed=3))
    for _ in range(3):
        last, _ = step(planner)
    plan = planner.plan()
    g = planner.graph
    steps = list(planner.short_steps(plan, limit=100, kept=last.chain))
    kept = [s for s in steps if s.solver == "kept"]
    assert kept, "no neighbour of the master's node links to the chain's last relay"
    here = planner.last_nodes[plan.master]
    for s in kept:
        check_plan(planner, s)
        assert s.chain[:-1] == last.chain[:-1] and g.has_edge(s.chain[-2], s.chain[-1])
        assert s.master_node in set(g.neighbors(here).tolist())
        # the relays stay with the UAVs on them: only the master moves, and whoever takes the
        # relay it leaves when the role was handed to a relay
        moved = {u for u, n in s.assignment.items() if n != planner.last_nodes[u]} - {s.master}
        assert all(s.assignment[u] == planner.last_nodes[s.master] for u in moved), moved
        assert len(moved) <= 1
    assert len({s.chain for s in steps}) == len(steps)  # a chain offered once
