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
    assert main(["bench", "planner", "--quick", "--json", "--rounds", "3", "--reference-rounds", "2"]) == 0
    cases = json.loads(capsys.readouterr().out)["cases"]
    assert [(c["policy"], c["solver"]) for c in cases] == [
        ("default", "exact"), ("default", "dual-ascent"), ("chapter", "exact"), ("chapter", "dual-ascent")]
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
    assert main(["bench", "planner", "--quick", "--rounds", "0"]) == 2


@pytest.mark.parametrize("policy", ["default", "chapter"])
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
