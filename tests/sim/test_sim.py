"""Offline runs checked from their JSONL logs alone, the way an outside reader would check them."""

from __future__ import annotations

import itertools
import json
import math
import statistics
from collections import deque
from pathlib import Path

import pytest

from swarmctl.cli import main
from swarmctl.core.geometry import Box, blocking_boxes, segments_cross_boxes
from swarmctl.core.route import Router, path_length_m
from swarmctl.mission import load_mission, parse_mission
from swarmctl.runlog import read_log
from swarmctl.sim import simulate
from swarmctl.sim.run import JSON_KEYS
from swarmctl.world import build_world, mission_boxes

REPO = Path(__file__).resolve().parents[2]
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
    (DEMO, "lookahead", []),
    (DEMO, "chapter", ["--beta", "0.5"]),
    (DEMO, "lookahead", ["--min-visits", "3", "--solver", "exact"]),
    (PAPER, "lookahead", []),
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


@pytest.mark.parametrize("policy", ["lookahead", "chapter"])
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
    world = build_world(load_mission(DEMO), policy="lookahead")
    result = simulate(world)
    assert result.covered and result.rounds == len(result.comm_costs)
    more = simulate(world, max_rounds=result.rounds - 1)
    assert not more.covered and more.rounds == result.rounds - 1


def test_default_policy_within_1_25x_of_the_lower_bound():
    """The issue's requirement: reference scenario, beta 1, seeds 0-9, median rounds / bound."""
    mission = load_mission(PAPER)
    ratios = []
    for seed in range(10):
        world = build_world(mission, seed, beta=1.0, policy="lookahead")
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


# ---- flight distance: moves routed round the boxes too tall for each layer -------------------

# main's mission_boxes (b23afd8) on the reference map, by seed offset (tops added later must not move them)
MAIN_BOXES = {
    0: [
        (2.4022934064336092, 1.0297069445991027, 11.369616873214543, 7.697867137638703),
        (34.497737200210516, 40.75875591752928, 13.132702392002724, 14.127555772777217),
        (48.59529720393606, 0.1523955511431902, 10.43624991465423, 14.350724237877682),
        (41.1715070159019, 11.358620388430582, 13.574042765875694, 5.335855753054643),
        (43.400668326223546, 41.262969922180254, 5.28319671145463, 6.242832764995639),
        (58.68196435124014, 59.99105198130205, 11.15385111481254, 8.836775542618835),
    ],
    4: [
        (54.249314999058335, 4.841004690436327, 14.430561055723675, 10.113275528143616),
        (47.25318470661064, 10.687234235572951, 11.073558319950296, 8.764865843772725),
        (50.77995529769441, 28.419543488185038, 13.716352741876564, 10.439414007634982),
        (59.73320296365706, 21.115237017361782, 9.304962777294131, 12.889467175443293),
        (9.828296204742996, 33.91896291207334, 14.689328693162349, 14.290263877654194),
        (38.575747644345476, 7.413064014159343, 12.048647455647426, 14.428036791291671),
    ],
    9: [
        (33.955737778767514, 48.309613833475446, 13.702492039700847, 7.868172090875554),
        (49.76452656036856, 51.28008117299381, 12.160746296035652, 14.153801204905076),
        (31.39244554355133, 3.950137404055761, 5.265877344675972, 9.372480001295088),
        (63.859324796006256, 44.4825027908363, 5.0562605067939295, 13.30621436971257),
        (18.502543849517917, 42.92390267096597, 8.156034899782732, 12.053337045894537),
        (61.439971270388945, 56.387292413084396, 7.79747219748287, 12.825909153281316),
    ],
}


def paper_with_tops(tops: str = "min_top_m: 8, max_top_m: 20") -> str:
    return PAPER.read_text().replace(
        "random: {count: 6, min_size_m: 5, max_size_m: 15, seed: 0}",
        "random: {count: 6, min_size_m: 5, max_size_m: 15, seed: 0, " + tops + "}")


@pytest.mark.parametrize("seed", sorted(MAIN_BOXES))
def test_random_tops_leave_the_random_layout_as_it_was(seed):
    with_tops = mission_boxes(parse_mission(paper_with_tops()), seed)
    without = mission_boxes(load_mission(PAPER), seed)
    assert [(b.x_m, b.y_m, b.width_m, b.height_m) for b in with_tops] == MAIN_BOXES[seed]
    assert [(b.x_m, b.y_m, b.width_m, b.height_m) for b in without] == MAIN_BOXES[seed]
    assert all(b.top_m is None for b in without)
    tops = [b.top_m for b in with_tops]
    assert all(t is not None and 8 <= t <= 20 for t in tops) and len(set(tops)) == len(tops)
    assert tops == [b.top_m for b in mission_boxes(parse_mission(paper_with_tops()), seed)]  # seeded
    assert tops != [b.top_m for b in mission_boxes(parse_mission(paper_with_tops()), seed + 1)]


def test_fixed_boxes_carry_their_top():
    text = DEMO.read_text()
    spec = "{x_m: 14, y_m: 14, width_m: 4, height_m: 4}"
    assert spec in text
    topped = mission_boxes(parse_mission(text.replace(spec, spec[:-1] + ", top_m: 6.5}")))
    assert topped == (Box(14.0, 14.0, 4.0, 4.0, top_m=6.5),)
    assert mission_boxes(parse_mission(text)) == (Box(14.0, 14.0, 4.0, 4.0),)


def check_distances(log: Path) -> tuple[float, float]:
    """Re-fly every move of a log from the log alone (header nodes, boxes, tops, layers) and
    check each round's distance_m and the summary's totals; returns (flown, straight)."""
    records = list(read_log(log))
    header, rounds, summary = records[0], records[1:-1], records[-1]
    xy = {n: (x, y) for n, x, y in header["nodes"]}
    boxes = [Box(*o, top) for o, top in zip(header["obstacles"], header["obstacle_tops_m"], strict=True)]
    router = Router(boxes, header["obstacle_clearance_m"], margin_m=header["turn_margin_m"])
    at = {u: header["base"] for u in header["uavs"]}
    flown = straight = 0.0
    for r in rounds:
        for e in r["events"]:
            if e.get("kind") == "rejoin" and e["applied"]:
                at[e["uav"]] = header["base"]  # reappears at the base: no flight counted
        round_m = 0.0
        for u, n in r["assignment"].items():
            layer_m = header["layers_m"][u]
            path = router.route(xy[at[u]], xy[n], layer_m)
            tall = blocking_boxes(boxes, layer_m, header["obstacle_clearance_m"])
            assert not segments_cross_boxes([xy[at[u]], *path[:-1]], list(path), tall).any()
            round_m += path_length_m(xy[at[u]], path)
            straight += math.dist(xy[at[u]], xy[n])
            at[u] = n
        assert r["distance_m"] == pytest.approx(round_m, abs=1e-3)
        flown += round_m
    assert summary["flight_distance_m"] == pytest.approx(flown, abs=1e-2)
    assert summary["detour_m"] == pytest.approx(flown - straight, abs=1e-2)
    keys = list(summary)
    assert keys[keys.index("counts") + 1:][:2] == ["flight_distance_m", "detour_m"]  # the patrol keys follow
    return flown, straight


def test_reference_map_moves_detour_round_its_boxes(tmp_path, capsys):
    """The reference map's boxes have no top (taller than every layer): some moves go round."""
    log = tmp_path / "run.jsonl"
    main(["simulate", str(PAPER), "--policy", "lookahead", "--log", str(log), "--json"])
    assert set(json.loads(capsys.readouterr().out)["results"][0]) == set(JSON_KEYS)  # --json unchanged
    header, rounds, _ = check_log(log)
    assert header["layers_m"] == {f"uav{i + 1}": 10.0 + 2.0 * i for i in range(5)}
    flown, straight = check_distances(log)
    assert flown > straight > 0


def test_low_boxes_are_flown_over_and_only_distances_change(tmp_path, capsys):
    """Tops at 1-5 m, layers from 10 m, clearance 2 m: every move is straight; and the run is the
    run without tops, round for round (routing never feeds back into the planner)."""
    low = tmp_path / "low.yaml"
    low.write_text(paper_with_tops("min_top_m: 1, max_top_m: 5"))
    logs = {}
    for name, mission in (("tall", PAPER), ("low", low)):
        logs[name] = tmp_path / f"{name}.jsonl"
        main(["simulate", str(mission), "--policy", "lookahead", "--log", str(logs[name])])
    capsys.readouterr()
    flown, straight = check_distances(logs["low"])
    assert flown == pytest.approx(straight, abs=1e-6)
    assert list(read_log(logs["low"]))[-1]["detour_m"] == 0.0
    tall, low_recs = list(read_log(logs["tall"])), list(read_log(logs["low"]))
    # a detour takes time too: the clock and what is measured on it differ, the rounds do not
    strip = ("distance_m", "flight_distance_m", "detour_m", "obstacle_tops_m", "t_s", "arrived_t_s", "mission_s",
             "idleness_max_s", "idleness_mean_s", "coverage_s", "steady_from_s", "airborne_s")
    assert [{k: v for k, v in r.items() if k not in strip} for r in tall] == \
        [{k: v for k, v in r.items() if k not in strip} for r in low_recs]
    assert check_distances(logs["tall"])[0] > flown
