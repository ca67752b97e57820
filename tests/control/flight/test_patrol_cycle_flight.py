"""The `reach` policy's cover cycle (core/cover_cycle.py) flown end to end (issue #13): the real
controller, real MAVSDK and the real sitl_stub on UDP loopback fly it over and over in a patrol,
and once along it for a single coverage.

Checked from the run log: the rounds fly the cycle's configurations in the cycle's order (a round
whose UAVs all arrived is followed by the next tree, wrapping round), every round has a chain
base -> master, and the steady-state worst idleness in rounds is the cycle's length.
"""

from __future__ import annotations

import asyncio
import json
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO / "bench"))
import patrol_flight  # noqa: E402

from swarmctl.core.cover_cycle import tree_nodes  # noqa: E402
from swarmctl.core.policy_reach import ReachPolicy  # noqa: E402
from swarmctl.world import build_world  # noqa: E402

pytestmark = [pytest.mark.slow, pytest.mark.timeout(600)]

# the demo's area with a wall of boxes: the cycle has several trees, some of them round the wall
MISSION = """
name: patrol-cycle-30x30
origin: {lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}
area: {width_m: 30, height_m: 30}
grid: {spacing_m: 5}
base: {x_m: 2.5, y_m: 2.5}
obstacles:
  boxes: [{x_m: 0, y_m: 14, width_m: 19, height_m: 2}]
comm: {range_m: 15.3, base_antenna_m: 4, max_cost: 10, obstacle_penalty: 2, penalty_radius_m: 3}
coverage: {beta: 1.0, mode: patrol, duration_s: 180}
planner: {policy: reach, seed: 0}
uavs:
  - {id: uav1, sysid: 1, url: "udpin://127.0.0.1:14540"}
  - {id: uav2, sysid: 2, url: "udpin://127.0.0.1:14541"}
  - {id: uav3, sysid: 3, url: "udpin://127.0.0.1:14542"}
  - {id: uav4, sysid: 4, url: "udpin://127.0.0.1:14543"}
flight: {altitude_m: 6, layer_spacing_m: 2, speed_m_s: 5, arrive_tolerance_m: 1.0, round_timeout_s: 30,
         connect_timeout_s: 20}
"""


def test_reach_flies_its_cover_cycle_round_after_round(tmp_path):
    mission = patrol_flight.on_fresh_ports(MISSION, "patrol-cycle.yaml")
    world = build_world(mission)
    g = world.graph
    policy = ReachPolicy()
    k = len(mission.uavs)
    targets = (g.hop_from_base >= 1) & (g.hop_from_base <= k)
    cycle = policy.cycle(g, k, targets)
    n = len(cycle)
    assert n >= 3  # a cycle worth the name on this map
    trees = [tree_nodes(t) for t in cycle]

    log = tmp_path / "run.jsonl"
    summary, _, _ = asyncio.run(patrol_flight.fly(mission, 5.0, log))
    recs = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    head, tail = recs[0], recs[-1]
    rounds = [r for r in recs if r["type"] == "round"]
    assert summary.reason == "time_limit" and not summary.not_landed and not summary.lost, summary
    # 180 s, not 300 (until 2026-12-24): 18 rounds of a 5-tree cycle flown in 170 s, 30 in 300
    assert len(rounds) >= 2 * n, (len(rounds), n)
    assert all(r["chain"] and r["chain"][0] == head["base"] for r in rounds)

    flown = [frozenset(r["assignment"].values()) - {g.base} for r in rounds]
    index = [trees.index(f) if f in trees else None for f in flown]
    assert None not in index, "a round flew something other than a tree of the cycle"
    complete = [set(r["visits"]) >= trees[i] for r, i in zip(rounds, index, strict=True)]
    if all(complete[:n]):  # a round that does not arrive is flown again, so the order shifts
        assert index[:n] == list(range(n))  # the cycle in order from the start
    for r in range(1, len(rounds)):
        if all(complete[:r]):  # while every round arrived, the next is the next tree
            assert index[r] == (index[r - 1] + 1) % n, (r, index[: r + 1])
    if all(complete):
        assert tail["idleness_max_rounds"] == n, tail
    else:  # a round that did not arrive is flown again: each costs the worst idleness a round at most
        assert n <= tail["idleness_max_rounds"] <= n + complete.count(False), tail
    visited = np.zeros(g.n_nodes, dtype=bool)
    for r in rounds:
        visited[r["visits"]] = True
    assert visited[targets].all()


@pytest.mark.parametrize("policy", ["reach", "reach-ahead"])
def test_reach_covers_the_map_once_along_its_cycle(tmp_path, policy):
    """visits mode: the same cycle, each tree flown at most once, in order, until every target has
    its visit; the run ends covered with everyone landed. reach-ahead flies it too: its cycle made
    by the flight's worker thread (control.cycle_jobs) from the planner's making on."""
    text = MISSION.replace("coverage: {beta: 1.0, mode: patrol, duration_s: 180}",
                           "coverage: {beta: 1.0, min_visits: 1}").replace("policy: reach,", f"policy: {policy},")
    assert f"policy: {policy}," in text
    assert text != MISSION
    mission = patrol_flight.on_fresh_ports(text, "cover-cycle.yaml")
    g = build_world(mission).graph
    k = len(mission.uavs)
    targets = (g.hop_from_base >= 1) & (g.hop_from_base <= k)
    trees = [tree_nodes(t) for t in ReachPolicy().cycle(g, k, targets)]

    log = tmp_path / "run.jsonl"
    summary, _, _ = asyncio.run(patrol_flight.fly(mission, 5.0, log))
    recs = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    rounds = [r for r in recs if r["type"] == "round"]
    assert summary.reason == "covered" and summary.covered and not summary.not_landed and not summary.lost, summary
    index = [trees.index(frozenset(r["assignment"].values()) - {g.base}) for r in rounds]
    if all(set(r["visits"]) >= trees[i] for r, i in zip(rounds, index, strict=True)):
        assert index == sorted(set(index)) and len(rounds) <= len(trees), index  # in order, once each
    visited = np.zeros(g.n_nodes, dtype=bool)
    for r in rounds:
        visited[r["visits"]] = True
    assert visited[targets].all()
