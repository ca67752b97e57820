"""A patrol flown end to end (issue #13): the real controller, real MAVSDK, the real sitl_stub with
its base service, on UDP loopback; batteries short enough to rotate twice in eight mission
minutes (ten until 2026-12-24: eight still fly 10 swaps, leaves and rejoins, and save CI's
serial stage 30 s; seven fly 5 swaps, the bound below).

The full version (5 UAVs, 20 min batteries, 2 h of mission time) is `bench/patrol_flight.py`;
this is the same code on the small demo map, checked against the stub's own truth and the
simulator's prediction of the same mission.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO / "bench"))
import patrol_flight  # noqa: E402

# serial: its idleness is compared with the simulator's within 20 %, and beside three other
# xdist workers the stub's speed factor 10 slips (seen in CI: 1.26 and a late landing)
pytestmark = [pytest.mark.slow, pytest.mark.serial, pytest.mark.timeout(600)]

MISSION = """
name: patrol-test-30x30
origin: {lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}
area: {width_m: 30, height_m: 30}
grid: {spacing_m: 5}
base: {x_m: 2.5, y_m: 2.5}
obstacles:
  boxes: [{x_m: 14, y_m: 14, width_m: 4, height_m: 4}]
comm: {range_m: 19, base_antenna_m: 4, max_cost: 10, obstacle_penalty: 2, penalty_radius_m: 3}
coverage: {beta: 1.0, mode: patrol, duration_s: 480, revisit_s: 120}
planner: {policy: lookahead, seed: 0}
uavs:
  - {id: uav1, sysid: 1, url: "udpin://127.0.0.1:14540"}
  - {id: uav2, sysid: 2, url: "udpin://127.0.0.1:14541"}
  - {id: uav3, sysid: 3, url: "udpin://127.0.0.1:14542"}
  - {id: uav4, sysid: 4, url: "udpin://127.0.0.1:14543"}
  - {id: uav5, sysid: 5, url: "udpin://127.0.0.1:14544"}
fleet: {endurance_s: 300, swap_s: 20}
flight: {altitude_m: 6, layer_spacing_m: 2, speed_m_s: 5, arrive_tolerance_m: 1.0, round_timeout_s: 30,
         battery_leave_percent: 50, battery_rejoin_percent: 80, connect_timeout_s: 20}
"""


def test_a_patrol_rotates_its_batteries_through_the_base_and_matches_the_simulator(tmp_path):
    path = tmp_path / "patrol.yaml"
    path.write_text(MISSION)
    # speed factor 5, not 10: the shell's wall-clock waits (telemetry at 10 Hz of wall time, 0.2 s
    # supervisor looks, the landing gate's checks) cost twice the mission seconds at 10, which the
    # simulator does not fly; seen at 10: idleness 1.25 and 1.50x the prediction, at 5: 1.08, 1.15
    out = patrol_flight.run(path, speed_factor=5.0, duration_s=None, log=tmp_path / "run.jsonl")
    flight, sim, checks = out["flight"], out["simulator"], out["checks"]
    # the whole report as text: pytest shortens a dict message to a line (a CI failure said only
    # "'reason': 'time_limit', ..."), and who was lost, and when it left, is what to look at
    assert checks["ran_its_time"] and checks["everyone_landed"], json.dumps(out)
    assert checks["chain_every_round"], json.dumps(out)  # base -> master in every round flown
    assert flight["battery_swaps"] >= 5 and flight["leaves"] >= 5 and flight["rejoins"] >= 5, json.dumps(out)
    assert checks["above_reserve"], json.dumps(out)  # every landing (stub truth) at 15 % or more
    # leavers land and rejoiners take off through the lower layers while the others fly: the
    # columns over the homes keep everyone min_separation_m apart (0.84-1.50 m without them)
    assert checks["separation_kept"], json.dumps(out)
    assert sim["leaves"] >= 5 and sim["battery_swaps"] >= 5, json.dumps(out)
    # the simulator predicts the rounds: the worst idleness counted in rounds agrees (ten minutes:
    # flown 15-19 against its 18 in quiet runs; eight: 14 against 15, 2026-12-24). In seconds the
    # flight's rounds are longer by what the simulator does not fly: staged, routed and folded
    # moves, leavers holding until the move is flown (1.06-1.26 x in quiet runs, 2.15 x once in
    # CI's serial stage, with 37 rounds flown against the usual 44-52 of ten minutes); the
    # seconds only bound a gross slowdown here
    assert flight["idleness_max_rounds"] == pytest.approx(sim["idleness_max_rounds"],
                                                          rel=0.35), json.dumps(out)
    assert out["idleness_ratio"] is not None and out["idleness_ratio"] <= 2.5, json.dumps(out)
