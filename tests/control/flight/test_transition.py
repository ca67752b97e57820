"""End to end (real mavsdk, the sitl_stub): the relay chain holds in every sample while the UAVs
move between rounds, and no two UAVs come closer than `min_separation_m`, take-off and landing
included.

The mission is one where the planner's chains are also good in 3D at arrival (a 4 m grid, range
11 m, layers 2/4/6 m: the longest planned link, 8.94 m, stays within 11 m from the ground base
up to the top layer), so what is tested is the transition, not the layer geometry; and one where
the chapter's plane would break in 3D and `comm.link_model: 3d` keeps it (the layered landing
order keeps the UAVs apart on the way down: a lower UAV flying home under a higher one's descent
came within 0.4 m before it). The vehicles
stand 2 m apart: on the sitl module's 1 m stand two UAVs are closer than 1.5 m before they even
take off (and climb side by side), which no transition rule can change.
"""

from __future__ import annotations

import itertools
import math
from collections import defaultdict
from pathlib import Path

import pytest

from sitl_stub import Fleet, VehicleSpec
from swarmctl.control import round_exec
from swarmctl.control.mavlink.census import udp_listen_address
from swarmctl.control.sitl import stand_offsets_m
from swarmctl.core.geo import LocalFrame
from swarmctl.mission import Mission

from ..harness import flight, make_mission, read

pytestmark = [pytest.mark.slow, pytest.mark.timeout(120)]

TEXT = """
name: test-transition
origin: {lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}
area: {width_m: 20, height_m: 20}
grid: {spacing_m: 4}
base: {x_m: 2, y_m: 2}
comm: {range_m: 11, link_model: horizontal, max_cost: 10, obstacle_penalty: 2, penalty_radius_m: 3}
coverage: {beta: 1.0, min_visits: 1}
planner: {solver: dual-ascent, seed: 0}
uavs: []
flight: {altitude_m: 2, layer_spacing_m: 2, speed_m_s: 3, arrive_tolerance_m: 1.0, round_timeout_s: 30,
         connect_timeout_s: 20, min_separation_m: 1.5}
"""


def fleet_2m_apart(mission: Mission, speed_factor: float) -> Fleet:
    o = mission.origin
    frame = LocalFrame(o.lat_deg, o.lon_deg, o.alt_amsl_m)
    specs = []
    for u, (dx, dy) in zip(mission.uavs, stand_offsets_m(len(mission.uavs), spacing_m=2.0), strict=True):
        addr = udp_listen_address(u.url)
        assert addr is not None
        lat, lon, alt = frame.to_global(mission.base.x_m + dx, mission.base.y_m + dy, 0.0)
        specs.append(VehicleSpec(u.sysid, addr[1], lat, lon, alt, uav=u.id))
    return Fleet(specs, speed_factor=speed_factor)


def reaches(points: dict[str, tuple[float, float, float]], base: tuple[float, float, float], master: str,
            range_m: float) -> bool:
    seen, todo = set(), [base]
    while todo:
        here = todo.pop()
        for u, p in points.items():
            if u not in seen and math.dist(here, p) <= range_m:
                seen.add(u)
                todo.append(p)
    return master in seen


def flown(tmp_path: Path) -> tuple[list[dict], dict, tuple[float, float, float],
                                  dict[float, dict[str, tuple[float, float, float]]]]:
    """The run log's records, its header, the base radio (antenna height) and every 2 Hz
    sample time's positions."""
    recs = read(tmp_path / "run.jsonl")
    header = recs[0]
    nodes = {i: (x, y) for i, x, y in header["nodes"]}
    base = (*nodes[header["base"]], header["base_antenna_m"])
    samples: dict[float, dict[str, tuple[float, float, float]]] = defaultdict(dict)
    for r in recs:
        if r["type"] == "sample":
            samples[r["t_s"]][r["uav"]] = (r["x_m"], r["y_m"], r["alt_m"])
    return recs, header, base, samples


@pytest.mark.parametrize("comm", [
    None,
    # link_model 3d, the default: a 13 m radio plans on sqrt((13 - 4)^2 - 6^2) = 6.7 m of map
    # (4 m of margin: 2 x (arrive_tolerance_m 1 + 0.5 m of tracking + 0.5 m in motion))
    {"range_m": 13, "max_cost": 10, "obstacle_penalty": 2, "penalty_radius_m": 3},
], ids=["horizontal-11m", "3d-13m"])
async def test_chain_connected_in_every_transition_sample_and_uavs_stay_apart(
        tmp_path: Path, comm: dict[str, object] | None) -> None:
    assert round_exec.TRANSITION == "chain"
    mission = make_mission(3, TEXT, **({"comm": comm} if comm else {}))
    # speed factor 2: the 2 Hz samples combine each UAV's latest telemetry, which at factor 10 can
    # be a mission second old (metres of flight); at 2 they are snapshots to a few decimetres
    fleet = fleet_2m_apart(mission, 2.0)
    async with fleet:
        async with flight(mission, tmp_path, fleet=fleet, speed_factor=2.0, max_rounds=6) as (_, swarm):
            summary = await swarm.run()
    assert summary.rounds == 6 and set(summary.landed) == set(mission.uav_ids)
    # (harness.check_log is not used: at this commit it compares the header's origin with one that
    # has the new `auto` key and fails on every flight; the chain audit below needs only the log)
    recs, header, base, samples = flown(tmp_path)
    rounds = [r for r in recs if r["type"] == "round"]
    assert len(rounds) == 6
    during = 0
    for r in rounds:
        assert r["arrived_t_s"] is not None and not r["interrupted"], r
        assert r["link_margin_m"] is not None and r["link_margin_m"] >= 0, r
        for t, pts in samples.items():
            if r["t_s"] <= t <= r["arrived_t_s"]:
                during += 1
                assert reaches(pts, base, r["master"], header["radio_range_m"]), (r["round"], t, pts)
    assert during >= 6  # the transitions were really sampled
    closest = min(math.dist(a, b) for pts in samples.values() for a, b in itertools.combinations(pts.values(), 2))
    assert closest >= mission.flight.min_separation_m, closest


async def test_a_move_no_stage_certifies_is_flown_retracted_or_stepped_and_the_chain_holds(tmp_path: Path) -> None:
    """missions/relay_3d.yaml (with a 30 m radio) and its 3D links: one of its first rounds needs a move that
    neither one stage, two, nor groups one after the other keep connected (the rule flew it
    uncertified before). It is flown retracted (towards the base, across, out again, through
    gotos to points off the map's nodes) or, when that keeps the master's chain alone, replaced
    by a one-node step of the master that keeps everyone (`short_step`); either way the chain
    holds in every in-round sample, and at least one round is flown one way or the other."""
    text = (Path(__file__).resolve().parents[3] / "missions" / "relay_3d.yaml").read_text()
    # with the 30 m radio it was bundled with before the link margin (20.5 m of reach now): that
    # map's first rounds hold the move; the file's 34 m radio gives back its 25.4 m reach (issue 22)
    assert "range_m: 34," in text
    mission = make_mission(5, text.replace("range_m: 34,", "range_m: 30,"))
    async with flight(mission, tmp_path, speed_factor=5.0, max_rounds=4) as (_, swarm):
        summary = await swarm.run()
    assert summary.rounds == 4
    recs, header, base, samples = flown(tmp_path)
    rules = {e["round"]: e for e in recs if e["type"] == "event" and e["kind"] == "transition"}
    stepped = {e["round"] for e in recs if e["type"] == "event" and e["kind"] == "short_step"}
    rounds = [r for r in recs if r["type"] == "round"]
    special = [r for r in rounds if rules[r["round"]]["rule"] == "retracted" or r["round"] in stepped]
    assert special, ({k: e["rule"] for k, e in rules.items()}, stepped)
    for r in special:
        if r["round"] in stepped:  # the step is the round flown, with every UAV kept joined
            step = next(e for e in r["events"] if e["kind"] == "short_step")
            assert rules[r["round"]]["everyone"] and r["master_node"] == step["node"] != step["planned_node"], r
        else:  # the waypoints were flown: gotos to points that are no node of the map
            stops = [c for c in recs if c["type"] == "command" and c["command"] == "goto" and c["node"] is None
                     and r["t_s"] <= c["t_s"] <= r["arrived_t_s"]]
            assert len(stops) >= len(rules[r["round"]]["stages"][0])
    for r in rounds:
        assert r["arrived_t_s"] is not None and not r["interrupted"], r
        during = [t for t in samples if r["t_s"] <= t <= r["arrived_t_s"]]
        assert len(during) >= 2, r["round"]
        for t in during:
            assert reaches(samples[t], base, r["master"], header["radio_range_m"]), (r["round"], t, samples[t])
