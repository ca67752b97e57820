"""`swarmctl bench planner` on its smallest case: the JSON it prints, and the plain networkx
reference finding chains as cheap as the planner's (its timings are not checked: benchmarks
measure, tests never assert speed)."""

from __future__ import annotations

import json
import math

import pytest

from swarmctl.bench.planner import _round_inputs, build_map
from swarmctl.bench.planner_reference import ReferenceMap, reference_round
from swarmctl.cli import main
from swarmctl.core.rounds import PlannerConfig, RoundPlanner

KEYS = {"nodes", "range_m", "uavs", "policy", "solver", "build_s", "build_mb", "round_ms_median",
        "reference_round_ms_median"}


def test_quick_bench_prints_the_issue_json(capsys):
    assert main(["bench", "planner", "--quick", "--json", "--rounds", "3", "--reference-rounds", "2",
                 "--simulate-rounds", "4"]) == 0
    out = json.loads(capsys.readouterr().out)
    cases = out["cases"]
    (sim,) = out["simulate"]  # the end-to-end case on the reference map, on the default path
    assert (sim["case"], sim["nodes"], sim["uavs"], sim["policy"], sim["solver"]) == (
        "simulate reference", 169, 5, "reach-cheap", "dual-ascent")
    assert sim["rounds_measured"] == 4 and sim["planning_ms_median"] > 0 and sim["rest_ms_median"] > 0
    assert sim["round_ms_median"] >= sim["planning_ms_median"]
    assert [(c["policy"], c["solver"]) for c in cases] == [
        ("lookahead", "exact"), ("lookahead", "dual-ascent"), ("chapter", "exact"), ("chapter", "dual-ascent")]
    for c in cases:
        assert KEYS <= set(c)
        assert (c["nodes"], c["range_m"], c["uavs"]) == (169, 12.0, 5)  # 196 grid nodes, 27 under boxes
        assert c["build_s"] > 0 and c["build_mb"] > 0
        assert c["round_ms_median"] > 0 and c["reference_round_ms_median"] > 0
        assert c["rounds_measured"] == 3 and c["reference_rounds"] == 2
        if c["solver"] == "exact":
            assert c["chain_cost_mismatches"] == 0


def test_bench_filters_and_bad_counts(capsys):
    assert main(["bench", "planner", "--quick", "--policy", "chapter", "--solver", "exact", "--rounds", "1",
                 "--reference-rounds", "0", "--json"]) == 0
    (case,) = json.loads(capsys.readouterr().out)["cases"]
    assert case["reference_round_ms_median"] is None and "note" not in case
    assert main(["bench", "planner", "--quick", "--rounds", "1", "--reference-rounds", "0", "--simulate-rounds", "0",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["simulate"] == []
    assert main(["bench", "planner", "--quick", "--rounds", "0"]) == 2


@pytest.mark.parametrize("policy", ["lookahead", "chapter"])
def test_the_reference_finds_the_planners_chain_cost(policy):
    built = build_map(196, 12.0)
    ref = ReferenceMap.of(built.graph)
    p = RoundPlanner(built.graph, ("a", "b", "c", "d", "e"), PlannerConfig(beta=1.0, policy=policy, solver="exact"))
    for _ in range(8):
        cands, wanted, k = _round_inputs(p)
        cost_counts, counts = p.counts.cost_counts(), p.counts.total.copy()
        plan = p.plan()
        got = reference_round(ref, policy=policy, beta=1.0, cost_counts=cost_counts, counts=counts, wanted=wanted,
                              candidates=cands, max_hops=k, chosen=plan.master_node)
        assert math.isfinite(got)
        assert got == pytest.approx(plan.total_cost, rel=1e-12, abs=1e-12)
        p.commit(plan, dict(plan.assignment))


def test_the_simulate_case_flies_the_reference_mission_on_the_defaults():
    """Its mission is missions/paper_70x70.yaml without the planner section: the same map, the
    default policy and solver; the timing leaves RoundPlanner as it was."""
    from pathlib import Path

    from swarmctl.bench.planner_simulate import mission_text, run_simulate_case
    from swarmctl.sim import simulate
    from swarmctl.world import load_world, parse_world

    paper = load_world(Path(__file__).resolve().parents[2] / "missions" / "paper_70x70.yaml")
    ours = parse_world(mission_text("reference"))
    assert ours.graph.n_nodes == paper.graph.n_nodes and (ours.graph.c_comm == paper.graph.c_comm).all()
    assert (ours.planner.policy, ours.planner.solver) == ("reach-cheap", "dual-ascent")
    plan, commit = RoundPlanner.plan, RoundPlanner.commit
    row = run_simulate_case("reference", 3)
    assert (RoundPlanner.plan, RoundPlanner.commit) == (plan, commit)
    assert row["rounds_measured"] == 3 and not row["covered"]
    assert simulate(ours, max_rounds=4).rounds == 4
