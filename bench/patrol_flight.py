"""A long patrol flown against the bundled stub, and the simulator's prediction of it (issue #13).

The real controller (MAVSDK over UDP loopback) flies a patrol mission against the real
sitl_stub at a high speed factor, with the mission's batteries (fleet.endurance_s) and the
stub's base service (fleet.swap_s / charge_s). The stub's own truth is watched alongside:
every disarm (a landing) and the battery it landed with, and every battery the base put in.
Then the simulator runs the same mission, and the two are compared:

  rotations     batteries swapped at the base (stub truth) and leaves / rejoins (the log)
  chain         every flown round had a chain from the base to the master (the log)
  reserve       the lowest battery any UAV landed with (stub truth) >= 15 % (PX4's BAT_LOW_THR)
  idleness      worst steady-state idleness, flight (log summary) / simulator; goal within 20 %
  separation    the closest two UAVs came in any 2 Hz sample (3D, one of them off the ground)
                >= flight.min_separation_m, less 5 cm for the stands' geodetic round trip

    python3 bench/patrol_flight.py [--mission missions/patrol_70x70.yaml] [--speed-factor 25]
                                   [--duration 7200] [--json]

Prints the figures and the wall time; exits 0 when every check holds, 1 otherwise.
"""

from __future__ import annotations

import argparse
import asyncio
import itertools
import json
import math
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from sitl_stub.ports import PortLease, lease_udp_ports  # noqa: E402
from swarmctl.control.clock import ScaledClock  # noqa: E402
from swarmctl.control.mavlink.runner import run_flight  # noqa: E402
from swarmctl.control.sitl import fleet_for_mission  # noqa: E402
from swarmctl.control.swarm import Swarm  # noqa: E402
from swarmctl.core.energy import RESERVE_PERCENT  # noqa: E402
from swarmctl.mission import Mission, parse_mission  # noqa: E402
from swarmctl.sim import simulate  # noqa: E402
from swarmctl.world import build_world  # noqa: E402

_LEASES: list[PortLease] = []  # a lease's TCP tokens close when it is collected: kept for the run

TOLERANCE = 0.20
_ON_GROUND_M = 0.3


def on_fresh_ports(text: str, file: str, duration_s: float | None = None) -> Mission:
    data = yaml.safe_load(text)
    _LEASES.append(lease_udp_ports(len(data["uavs"])))
    ports = _LEASES[-1].ports
    for u, p in zip(data["uavs"], ports, strict=True):
        u["url"] = f"udpin://127.0.0.1:{p}"
    if duration_s is not None:
        data.setdefault("coverage", {})["duration_s"] = duration_s
    return parse_mission(yaml.safe_dump(data), file)


@dataclass
class Truth:
    """The stub's own view: landings (sysid, mission s, battery %) and swaps."""

    landings: list[tuple[int, float, float]] = field(default_factory=list)
    armed: dict[int, bool] = field(default_factory=dict)

    async def watch(self, fleet: Any, sysids: list[int], clock: ScaledClock) -> None:
        while True:
            for s in sysids:
                st = fleet.state(s)
                if self.armed.get(s) and not st.armed:
                    self.landings.append((s, round(clock.now_s(), 1), round(st.battery_percent, 2)))
                self.armed[s] = st.armed
            await asyncio.sleep(0.02)


async def fly(mission: Mission, speed_factor: float, log: Path, radio: bool = True) -> tuple[Any, Truth, int]:
    """`radio` False: the stub delivers every datagram, whatever the distance."""
    fleet = fleet_for_mission(mission, speed_factor=speed_factor, radio=radio)
    truth = Truth()
    clock = ScaledClock(speed_factor)
    async with fleet:
        swarm = Swarm(mission, clock=clock, log_path=log)
        async with swarm:
            async with asyncio.TaskGroup() as tg:
                watcher = tg.create_task(truth.watch(fleet, [u.sysid for u in mission.uavs], clock))
                summary = await swarm.run()
                # batteries put in during the run (the base would swap the last landings too)
                swaps = sum(fleet.state(u.sysid).battery_swaps for u in mission.uavs)
                await asyncio.sleep(0.2)  # the last disarms
                watcher.cancel()
    return summary, truth, swaps


def closest_pair_m(recs: list[dict[str, Any]]) -> float | None:
    """The least 3D distance between two UAVs in one sample time, one of them in the air."""
    at: dict[float, list[tuple[float, float, float]]] = {}
    for r in recs:
        if r["type"] == "sample":
            at.setdefault(r["t_s"], []).append((r["x_m"], r["y_m"], r["alt_m"]))
    gaps = [math.dist(a, b) for pts in at.values() for a, b in itertools.combinations(pts, 2)
            if max(a[2], b[2]) > _ON_GROUND_M]
    return round(min(gaps), 3) if gaps else None


def report(mission: Mission, log: Path, summary: Any, truth: Truth, swaps: int, wall_s: float,
           speed_factor: float = 1.0) -> dict[str, Any]:
    recs = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    head, tail = recs[0], recs[-1]
    rounds = [r for r in recs if r["type"] == "round"]
    chained = sum(1 for r in rounds if r["chain"] and r["chain"][0] == head["base"])
    sim = simulate(build_world(mission), speed_factor=speed_factor)  # the flight's goto skew in mission time
    flight_idle, sim_idle = tail["idleness_max_s"], sim.idleness_max_s
    landed = [pct for _, _, pct in truth.landings]
    out = {
        "mission": mission.name, "speed_factor": head["speed_factor"], "wall_s": round(wall_s, 1),
        "reason": summary.reason, "mission_s": round(summary.t_s, 1),
        "flight": {"rounds": summary.rounds, "leaves": tail["leaves"], "rejoins": tail["rejoins"],
                   "battery_swaps": swaps, "landings": len(truth.landings),
                   "min_landing_percent": min(landed) if landed else None,
                   "rounds_with_chain": chained, "idleness_max_s": flight_idle,
                   "idleness_mean_s": tail["idleness_mean_s"], "idleness_max_rounds": tail["idleness_max_rounds"],
                   "revisit_ok_fraction": tail["revisit_ok_fraction"], "steady_from_s": tail["steady_from_s"],
                   "mean_round_s": round(summary.t_s / max(summary.rounds, 1), 2),
                   "closest_pair_m": closest_pair_m(recs)},
        "simulator": {"rounds": sim.rounds, "leaves": sim.leaves, "rejoins": sim.rejoins,
                      "battery_swaps": sim.battery_swaps, "min_landing_percent": sim.min_landing_percent,
                      "idleness_max_s": sim_idle, "idleness_mean_s": sim.idleness_mean_s,
                      "idleness_max_rounds": sim.idleness_max_rounds, "revisit_ok_fraction": sim.revisit_ok_fraction,
                      "steady_from_s": sim.steady_from_s, "mean_round_s": round(sim.mission_s / max(sim.rounds, 1), 2)},
        "idleness_ratio": round(flight_idle / sim_idle, 3) if sim_idle else None,
        # who was not on the ground at the end, and every change of a UAV's state (why it left)
        "not_landed": list(summary.not_landed), "lost": list(summary.lost),
        "uav_states": [[r["t_s"], r["uav"], r["old"], r["new"], r.get("reason")] for r in recs
                       if r["type"] == "event" and r["kind"] == "uav_state"],
    }
    out["checks"] = {
        "ran_its_time": summary.reason == "time_limit",
        "batteries_rotated": swaps >= len(mission.uavs),
        "chain_every_round": chained == len(rounds) > 0,
        "above_reserve": bool(landed) and min(landed) >= RESERVE_PERCENT,
        "everyone_landed": not summary.not_landed and not summary.lost,
        "separation_kept": (out["flight"]["closest_pair_m"] or math.inf) >= mission.flight.min_separation_m - 0.05,
        "idleness_within_20_percent": out["idleness_ratio"] is not None
        and abs(out["idleness_ratio"] - 1.0) <= TOLERANCE,
    }
    return out


def run(mission_path: Path, speed_factor: float, duration_s: float | None, log: Path | None = None,
        radio: bool = True) -> dict[str, Any]:
    mission = on_fresh_ports(mission_path.read_text(), str(mission_path), duration_s)
    with tempfile.TemporaryDirectory() as tmp:
        log = log or Path(tmp) / "patrol.jsonl"
        t0 = time.monotonic()
        summary, truth, swaps = run_flight(fly(mission, speed_factor, log, radio))
        return report(mission, log, summary, truth, swaps, time.monotonic() - t0, speed_factor)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--mission", type=Path, default=REPO / "missions" / "patrol_70x70.yaml")
    p.add_argument("--speed-factor", type=float, default=25.0)
    p.add_argument("--duration", type=float, default=None, help="mission seconds (default: the mission's)")
    p.add_argument("--log", type=Path, default=None, help="keep the flight log here")
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    out = run(a.mission, a.speed_factor, a.duration, a.log)
    if a.json:
        print(json.dumps(out, indent=1))
    else:
        for k, v in out.items():
            print(f"{k}: {v}")
    return 0 if all(out["checks"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
