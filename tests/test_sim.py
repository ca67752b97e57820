"""Offline runs checked from their JSONL logs alone, the way an outside reader would check them."""

from __future__ import annotations

import itertools
import json
import statistics
from collections import deque
from pathlib import Path

import pytest

from swarmctl.cli import main
from swarmctl.mission import load_mission
from swarmctl.runlog import read_log
from swarmctl.sim import simulate
from swarmctl.world import build_world

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "missions" / "paper_70x70.yaml"
DEMO = REPO / "missions" / "demo.yaml"


def hops_from(base: int, edges: list) -> dict[int, int]:
    nbrs: dict[int, list[int]] = {}
    for u, v, _ in edges:
        nbrs.setdefault(u, []).append(v)
    hops, todo = {base: 0}, deque([base])
    while todo:
        u = todo.popleft()
        for v in nbrs.get(u, []):
            if v not in hops:
                hops[v] = hops[u] + 1
                todo.append(v)
    return hops


def check_log(path: Path) -> tuple[dict, list[dict], dict]:
    """Every round valid against the header; summary == the sum of the rounds. Returns the parts."""
    records = list(read_log(path))
    header, rounds, summary = records[0], records[1:-1], records[-1]
    assert header["type"] == "header" and summary["type"] == "summary"
    assert all(r["type"] == "round" for r in rounds)
    assert header["normalise"] is False and header["window"] is None  # recomputation below assumes it
    for key in ("policy", "solver", "beta", "base", "range_m", "uavs", "nodes", "edges"):
        assert key in header
    base, beta = header["base"], header["beta"]
    nodes = {n for n, _, _ in header["nodes"]}
    c_comm = {(u, v): c for u, v, c in header["edges"]}
    k = len(header["uavs"])
    hops = hops_from(base, header["edges"])
    assert set(hops) == nodes  # the map is the base's component
    targets = {n for n in nodes if n != base and hops[n] <= k}
    counts = {n: 0 for n in nodes}
    for i, r in enumerate(rounds):
        assert r["round"] == i
        chain = r["chain"]
        if not chain:
            assert r["master"] is None or any(e["kind"] == "no_chain" for e in r["events"])
        else:
            assert chain[0] == base and chain[-1] == r["master_node"]
            assert all((a, b) in c_comm for a, b in itertools.pairwise(chain))
            assert len(chain) - 1 <= len(r["available"])
            assert r["assignment"][r["master"]] == r["master_node"]
            assert r["comm_cost"] == pytest.approx(sum(c_comm[a, b] for a, b in itertools.pairwise(chain)), abs=1e-5)
            # total cost reads the counts *before* this round
            want = sum(c_comm[a, b] + beta * counts[b] for a, b in itertools.pairwise(chain))
            assert r["total_cost"] == pytest.approx(want, abs=1e-5)
        assert set(r["available"]) <= set(header["uavs"])
        assert set(r["assignment"]) <= set(header["uavs"])
        assert all(n in nodes for n in r["assignment"].values())
        # visits: every distinct non-base node a UAV reached (the simulator's UAVs all arrive)
        assert r["visits"] == sorted({n for n in r["assignment"].values() if n != base})
        for n in r["visits"]:
            counts[n] += 1
    assert summary["rounds"] == len(rounds)
    assert {int(n): c for n, c in summary["counts"].items()} == counts
    goal = header["min_visits"]
    assert summary["covered"] == all(counts[n] >= goal for n in targets)
    assert summary["max_visits"] == max(counts[n] for n in targets)
    assert summary["avg_visits"] == pytest.approx(sum(counts[n] for n in targets) / len(targets), abs=1e-4)
    return header, rounds, summary


@pytest.mark.parametrize("mission, policy, extra", [
    (DEMO, "default", []),
    (DEMO, "chapter", ["--beta", "0.5"]),
    (DEMO, "default", ["--min-visits", "3", "--solver", "exact"]),
    (PAPER, "default", []),
    (PAPER, "chapter", ["--beta", "1", "--max-rounds", "400"]),  # seed 0 covers in ~140
])
def test_logs_are_valid_against_their_own_header(mission, policy, extra, tmp_path, capsys):
    log = tmp_path / "run.jsonl"
    code = main(["simulate", str(mission), "--policy", policy, "--log", str(log), "--json", *extra])
    result = json.loads(capsys.readouterr().out)["results"][0]
    header, rounds, summary = check_log(log)
    assert code == (0 if summary["covered"] else 3)
    assert summary["covered"]
    assert header["policy"] == policy
    for key, value in result.items():
        assert summary[key] == value
    assert result["comm_cost_max"] == pytest.approx(max(r["comm_cost"] for r in rounds if r["chain"]), abs=1e-3)


EVENTS = """
events:
  - {round: 1, uav: uav1, kind: busy, rounds: 2}
  - {round: 2, uav: uav3, kind: missing}
  - {round: 3, uav: uav4, kind: leave}
  - {round: 5, uav: uav3, kind: rejoin}
  - {round: 6, uav: uav4, kind: rejoin}
  - {round: 6, uav: uav2, kind: free}
"""


@pytest.mark.parametrize("policy", ["default", "chapter"])
def test_mission_events_are_applied(policy, tmp_path, capsys):
    mission = tmp_path / "events.yaml"
    # without the demo's target, whose task would queue ahead of uav1's (FIFO, tested in core);
    # uav1 is the first master, so it is out on the map (the chapter's spares wait at the base)
    text = "".join(line for line in DEMO.read_text().splitlines(True) if not line.startswith("targets:"))
    mission.write_text(text + EVENTS)
    log = tmp_path / "run.jsonl"
    main(["simulate", str(mission), "--policy", policy, "--min-visits", "3", "--log", str(log)])
    capsys.readouterr()
    _, rounds, _ = check_log(log)
    assert len(rounds) > 8

    def evs(i):
        return [(e["uav"], e["kind"], e["applied"]) for e in rounds[i]["events"] if "applied" in e]

    assert ("uav1", "busy", True) in evs(1)
    busy_node = rounds[0]["assignment"]["uav1"]
    for i in (1, 2):  # busy for 2 rounds: master, on its node, counted
        assert rounds[i]["master"] == "uav1" and rounds[i]["master_node"] == busy_node
        assert busy_node in rounds[i]["visits"]
    assert ("uav1", "free", True) in evs(3)
    assert ("uav3", "missing", True) in evs(2)
    assert ("uav4", "leave", True) in evs(3)
    for i in (3, 4):
        assert "uav3" not in rounds[i]["available"] and "uav3" not in rounds[i]["assignment"]
        assert "uav4" not in rounds[i]["available"]
        assert len(rounds[i]["available"]) == 3
    assert ("uav3", "rejoin", True) in evs(5)
    assert ("uav4", "rejoin", True) in evs(6) and ("uav2", "free", False) in evs(6)  # uav2 was not busy
    assert len(rounds[6]["available"]) == 5


def test_chapter_policy_hits_the_round_cap_and_says_covered_false(tmp_path, capsys):
    """Seed 1, beta 1: node 87, two hops from the base behind an obstacle, is never visited; the
    Node Count master keeps away from the heavily counted ring around the base."""
    log = tmp_path / "pp.jsonl"
    code = main(["simulate", str(PAPER), "--policy", "chapter", "--beta", "1", "--seeds", "1",
                 "--max-rounds", "300", "--log", str(log), "--json"])
    result = json.loads(capsys.readouterr().out)["results"][0]
    assert code == 3
    assert result["covered"] is False and result["rounds"] == 300
    header, rounds, summary = check_log(log)
    hops = hops_from(header["base"], header["edges"])
    never = [int(n) for n, c in summary["counts"].items() if c == 0 and int(n) != header["base"]
             and hops[int(n)] <= len(header["uavs"])]
    assert never  # a coverage target (within K hops) that the loop never reached
    assert all(hops[n] <= 2 for n in never)  # and it is near the base, not a far corner


def test_simulate_stops_at_coverage_and_counts_rounds():
    world = build_world(load_mission(DEMO), policy="default")
    result = simulate(world)
    assert result.covered and result.rounds == len(result.comm_costs)
    more = simulate(world, max_rounds=result.rounds - 1)
    assert not more.covered and more.rounds == result.rounds - 1


def test_default_policy_within_1_25x_of_the_lower_bound():
    """The issue's requirement: reference scenario, beta 1, seeds 0-9, median rounds / bound."""
    mission = load_mission(PAPER)
    ratios = []
    for seed in range(10):
        world = build_world(mission, seed, beta=1.0, policy="default")
        r = simulate(world)
        assert r.covered
        ratios.append(r.rounds / r.lower_bound)
    assert statistics.median(ratios) <= 1.25, ratios


def test_chapter_policy_ping_pongs_in_a_pocket_and_stops_at_the_cap(tmp_path, capsys):
    """Seed 4, beta 1: from round ~270 the master alternates 10, 11, 10, 22 in a corner at the
    reach limit (its other neighbours are out of reach or counted by every chain's relays)."""
    log = tmp_path / "pp.jsonl"
    code = main(["simulate", str(PAPER), "--policy", "chapter", "--beta", "1", "--seeds", "4",
                 "--max-rounds", "400", "--log", str(log)])
    capsys.readouterr()
    assert code == 3
    _, rounds, summary = check_log(log)
    assert summary["covered"] is False and summary["rounds"] == 400
    tail = [r["master_node"] for r in rounds[-100:]]
    assert len(set(tail)) <= 3  # a cycle, not a walk
    assert all(a != b for a, b in itertools.pairwise(tail))  # stepping back and forth every round


def test_read_log_skips_only_a_torn_last_line(tmp_path):
    path = tmp_path / "torn.jsonl"
    path.write_text('{"type":"header"}\n{"type":"round","round":0}\n{"type":"rou')
    assert [r["type"] for r in read_log(path)] == ["header", "round"]
    path.write_text('{"type":"header"}\n{"type":\n{"type":"round","round":0}\n')
    with pytest.raises(ValueError, match=r"torn.jsonl:2: corrupt log line"):
        list(read_log(path))
