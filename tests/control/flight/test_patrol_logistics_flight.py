"""A patrol whose whole fleet rotates through the base at once, flown end to end (issue 27): the
real controller, real MAVSDK, the real sitl_stub and its base service, on UDP loopback.

Three UAVs, each needed for the farthest ring, reach the battery threshold in the same round and
all go home; the stub swaps their batteries in 150 s, longer than NO_UAV_GIVE_UP_S, which used to
end the run `no_uav` at the first rotation. The run waits for them, says so once per rotation
with the time to the first UAV ready, and patrols on to its duration.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from swarmctl.control.decide.loop import NO_UAV_GIVE_UP_S

REPO = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO / "bench"))
import patrol_flight  # noqa: E402

pytestmark = [pytest.mark.slow, pytest.mark.timeout(600)]

MISSION = """
name: patrol-logistics-30x30
origin: {lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}
area: {width_m: 30, height_m: 30}
grid: {spacing_m: 5}
base: {x_m: 2.5, y_m: 2.5}
comm: {range_m: 19, base_antenna_m: 4, max_cost: 10, obstacle_penalty: 2, penalty_radius_m: 3}
coverage: {beta: 1.0, mode: patrol, duration_s: 450, revisit_s: 120}
planner: {policy: lookahead, seed: 0}
uavs:
  - {id: uav1, sysid: 1, url: "udpin://127.0.0.1:14540"}
  - {id: uav2, sysid: 2, url: "udpin://127.0.0.1:14541"}
  - {id: uav3, sysid: 3, url: "udpin://127.0.0.1:14542"}
fleet: {endurance_s: 240, swap_s: 150}
flight: {altitude_m: 6, layer_spacing_m: 2, speed_m_s: 5, arrive_tolerance_m: 1.0, round_timeout_s: 30,
         battery_leave_percent: 50, battery_rejoin_percent: 80, connect_timeout_s: 20}
"""


async def test_a_fleet_away_for_a_swap_longer_than_the_give_up_is_waited_for(tmp_path: Path) -> None:
    mission = patrol_flight.on_fresh_ports(MISSION, str(tmp_path / "m.yaml"))
    assert mission.fleet.swap_s > NO_UAV_GIVE_UP_S
    log = tmp_path / "run.jsonl"
    summary, truth, swaps = await patrol_flight.fly(mission, 10.0, log)
    recs = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    waits = [r for r in recs if r["type"] == "event" and r["kind"] == "no_uav_wait"]
    tail = recs[-1]
    # 450 s, not 600 (until 2026-12-24): all three home at 166 s, back in the air at 348 s, so
    # 100 s of patrol after the wait; the second rotation (495 s) is not waited for any more
    assert summary.reason == "time_limit" and summary.t_s >= mission.coverage.duration_s, (summary, waits)
    assert not summary.lost and not summary.not_landed, summary
    assert swaps >= 3, swaps  # every battery swapped by the stub's base (its own count)
    assert tail["rejoins"] >= 3 and tail["uav_waits"] == len(waits) >= 1, tail
    # each rotation is announced once, with a UAV and the time until it is ready again ...
    assert all(w["uav"] in mission.uav_ids and w["ready_in_s"] > 0 for w in waits), waits
    # ... and the fleet stayed away longer than the old give-up: that wait used to end the run
    assert tail["empty_sky_s"] > NO_UAV_GIVE_UP_S, tail
    flown = [r for r in recs if r["type"] == "round" and r["t_s"] > waits[0]["t_s"]]
    assert len(flown) >= 3 and all(r["chain"] for r in flown)  # it patrolled on after the wait
    landed = [pct for _, _, pct in truth.landings]
    assert min(landed) >= 15.0, landed  # the reserve held (stub truth)
