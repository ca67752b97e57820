"""`swarmctl bench coverage`: the map family is what its file says, and a tiny sweep prints the
issue's keys with ratios that follow from the rounds and the bound (never timed)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from swarmctl.bench.coverage import FAMILIES, family_mission, load_families, run_case
from swarmctl.cli import main
from swarmctl.core.geometry import segments_cross_boxes
from swarmctl.world import build_world

FAMS = {f["name"]: f for f in load_families(FAMILIES)}


def test_the_family_spans_base_clutter_swarm_size_and_range():
    fams = list(FAMS.values())
    assert {f["base"] for f in fams} == {"centre", "edge", "corner"}
    assert {f["clutter"] for f in fams} == {"open", "cluttered", "corridor"}
    assert {(f["base"], f["clutter"]) for f in fams} == {(b, c) for b in ("centre", "edge", "corner")
                                                         for c in ("open", "cluttered", "corridor")}
    assert min(f["uavs"] for f in fams) == 3 and max(f["uavs"] for f in fams) == 10
    assert min(f["range_ratio"] for f in fams) == 2 and max(f["range_ratio"] for f in fams) == 5


@pytest.mark.parametrize("name", sorted(FAMS))
def test_each_member_is_a_valid_map_with_its_base_and_range(name):
    fam = FAMS[name]
    m = family_mission(fam, 3)
    w = build_world(m)
    g = w.graph
    bx, by = g.xy_m[g.base]
    width, height = fam["area"]
    s = fam["spacing_m"]
    want = {"centre": (abs(bx - width / 2) <= s and abs(by - height / 2) <= s),
            "edge": (abs(bx - width / 2) <= s and by == s / 2), "corner": (bx, by) == (s / 2, s / 2)}
    assert want[fam["base"]], (bx, by)
    assert m.comm.range_m == pytest.approx(fam["range_ratio"] * s)
    assert len(m.uavs) == fam["uavs"] and w.lower_bound > 0


def test_corridor_walls_cut_every_link_across_them_but_the_gap():
    m = family_mission(FAMS["centre-corridor"], 0)
    g = build_world(m).graph
    walls = [b for b in build_world(m).graph.boxes]
    assert walls and all(b.height_m == 1.0 for b in walls)
    crossing = segments_cross_boxes(g.xy_m[g.tails], g.xy_m[g.indices], walls)
    assert not crossing.any()  # no radio link goes through a wall
    other = family_mission(FAMS["centre-corridor"], 1)
    assert [b.x_m for b in m.obstacles.boxes] != [b.x_m for b in other.obstacles.boxes]  # the seed moves gaps


def test_bench_coverage_json_has_the_issue_keys_and_ratios(capsys):
    code = main(["bench", "coverage", "--only", "centre-open", "corner-corridor", "--seeds", "0", "--json",
                 "--policies", "lookahead", "chapter"])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["cases"]) == 4
    for c in doc["cases"]:
        assert {"family", "seed", "uavs", "policy", "rounds", "lower_bound", "ratio"} <= set(c)
        assert c["ratio"] == pytest.approx(c["rounds"] / c["lower_bound"], abs=1e-4)
        assert c["lower_bound"] <= c["pocket_bound"] <= c["rounds"]
        assert c["pocket_ratio"] == pytest.approx(c["rounds"] / c["pocket_bound"], abs=1e-4)
        assert c["rounds"] >= c["lower_bound"]  # a lower bound
        assert c["time_ratio"] == pytest.approx(c["mission_s"] / c["time_bound_s"], abs=1e-3)
        assert c["comm_cost_mean"] > 0  # every round of a coverage flies a chain
    assert {r["policy"] for r in doc["families"]} == {"lookahead", "chapter"}
    assert np.isfinite([r["ratio_median"] for r in doc["families"]]).all()
    for r in doc["families"]:
        cs = [c["comm_cost_mean"] for c in doc["cases"] if c["policy"] == r["policy"] and c["family"] == r["family"]]
        assert min(cs) <= r["comm_cost_median"] <= max(cs)


def test_the_pocket_bound_sees_the_corridor_the_tether_bound_misses():
    # edge-corridor seed 1: the far rings behind both walls are reached through two gaps, so a
    # round that reaches them spends its relays on the way and the pockets beside it wait
    case = run_case(FAMS["edge-corridor"], 1, "reach", None)
    assert case["lower_bound"] < case["pocket_bound"] <= case["rounds"]


def test_cover_bound_column_lies_between_the_ring_bounds_and_the_rounds(capsys):
    code = main(["bench", "coverage", "--only", "corner-corridor", "--seeds", "0", "--policies", "reach",
                 "--cover-bound", "--json"])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    (case,) = doc["cases"]
    assert case["cover_exact"] is True
    # behind two walls with 3 UAVs the programme sees more than the rings do (tether 45, pocket 45)
    assert case["pocket_bound"] < case["cover_bound"] <= case["rounds"]
    assert case["cover_bound"] == math.ceil(case["cover_value"] - 1e-6)
    assert doc["families"][0]["cover_ratio_max"] == pytest.approx(case["rounds"] / case["cover_bound"], abs=1e-3)
    assert case["best_bound"] == max(case["lower_bound"], case["pocket_bound"], case["cover_bound"])
    assert doc["families"][0]["best_ratio_max"] == pytest.approx(case["rounds"] / case["best_bound"], abs=1e-3)
