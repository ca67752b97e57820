"""The simulator's clock, batteries and patrol mode (issue #13), checked from its own log."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from swarmctl.cli import main
from swarmctl.core.energy import PX4_DEFAULTS, RESERVE_PERCENT
from swarmctl.core.geometry import Box
from swarmctl.core.rounds import RoundPlanner
from swarmctl.core.route import Router
from swarmctl.mission import load_mission
from swarmctl.runlog import RunLog, read_log
from swarmctl.sim import simulate
from swarmctl.sim.run import JSON_KEYS
from swarmctl.world import build_world

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "missions" / "demo.yaml"
PAPER = REPO / "missions" / "paper_70x70.yaml"


def patrol_mission(tmp_path: Path, coverage: str, fleet: str = "", flight: str = "", src: Path = DEMO) -> Path:
    text = src.read_text()
    old = "coverage: {beta: 1.0, min_visits: 1}"
    assert old in text
    text = text.replace(old, "coverage: {beta: 1.0, min_visits: 1, " + coverage + "}")
    if flight:
        text = text.replace("round_timeout_s: 30}", "round_timeout_s: 30, " + flight + "}")
    path = tmp_path / "patrol.yaml"
    path.write_text(text + (f"fleet: {{{fleet}}}\n" if fleet else ""))
    return path


def test_without_batteries_the_rounds_are_the_planners_alone(tmp_path):
    """The clock only measures: chains, assignments and visits are those of a bare plan/commit
    loop, and each round starts when the one before it ended."""
    world = build_world(load_mission(PAPER), 0, policy="lookahead")
    with RunLog(tmp_path / "s.jsonl") as log:
        result = simulate(world, log=log)
    rounds = [r for r in read_log(tmp_path / "s.jsonl") if r["type"] == "round"]
    bare = RoundPlanner(world.graph, world.mission.uav_ids, world.planner)
    at = {u: world.graph.base for u in world.mission.uav_ids}
    for r in rounds:
        plan = bare.plan(dict(at))
        bare.commit(plan, dict(plan.assignment))
        at.update(plan.assignment)
        assert (list(plan.chain), plan.assignment) == (r["chain"], r["assignment"])
    assert len(rounds) == result.rounds and bare.covered()
    for a, b in zip(rounds, rounds[1:], strict=False):
        assert b["t_s"] == a["arrived_t_s"]
    assert result.mission_s == pytest.approx(rounds[-1]["arrived_t_s"], abs=1e-3)
    assert (result.leaves, result.rejoins, result.revisit_ok_fraction) == (0, 0, None)


def test_a_round_lasts_its_slowest_move(tmp_path):
    """Re-fly every move from the log: each leg of its route at cruise speed, rest to rest."""
    log = tmp_path / "d.jsonl"
    main(["simulate", str(DEMO), "--log", str(log)])
    recs = list(read_log(log))
    header, rounds = recs[0], [r for r in recs if r["type"] == "round"]
    xy = {n: (x, y) for n, x, y in header["nodes"]}
    boxes = [Box(*o, top) for o, top in zip(header["obstacles"], header["obstacle_tops_m"], strict=True)]
    boxes_router = Router(boxes, header["obstacle_clearance_m"], margin_m=header["turn_margin_m"])
    at = {u: header["base"] for u in header["uavs"]}
    # a task freed by a commit shows in the next round's events: the round before may be stretched
    stretched = {r["round"] - 1 for r in rounds if any(e.get("kind") == "free" for e in r["events"])}
    assert stretched
    for r in rounds:
        slowest = 0.0
        for u, n in r["assignment"].items():
            pts = [xy[at[u]], *boxes_router.route(xy[at[u]], xy[n], header["layers_m"][u])]
            legs = sum(PX4_DEFAULTS.move_s(math.dist(a, b), 5.0) for a, b in zip(pts, pts[1:], strict=False))
            slowest = max(slowest, legs)
            at[u] = n
        if r["round"] in stretched:
            assert r["arrived_t_s"] - r["t_s"] >= slowest - 2e-3
        else:
            assert r["arrived_t_s"] - r["t_s"] == pytest.approx(slowest, abs=2e-3)


def test_a_task_round_lasts_at_least_the_task(tmp_path):
    """The demo's target holds its finder busy: the round that frees it ends task_s after it was found."""
    log = tmp_path / "t.jsonl"
    main(["simulate", str(DEMO), "--log", str(log)])
    rounds = [r for r in read_log(log) if r["type"] == "round"]
    found = next(r for r in rounds if any(e.get("kind") == "target_found" for e in r["events"]))
    freed = next(r for r in rounds if r["round"] > found["round"] and
                 any(e.get("kind") == "free" and e.get("applied") for e in r["events"]))
    before = next(r for r in rounds if r["round"] == freed["round"] - 1)
    assert before["arrived_t_s"] >= found["arrived_t_s"] + 10.0 - 1e-3  # task_s: 10


def test_patrol_runs_to_its_duration_with_batteries_rotating(tmp_path, capsys):
    # joint: the threshold alone decides (the rotation rules that leave earlier: below)
    path = patrol_mission(tmp_path, "mode: patrol, duration_s: 1800, revisit_s: 120",
                          "endurance_s: 400, swap_s: 30, rotation: joint", "battery_leave_percent: 40")
    log = tmp_path / "p.jsonl"
    assert main(["simulate", str(path), "--json", "--log", str(log)]) == 0  # a patrol that ran its time
    row = json.loads(capsys.readouterr().out)["results"][0]
    assert list(row) == list(JSON_KEYS)
    recs = list(read_log(log))
    rounds, summary = [r for r in recs if r["type"] == "round"], recs[-1]
    assert summary["reason"] == "time_limit" and row["mission_s"] >= 1800
    assert all(r["chain"] and r["chain"][0] == recs[0]["base"] for r in rounds)  # base -> master, every round
    left = {e["uav"] for r in rounds for e in r["events"] if e.get("kind") == "leave" and e["applied"]}
    assert left == set(recs[0]["uavs"])  # every battery went through the base
    assert row["rejoins"] >= row["leaves"] - len(left) and row["leaves"] >= 5
    assert summary["min_landing_percent"] >= RESERVE_PERCENT
    prev: dict[str, float] = {}
    for r in rounds:
        for e in r["events"]:
            if e.get("kind") == "leave" and e["applied"]:
                assert prev[e["uav"]] < 40.0  # the shared rule: below battery_leave_percent, not before
                back = any(x.get("kind") == "rejoin" and x["uav"] == e["uav"] for x in r["events"])
                # planned out; it holds, then goes home (unless nobody was up: it went at once and
                # is back before the round, the whole swarm having waited for it)
                assert back or e["uav"] not in r["assignment"]
        prev.update(r["battery"])
    # the worst idleness from the log's own visits and clock (steady state: after full coverage)
    steady_s = summary["steady_from_s"]
    last: dict[int, float] = {}
    worst = 0.0
    targets = {int(n) for n, c in summary["counts"].items() if c > 0}
    for r in rounds:
        for n in r["visits"]:
            if r["arrived_t_s"] > steady_s and n in last:
                worst = max(worst, r["arrived_t_s"] - last[n])
            last[n] = r["arrived_t_s"]
    worst = max(worst, *(row["mission_s"] - last[n] for n in targets))
    assert row["idleness_max_s"] == pytest.approx(worst, abs=2e-3)  # two rounded times
    assert 0.0 < row["revisit_ok_fraction"] <= 1.0


def test_patrol_round_cap_exits_0_and_visits_time_limit_exits_3(tmp_path, capsys):
    path = patrol_mission(tmp_path, "mode: patrol")
    assert main(["simulate", str(path), "--max-rounds", "60"]) == 0
    assert "idle_max" in capsys.readouterr().out  # the patrol table
    assert main(["simulate", str(DEMO), "--duration", "20", "--json"]) == 3
    row = json.loads(capsys.readouterr().out)["results"][0]
    assert not row["covered"] and row["mission_s"] >= 20


@pytest.mark.parametrize("command", ["simulate", "run"])
@pytest.mark.parametrize("value", ["0", "-5", "1e9"])
def test_bad_duration_is_a_usage_error(command, value, capsys):
    assert main([command, str(DEMO), "--duration", value]) == 2  # run: refused before anything connects
    assert "--duration" in capsys.readouterr().err


def reference_patrol(tmp_path: Path, fleet: str, uavs: int = 5, name: str = "ref.yaml") -> Path:
    """The issue-27 reference: the chapter's map patrolled by `uavs` UAVs, leaving at 30 %."""
    import yaml

    data = yaml.safe_load(PAPER.read_text())
    data["coverage"]["mode"] = "patrol"
    data["planner"]["policy"] = "lookahead"
    data["flight"]["battery_leave_percent"] = 30
    data["uavs"] = [{"id": f"uav{i + 1}", "sysid": i + 1, "url": f"udpin://0.0.0.0:{14540 + i}"} for i in range(uavs)]
    # more layers stack higher over the 9 m mast: the range that keeps the chapter's 12 m of reach
    data["comm"]["range_m"] = max(19.0, 4.0 + math.hypot(12.0, 10.0 + 2.0 * (uavs - 1) - 9.0))
    data["fleet"] = yaml.safe_load("{" + fleet + "}")
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_fleet_rotating_together_is_waited_for_and_the_patrol_runs_its_time(tmp_path, capsys):
    """Issue 27: five batteries of 10 minutes swapped in 2 minutes all run down together; the
    run used to end no_uav after 548 s. Every rotation is waited for, logged once, and the
    summary counts the empty sky."""
    path = reference_patrol(tmp_path, "endurance_s: 600, swap_s: 120")
    log = tmp_path / "p.jsonl"
    assert main(["simulate", str(path), "--duration", "2400", "--json", "--log", str(log)]) == 0
    row = json.loads(capsys.readouterr().out)["results"][0]
    recs = list(read_log(log))
    summary = recs[-1]
    assert summary["reason"] == "time_limit" and row["mission_s"] >= 2400
    waits = [r for r in recs if r["type"] == "event" and r["kind"] == "no_uav_wait"]
    assert summary["uav_waits"] == len(waits) >= 3  # one per rotation, once each
    assert row["rejoins"] >= 15 and summary["battery_swaps"] >= 15
    rounds = [r for r in recs if r["type"] == "round"]
    for w in waits:  # the next round starts when the first UAV is back: the wait it announced
        nxt = min(r["t_s"] for r in rounds if r["t_s"] >= w["t_s"])
        assert nxt == pytest.approx(w["t_s"] + w["ready_in_s"], abs=2e-3)
    assert summary["empty_sky_s"] == pytest.approx(sum(w["ready_in_s"] for w in waits), abs=0.01)


def test_a_wait_past_the_missions_end_ends_it_at_its_time(tmp_path):
    path = reference_patrol(tmp_path, "endurance_s: 600, charge_s: 3600")
    r = simulate(build_world(load_mission(path)), duration_s=900)
    assert r.reason == "time_limit" and r.mission_s == pytest.approx(900.0) and r.rejoins == 0 and r.leaves == 5


def test_a_fleet_with_uavs_to_spare_rotates_them_and_the_sky_never_empties(tmp_path):
    """Eight UAVs on a map whose farthest ring needs five: `auto` spreads their trips (6 up on
    average), so the whole map stays in reach and nobody waits; `joint` empties the sky every
    battery."""
    auto = simulate(build_world(load_mission(reference_patrol(tmp_path, "endurance_s: 600, swap_s: 120", 8))),
                    duration_s=2400)
    joint = simulate(build_world(load_mission(reference_patrol(
        tmp_path, "endurance_s: 600, swap_s: 120, rotation: joint", 8, "joint.yaml"))), duration_s=2400)
    assert auto.reason == joint.reason == "time_limit"
    assert joint.empty_sky_s > 300.0 and joint.uav_waits >= 3
    assert auto.empty_sky_s == 0.0 and auto.uav_waits == 0
    assert auto.idleness_mean_s < joint.idleness_mean_s


def test_the_report_shows_the_waits_and_the_empty_sky(tmp_path, capsys):
    path = reference_patrol(tmp_path, "endurance_s: 600, swap_s: 120")
    log, out = tmp_path / "p.jsonl", tmp_path / "report"
    assert main(["simulate", str(path), "--duration", "1200", "--log", str(log)]) == 0
    assert main(["report", str(log), "--out", str(out)]) == 0
    page = (out / "index.html").read_text()
    summary = list(read_log(log))[-1]
    assert summary["uav_waits"] >= 1
    assert f"<td>uav_waits</td><td>{summary['uav_waits']}</td>" in page
    assert "<td>empty_sky_s</td>" in page and "no_uav_wait" in page and "ready_in_s" in page
