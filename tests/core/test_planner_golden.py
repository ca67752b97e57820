"""The planner plans exactly what it planned before its performance work (issue 12).

tests/data/planner_golden.json holds, per case, every round's chain and a digest of the rest of
the round (master, assignment, spares, costs as exact floats, events, counts); see
golden_planner.py for the cases and how the fixture was written. A speed-up that changes one
tie, one float or one draw of the seeded generator fails here, at the first round that differs.
"""

from __future__ import annotations

import json
from functools import cache

import pytest

from swarmctl.core.graph import MapGraph

from .golden_planner import FIXTURE, FULL_ROUNDS, Case, MapSpec, cases, run_case

GOLDEN = json.loads(FIXTURE.read_text())["cases"]
CASES = {c.name: c for c in cases()}


@cache
def graph(spec: MapSpec) -> MapGraph:
    return spec.build()


def test_the_fixture_has_every_case() -> None:
    assert sorted(GOLDEN) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_rounds_match_the_golden_run(name: str) -> None:
    case: Case = CASES[name]
    want = GOLDEN[name]
    got = run_case(case, graph(case.map))
    assert (got["nodes"], got["edges"]) == (want["nodes"], want["edges"])
    for i, (g_chain, w_chain, g_dig, w_dig) in enumerate(
        zip(got["chains"], want["chains"], got["digests"], want["digests"], strict=False)
    ):
        assert g_chain == w_chain, f"round {i}: chain {g_chain} != golden {w_chain}"
        if g_dig != w_dig and i < FULL_ROUNDS:
            assert got["first_rounds"][i] == want["first_rounds"][i], f"round {i}"
        assert g_dig == w_dig, f"round {i}: same chain, but the rest of the round differs from the golden run"
    assert got["rounds"] == want["rounds"]
    assert got["covered"] == want["covered"]
    assert got["final"] == want["final"]
