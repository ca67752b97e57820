"""Does the relay chain hold in the air, judged by the radio medium as well as by the log?
Issue 21's measures, flown with the real controller and mavsdk against the bundled sitl_stub
with its radio medium on (as `swarmctl run MISSION --sitl` flies):

    python3 bench/chain_in_air.py [--rounds 8] [--speed-factor 3] [--runs 1] [--missions demo.yaml ...]

Per run it prints one JSON line: the in-round 2 Hz looks at the swarm in which a path of radios
within range in 3-D joins the base to the round's master (`report.chain_hold`, from the log
alone); the UAVs reported missing (with no fault injected, every one is the controller losing a
UAV the medium cut off); what the medium dropped per vehicle during rounds and outside them
(take-off, homecoming), and to or from the round's chain UAVs; and the transition rules flown
(`rule/slack`, and `/master` when the move kept only the master's chain while the whole mesh was
joined at both ends). The medium's counts are read every 0.1 s of wall time, so a drop is
placed in a round to within that.
"""

from __future__ import annotations

import argparse
import asyncio
import collections
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from transition_connectivity import load  # noqa: E402  (a bundled mission on fresh loopback ports)

from swarmctl.control.clock import ScaledClock  # noqa: E402
from swarmctl.control.mavlink.runner import run_flight  # noqa: E402
from swarmctl.control.sitl import fleet_for_mission  # noqa: E402
from swarmctl.control.swarm import Swarm  # noqa: E402
from swarmctl.mission import Mission  # noqa: E402
from swarmctl.report.chain_hold import chain_hold  # noqa: E402
from swarmctl.runlog.reader import load_run  # noqa: E402


async def fly(mission: Mission, rounds: int, speed_factor: float, log: Path) -> list[tuple[float, int, int]]:
    """Fly; (mission s, sysid, datagrams dropped since the last look) for every change seen."""
    drops: list[tuple[float, int, int]] = []
    async with fleet_for_mission(mission, speed_factor=speed_factor, radio=True) as fleet:
        async with Swarm(mission, clock=ScaledClock(speed_factor), log_path=log, max_rounds=rounds) as swarm:
            async def watch() -> None:
                last: dict[int, int] = {}
                while True:
                    for sysid, c in fleet.radio_counts().items():
                        if c.dropped != last.get(sysid, 0):
                            drops.append((swarm.now_s(), sysid, c.dropped - last.get(sysid, 0)))
                            last[sysid] = c.dropped
                    await asyncio.sleep(0.1)
            async with asyncio.TaskGroup() as tg:
                watcher = tg.create_task(watch())
                await swarm.run()
                watcher.cancel()
    return drops


def analyse(mission: Mission, log: Path, drops: list[tuple[float, int, int]]) -> dict[str, Any]:
    recs = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    sysid_of = {u.id: u.sysid for u in mission.uavs}
    rounds = [r for r in recs if r["type"] == "round"]
    end_s = max((r["t_s"] for r in recs if "t_s" in r), default=0.0)

    def round_at(t_s: float) -> dict[str, Any] | None:
        for r in rounds:
            if r["t_s"] <= t_s <= (r["arrived_t_s"] if r["arrived_t_s"] is not None else end_s):
                return r
        return None
    in_rounds: collections.Counter[int] = collections.Counter()
    outside: collections.Counter[int] = collections.Counter()
    to_chain = 0
    for t_s, sysid, n in drops:
        r = round_at(t_s)
        (in_rounds if r is not None else outside)[sysid] += n
        if r is not None:
            chain_uavs = {u for u, node in r["assignment"].items() if node in r["chain"][1:]}
            to_chain += n * (sysid in {sysid_of[u] for u in chain_uavs})
    rules = collections.Counter(
        f"{e['rule']}/{e.get('slack', 'full')}" + ("/master" if e.get("mesh") and not e.get("everyone") else "")
        for e in recs if e["type"] == "event" and e.get("kind") == "transition")
    missing = [(e["t_s"], e["uav"], e.get("reason")) for e in recs
               if e["type"] == "event" and e.get("kind") == "uav_state" and e.get("new") == "missing"]
    hold = chain_hold(load_run(log))
    return {"mission": mission.name, "rounds": len(rounds),
            "joined_3d": None if hold is None else f"{hold.joined_3d}/{hold.looks}",
            "missing": missing, "dropped_in_rounds": dict(in_rounds), "dropped_to_chain_in_rounds": to_chain,
            "dropped_outside_rounds": dict(outside), "rules": dict(sorted(rules.items()))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--speed-factor", type=float, default=3.0)
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--keep-logs", type=Path, default=None, help="write the flight logs into this directory")
    ap.add_argument("--missions", nargs="+", default=["demo.yaml", "relay_3d.yaml", "paper_70x70.yaml",
                                                      "px4_sitl.yaml"])
    a = ap.parse_args()
    for k, name in enumerate(a.missions):
        for i in range(a.runs):
            mission = load(name)
            with tempfile.TemporaryDirectory() as tmp:
                folder = a.keep_logs or Path(tmp)
                folder.mkdir(parents=True, exist_ok=True)
                log = folder / f"{k}-{Path(name).stem}-{i}.jsonl"
                drops = run_flight(fly(mission, a.rounds, a.speed_factor, log))
                print(json.dumps({**analyse(mission, log, drops), "log": str(log) if a.keep_logs else None}),
                      flush=True)


if __name__ == "__main__":
    main()
