"""The `reach-cheap` policy (core/policy_reach_cheap.py, core/tree_master.py): `reach-ahead`'s
trees round for round, the master named where the chain within the tree is cheapest (checked
against every simple path of small random sets by brute force), `lookahead`'s rounds bit for bit
on a map too big for a cycle, and `lookahead`'s rounds where a trial of each says they cover sooner."""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.bench.coverage import FAMILIES, family_mission, load_families
from swarmctl.core import policy_reach_cheap
from swarmctl.core.graph import MapGraph
from swarmctl.core.policy import LookaheadPolicy
from swarmctl.core.policy_reach_ahead import DeferredJobs, ReachAheadPolicy
from swarmctl.core.policy_reach_cheap import CheapTreePolicy, ReachCheapPolicy, lookahead_covers_sooner
from swarmctl.core.rounds import PlannerConfig, RoundPlanner
from swarmctl.core.tree_master import cheapest_chains, cheapest_master
from swarmctl.core.tree_plan import Tree
from swarmctl.mission import load_mission
from swarmctl.sim import simulate
from swarmctl.world import build_world

from .map_strategies import configurations, small_maps
from .test_policy_reach_ahead import fly

FAMS = {f["name"]: f for f in load_families(FAMILIES)}
ROOT = Path(__file__).resolve().parents[2]
maps = small_maps(cols=(2, 5), rows=(2, 5), ranges_m=(5.5, 7.5, 10.5), max_boxes=2)


def graph_of(family: str, seed: int) -> tuple[MapGraph, int]:
    m = family_mission(FAMS[family], seed)
    return build_world(m, 0).graph, len(m.uavs)


def simple_paths(g: MapGraph, inside: frozenset[int]) -> dict[int, list[tuple[int, ...]]]:
    """Every simple path base -> v through `inside` only, per v (depth first)."""
    out: dict[int, list[tuple[int, ...]]] = {v: [] for v in inside}

    def walk(path: tuple[int, ...]) -> None:
        for v in g.neighbors(path[-1]).tolist():
            if v in inside and v not in path:
                out[v].append((*path, v))
                walk((*path, v))

    walk((g.base,))
    return out


def cost_of(g: MapGraph, path: tuple[int, ...]) -> float:
    return sum(g.edge_cost(a, b) for a, b in itertools.pairwise(path))


@settings(max_examples=120, deadline=None)
@given(g=maps, data=st.data())
def test_the_chains_are_the_cheapest_paths_through_the_set(g, data):
    sets = sorted(configurations(g, 4), key=sorted)
    if not sets:
        return
    nodes = data.draw(st.sampled_from(sets))
    got = cheapest_chains(g, nodes)
    paths = simple_paths(g, nodes)
    assert set(got) == set(nodes)
    for v, (cost, chain) in got.items():
        assert chain in paths[v]  # a path of the graph, base first, inside the set
        assert cost == pytest.approx(cost_of(g, chain))
        assert cost <= min(cost_of(g, p) for p in paths[v]) + 1e-9


@settings(max_examples=120, deadline=None)
@given(g=maps, data=st.data())
def test_the_master_is_the_eligible_node_with_the_cheapest_chain_and_the_nodes_stay(g, data):
    sets = sorted(configurations(g, 4), key=sorted)
    if not sets:
        return
    nodes = data.draw(st.sampled_from(sets))
    order = sorted(nodes)
    eligible = data.draw(st.lists(st.sampled_from(order), unique=True, max_size=len(order)))
    # any tree over the set: a chain to the first node reached through the set, the rest spares
    some = next(iter(simple_paths(g, nodes)[order[0]]))
    t = cheapest_master(g, Tree(some, tuple(sorted(nodes - set(some))), 1.5), eligible)
    assert set(t.chain[1:]) | set(t.spares) == nodes and not set(t.chain[1:]) & set(t.spares)
    assert t.value == 1.5
    assert t.chain[-1] in (eligible or order)
    paths = simple_paths(g, nodes)
    best = min(min(cost_of(g, p) for p in paths[v]) for v in (eligible or order))
    assert cost_of(g, t.chain) == pytest.approx(best)


@pytest.mark.parametrize(("family", "seed", "mode"), [("corner-open", 0, "visits"), ("edge-cluttered", 1, "visits"),
                                                      ("corner-corridor", 1, "patrol")])
def test_the_trees_are_reach_aheads_round_for_round_and_the_chains_no_dearer(family, seed, mode):
    """Through a leave (its rounds planned on their own until the cycle is due) and a rejoin."""
    g, k = graph_of(family, seed)
    uavs = tuple(f"u{i}" for i in range(k))
    a = fly(RoundPlanner(g, uavs, PlannerConfig(policy="reach-ahead", mode=mode, seed=seed)), 30, 2, rejoin_at=14)
    p = RoundPlanner(g, uavs, PlannerConfig(policy="reach-cheap", mode=mode, seed=seed))
    assert isinstance(p.policy, ReachCheapPolicy)
    b = fly(p, 30, 2, rejoin_at=14)
    assert [frozenset(x.assignment.values()) for x in a] == [frozenset(y.assignment.values()) for y in b]
    for y in b:
        cheapest = cheapest_chains(g, set(y.assignment.values()) - {g.base})
        assert y.comm_cost == pytest.approx(cheapest[y.chain[-1]][0])
    # not trivially met: the masters, and the chains' cost over the run, differ from reach-ahead's
    assert sum(y.comm_cost for y in b) < sum(x.comm_cost for x in a)


def test_a_map_too_big_for_a_cycle_flies_lookaheads_rounds_bit_for_bit(monkeypatch):
    g, k = graph_of("edge-open", 3)
    uavs = tuple(f"u{i}" for i in range(k))

    def run(policy: str) -> list[tuple[object, ...]]:
        plans = fly(RoundPlanner(g, uavs, PlannerConfig(policy=policy, seed=3)), 25, 4, rejoin_at=12)
        return [(x.master, x.chain, x.assignment, x.spares, x.comm_cost) for x in plans]

    cheap = run("reach-cheap")
    assert cheap != run("lookahead")  # with its cycles it flies other rounds on this map
    monkeypatch.setattr(policy_reach_cheap, "MAX_CYCLE_TARGETS", 3)
    asked: list[int] = []
    real = ReachAheadPolicy.prepare

    def prepare(self: ReachAheadPolicy, g: MapGraph, k: int, targets: np.ndarray) -> None:
        asked.append(k)
        real(self, g, k, targets)

    monkeypatch.setattr(ReachAheadPolicy, "prepare", prepare)
    assert run("reach-cheap") == run("lookahead")
    assert asked == []  # no cycle asked ahead for a pool too big for one


def test_on_the_reference_map_its_chains_cost_less_than_the_naive_chain_and_it_covers_near_the_bound():
    m = load_mission(ROOT / "missions" / "paper_70x70.yaml")
    cheap = simulate(build_world(m, 0, policy="reach-cheap"))
    naive = simulate(build_world(m, 0, policy="chapter", beta=0.0))
    assert cheap.covered and cheap.rounds <= 1.2 * cheap.lower_bound
    assert cheap.comm_cost_mean < naive.comm_cost_mean
    assert np.isfinite(cheap.comm_cost_mean)


def test_a_tree_the_swarm_was_not_flown_to_is_followed_by_lookaheads_round_then_asked_again():
    """As in a flight that hands a round or steps short: the UAVs hold where they are instead of
    flying the tree; the cycle asks for the same tree, and the policy gives `lookahead`'s round."""
    g, k = graph_of("corner-open", 0)
    uavs = tuple(f"u{i}" for i in range(k))
    p = RoundPlanner(g, uavs, PlannerConfig(policy="reach-cheap", seed=0))
    first = p.plan()
    p.commit(first, dict(first.assignment))
    planned = p.plan()
    assert planned.solver == "tree"
    p.commit(planned, {u: p.last_nodes[u] for u in planned.assignment})  # nobody moved
    stuck = p.plan()
    assert stuck.solver != "tree"  # lookahead's step and chain solve
    p.commit(stuck, {u: p.last_nodes[u] for u in stuck.assignment})
    again = p.plan()
    assert again.solver == "tree"
    assert frozenset(again.assignment.values()) == frozenset(planned.assignment.values())


def cover(p: RoundPlanner, cap: int = 60) -> list[tuple[object, ...]]:
    """Plan and commit (every UAV reaching its node) until covered, as the simulator flies a visits run."""
    out: list[tuple[object, ...]] = []
    while not p.covered() and len(out) < cap:
        x = p.plan()
        p.commit(x, dict(x.assignment))
        out.append((x.master, x.chain, x.assignment, x.spares, x.solver))
    return out


def test_on_the_demo_lookaheads_rounds_win_the_race_and_are_flown_bit_for_bit():
    """missions/demo.yaml: the cycle's own play takes 9 rounds (8 trees and the target's held
    round), `lookahead`'s 7 (the tether bound), so the mission flies `lookahead`'s rounds."""
    w = build_world(load_mission(ROOT / "missions" / "demo.yaml"), 0)
    g, uavs, k = w.graph, w.mission.uav_ids, len(w.mission.uav_ids)
    cheap = RoundPlanner(g, uavs, replace(w.planner, policy="reach-cheap"))
    ours = cover(cheap)
    theirs = cover(RoundPlanner(g, uavs, replace(w.planner, policy="lookahead")))
    assert ours == theirs and len(ours) == w.lower_bound == 7
    own = CheapTreePolicy()
    targets = cheap.counts.targets()
    own.adopt(g, k, targets, own.cycle(g, k, targets))
    assert cheap.cover_trial(own) == 9  # what it flew before the race
    assert cheap.cover_trial(LookaheadPolicy(), 6) is None  # the trial stops at its cap


def test_a_patrol_keeps_the_cycle_where_a_visits_run_takes_lookaheads_rounds():
    w = build_world(load_mission(ROOT / "missions" / "demo.yaml"), 0)
    for mode, trees in (("patrol", True), ("visits", False)):
        p = RoundPlanner(w.graph, w.mission.uav_ids, replace(w.planner, policy="reach-cheap", mode=mode))
        plans = fly(p, 6)
        assert ("tree" in {x.solver for x in plans}) is trees  # a busy master's round is solved in both


@pytest.mark.parametrize(("lookahead_rounds", "lookahead"), [(4, True), (5, False), (6, False)])
def test_lookaheads_rounds_must_cover_in_fewer_rounds_to_win(lookahead_rounds, lookahead):
    g, k = graph_of("corner-open", 0)
    targets = np.ones(g.n_nodes, dtype=bool)
    asked: list[int | None] = []

    def trial(policy: object, within: int | None) -> int | None:
        asked.append(within)
        n = 5 if isinstance(policy, CheapTreePolicy) else lookahead_rounds
        return n if within is None or n <= within else None

    made = DeferredJobs().submit(lambda: ())
    assert lookahead_covers_sooner(made, g, k, targets, trial) is lookahead
    assert asked == [None, 4]  # the cycle's trial to the end, then lookahead's stopped once it cannot win
