"""End to end (real mavsdk, the sitl_stub with its radio medium on, as `swarmctl run --sitl` flies):
the relay chain holds in the air. Judged from the flight log alone (report.chain_hold: every
in-round 2 Hz sample, radios within range in 3D, the base radio on its mast) and from what the
medium itself dropped:

- random missions in the open: the master is joined to the base in every in-round sample,
  nobody goes missing without an injected fault, and the medium drops nothing to or from any
  vehicle;
- the bundled demo, whose box stands in the middle: the same, nothing dropped included (moves
  round the box are certified leg by leg, nodes handed round, spares held or moves walked when
  that is what keeps everyone heard, and a round none of that keeps whole is replaced by a
  one-node step of the master, `RoundPlanner.short_steps`);
- the same demo planned on the chapter's plane (a 12 m radio, a ground antenna, layers 10-18 m,
  as it was bundled before): the medium bites, vehicles go unheard (the samples of the master
  are those the controller still hears, so the log alone cannot show the chain's loss).
"""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

import pytest

from swarmctl.control import round_exec
from swarmctl.core.link_reach import Radios, default_margin_m, range_for_reach_m
from swarmctl.report.chain_hold import chain_hold
from swarmctl.runlog.reader import load_run

from ..harness import flight, make_mission, read, repo_mission

pytestmark = [pytest.mark.slow, pytest.mark.timeout(400)]


async def fly(mission, tmp_path: Path, rounds: int):  # type: ignore[no-untyped-def]
    # speed factor 3: the transitions are certified for gotos 20 ms of wall time apart, times the
    # speed factor; on a loaded 2-core machine a stall of a tenth of a second at factor 10 is a
    # mission second, metres of flight the certificate does not cover
    async with flight(mission, tmp_path, max_rounds=rounds, speed_factor=3.0) as (fleet, swarm):
        summary = await swarm.run()
        counts = fleet.radio_counts()
    recs = read(tmp_path / "run.jsonl")
    missing = [r for r in recs if r["type"] == "event" and r.get("kind") == "uav_state" and r.get("new") == "missing"]
    return summary, counts, missing, chain_hold(load_run(tmp_path / "run.jsonl"))


def held(summary, counts, missing, hold, mission) -> None:  # type: ignore[no-untyped-def]
    assert set(summary.landed) == set(mission.uav_ids) and not summary.lost, summary
    assert not missing, missing
    assert counts, "the radio medium was not on"
    assert all(c.dropped == 0 for c in counts.values()), {k: c.dropped for k, c in counts.items()}
    assert hold is not None and hold.looks >= 10 and hold.joined_3d == hold.looks, hold


async def test_the_demo_keeps_its_chain_in_the_air(tmp_path: Path) -> None:
    mission = repo_mission("demo.yaml")
    summary, counts, missing, hold = await fly(mission, tmp_path, rounds=8)
    assert summary.rounds == 8 or summary.covered
    held(summary, counts, missing, hold, mission)


def random_mission(seed: int) -> tuple[str, int]:
    """A random area, grid, base and fleet in the open; a radio just long enough for two grid
    steps in the air over the base's antenna (the layers from 8 m)."""
    rng = random.Random(seed)
    spacing = rng.choice([4.0, 5.0, 6.0])
    w, h = rng.choice([24, 30, 36]), rng.choice([24, 30])
    n = rng.randint(3, 4)
    antenna = rng.choice([0.0, 2.0, 6.0])
    radios = Radios(0.0, "3d", antenna, 8.0, 2.0, n, default_margin_m(1.0))
    range_m = round(range_for_reach_m(radios, 2.2 * spacing) + 0.05, 1)
    bx, by = rng.uniform(0, w / 3), rng.uniform(0, h / 3)
    return f"""
name: random-{seed}
origin: {{lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}}
area: {{width_m: {w}, height_m: {h}}}
grid: {{spacing_m: {spacing}}}
base: {{x_m: {bx:.1f}, y_m: {by:.1f}}}
comm: {{range_m: {range_m}, base_antenna_m: {antenna}, max_cost: 10, obstacle_penalty: 2, penalty_radius_m: 3}}
coverage: {{beta: 1.0, min_visits: 1}}
planner: {{seed: {seed}}}
uavs: []
flight: {{altitude_m: 8, layer_spacing_m: 2, speed_m_s: 5, arrive_tolerance_m: 1.0, round_timeout_s: 30,
         connect_timeout_s: 20}}
""", n


@pytest.mark.parametrize("seed", [1, 2])
async def test_random_missions_keep_their_chain_in_the_air(tmp_path: Path, seed: int) -> None:
    text, n = random_mission(seed)
    mission = make_mission(n, text)
    summary, counts, missing, hold = await fly(mission, tmp_path, rounds=6)
    held(summary, counts, missing, hold, mission)


async def test_the_chapters_plane_loses_vehicles_in_the_air(tmp_path: Path) -> None:
    text = (Path(__file__).resolve().parents[3] / "missions" / "demo.yaml").read_text()
    old = text.replace("comm: {range_m: 19, base_antenna_m: 9,", "comm: {range_m: 12, link_model: horizontal,")
    assert old != text
    mission = make_mission(5, old)
    # 3 rounds, not 6 (until 2026-12-24): the whole fleet went unheard at 48 s, in round 2
    summary, counts, missing, hold = await fly(mission, tmp_path, rounds=3)
    assert sum(c.dropped for c in counts.values()) > 0
    unheard = {u for r in read(tmp_path / "run.jsonl") if r["type"] == "round" for u in r.get("unheard", [])}
    assert missing or unheard, "the medium dropped datagrams but nobody was seen to go unheard"


async def test_a_round_flown_folded_keeps_everyone_heard_all_the_way(tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """The shell flies a folded move (core.transition_fold: up the start's link tree onto the
    base, down the end's) stop by stop and the medium drops nothing while it does. Which round
    gets folded is the planner's decision (tests/core/test_certified_round.py); here round 2 of
    the demo is folded whatever the rest would choose, to fly one. The medium's counts are read
    as rounds 2 and 3 are planned, so what they differ by was dropped while round 2 flew; and
    at the end, after the homecoming (round_exec.fly_home, certified as a round's move), the
    medium has dropped nothing at all."""
    real = round_exec.certified_round
    folded: list[int] = []
    dropped_at: dict[int, dict[int, int]] = {}
    fleets: list[Any] = []

    def fold_round_2(plan, others, start, goal_of, transition, nodes_now, tries, fold, homes=None):  # type: ignore[no-untyped-def]
        dropped_at[plan.round] = {k: c.dropped for k, c in fleets[0].radio_counts().items()}
        if fold is not None and plan.round == 2:
            got = fold(start, {u: goal_of(u, n) for u, n in plan.assignment.items() if u in start})
            if got is not None:
                folded.append(plan.round)
                return plan, got
        return real(plan, others, start, goal_of, transition, nodes_now, tries, fold, homes)
    monkeypatch.setattr(round_exec, "certified_round", fold_round_2)
    mission = repo_mission("demo.yaml")
    async with flight(mission, tmp_path, max_rounds=4, speed_factor=3.0) as (fleet, swarm):
        fleets.append(fleet)
        summary = await swarm.run()
        at_end = {k: c.dropped for k, c in fleet.radio_counts().items()}
    assert folded == [2] and summary.rounds == 4
    assert set(summary.landed) == set(mission.uav_ids) and not summary.lost, summary
    assert dropped_at[2] and dropped_at[3] == dropped_at[2], dropped_at
    assert not any(at_end.values()), at_end  # the homecoming included
    homecoming = [e for e in read(tmp_path / "run.jsonl") if e["type"] == "event" and e["kind"] == "homecoming"]
    assert len(homecoming) == 1 and homecoming[0]["everyone"], homecoming
    recs = read(tmp_path / "run.jsonl")
    assert not [r for r in recs if r["type"] == "event" and r.get("kind") == "uav_state" and r.get("new") == "missing"]
    move = next(e for e in recs if e["type"] == "event" and e["kind"] == "transition" and e["round"] == 2)
    assert move["rule"] == "folded" and move["everyone"] and len(move["stages"]) >= 2, move
    r2 = next(r for r in recs if r["type"] == "round" and r["round"] == 2)
    stops = [c for c in recs if c["type"] == "command" and c["command"] == "goto" and c["node"] is None
             and r2["t_s"] <= c["t_s"] <= r2["arrived_t_s"]]
    assert len(stops) >= len(mission.uavs), stops  # every UAV stopped over the base at least
    assert r2["arrived_t_s"] is not None and not r2["interrupted"], r2
    hold = chain_hold(load_run(tmp_path / "run.jsonl"))
    assert hold is not None and hold.joined_3d == hold.looks, hold
