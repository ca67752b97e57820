"""Does a long patrol survive its own battery logistics, and which rotation keeps the sky from
emptying? (issue #27)

Simulates the reference patrol (`missions/paper_70x70.yaml` in `coverage.mode: patrol`,
`flight.battery_leave_percent` 30, or the least above it that lands above the reserve) for
`--duration` mission seconds over a grid of batteries (`fleet.endurance_s`), base services
(`fleet.swap_s` or `fleet.charge_s`) and fleet sizes, once per rule:

  today     the plain threshold, and the run gives up after NO_UAV_GIVE_UP_S with nobody up,
            though every UAV is on its way back (the behaviour before issue #27, re-enacted
            by patching the simulator's IdleWatch)
  joint     the plain threshold; the run waits for the UAVs coming back
  surplus   the UAVs beyond the chain's deepest hop leave in waves a trip apart
  spread    the leaves spread evenly over one battery's flight (one at a time)

and prints one markdown row per cell: mission time flown (and why the run ended), worst and
mean steady-state idleness (s), and empty-sky time (s with nobody up) per rule, and the rule
`fleet.rotation: auto` picks for the cell (`core.rotation.resolve_rule`: spread when the
fleet keeps the deepest hop's UAVs up on average, else joint; its figures are that column's).

    python3 bench/patrol_logistics.py [--duration 7200] [--policy lookahead] [--jobs 2] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import swarmctl.sim.run as sim  # noqa: E402
from swarmctl.control.decide.loop import IdleLook, IdleWatch  # noqa: E402
from swarmctl.core.energy import PX4_DEFAULTS, RESERVE_PERCENT, landing_percent  # noqa: E402
from swarmctl.core.link_reach import Radios, default_margin_m, range_for_reach_m  # noqa: E402
from swarmctl.mission import parse_mission  # noqa: E402
from swarmctl.world import build_world, deepest_hop, logistics, rotation_gap_s  # noqa: E402

MISSION = REPO / "missions" / "paper_70x70.yaml"
ENDURANCES_S = (300.0, 600.0, 1200.0, 3600.0)
BASES = ({"swap_s": 60.0}, {"swap_s": 120.0}, {"charge_s": 1800.0})
FLEETS = (3, 5, 8)
RULES = ("today", "joint", "surplus", "spread")
LEAVE_PERCENT = 30.0


class GiveUpAnyway(IdleWatch):
    """The rule before issue #27: with nobody up, the run ended once the wait had reached
    `give_up_s`, whoever was on the way back."""

    def nobody(self, now_s: float, ready_in_s: float | None = None) -> IdleLook:
        look = super().nobody(now_s, ready_in_s)
        assert self.since_s is not None
        if ready_in_s is not None and now_s + ready_in_s - self.since_s >= self.give_up_s:
            self.unknown_since_s = self.since_s
            return IdleLook(True, look.first, ready_in_s)
        return look


def keep_the_chapters_reach(data: dict[str, Any]) -> None:
    """More UAVs stack their layers higher: the radio range that keeps the chapter's 12 m of
    reach in the air between the base's mast and the top layer (the 5-UAV mission's own)."""
    c, f = data["comm"], data["flight"]
    r = Radios(c["range_m"], "3d", c["base_antenna_m"], f["altitude_m"], f["layer_spacing_m"], len(data["uavs"]),
               default_margin_m(f["arrive_tolerance_m"]))
    c["range_m"] = max(c["range_m"], range_for_reach_m(r, 12.0))


def leave_percent(endurance_s: float, data: dict[str, Any], far_m: float) -> float:
    """30 %, or the least whole percent above it that lands above the reserve (the mission
    check's own sum: home from the farthest node on the top layer, after a whole round)."""
    f = data["flight"]
    top_m = f["altitude_m"] + (len(data["uavs"]) - 1) * f["layer_spacing_m"]
    home_s = PX4_DEFAULTS.move_s(far_m, f["speed_m_s"]) + PX4_DEFAULTS.landing_s(top_m)
    lands = landing_percent(LEAVE_PERCENT, endurance_s, f["round_timeout_s"], home_s)
    return LEAVE_PERCENT if lands >= RESERVE_PERCENT else float(math.ceil(LEAVE_PERCENT + RESERVE_PERCENT - lands))


def mission_text(endurance_s: float, base: dict[str, float], fleet: int, rule: str) -> str:
    data = yaml.safe_load(MISSION.read_text())
    data["coverage"]["mode"] = "patrol"
    data["uavs"] = [{"id": f"uav{i + 1}", "sysid": i + 1, "url": f"udpin://0.0.0.0:{14540 + i}"} for i in range(fleet)]
    keep_the_chapters_reach(data)
    g = build_world(parse_mission(yaml.safe_dump(data), str(MISSION))).graph
    far_m = float(np.hypot(*(g.xy_m - g.xy_m[g.base]).T).max())
    data["flight"]["battery_leave_percent"] = leave_percent(endurance_s, data, far_m)
    data["fleet"] = {"endurance_s": endurance_s, **base, "rotation": "joint" if rule == "today" else rule}
    return yaml.safe_dump(data)


def run_cell(job: tuple[float, dict[str, float], int, str, float, str]) -> dict[str, Any]:
    endurance_s, base, fleet, rule, duration_s, policy = job
    sim.IdleWatch = GiveUpAnyway if rule == "today" else IdleWatch  # type: ignore[misc]
    m = parse_mission(mission_text(endurance_s, base, fleet, rule), str(MISSION))
    w = build_world(m, 0, policy=policy)
    r = sim.simulate(w, duration_s=duration_s)
    gap_s, waves = rotation_gap_s(m, w.graph)
    lg = logistics(m, w.graph)
    assert lg is not None
    return {"endurance_s": endurance_s, **base, "fleet": fleet, "rule": rule, "auto": lg.rule("auto"),
            "flight_s": round(lg.flight_s, 1), "trip_s": round(lg.trip_s, 1),
            "deepest_hop": deepest_hop(w.graph, fleet), "gap_s": round(gap_s, 1), "waves": waves,
            "leave_percent": m.flight.battery_leave_percent, "reason": r.reason, "mission_s": r.mission_s,
            "idleness_max_s": r.idleness_max_s, "idleness_mean_s": r.idleness_mean_s,
            "empty_sky_s": r.empty_sky_s, "leaves": r.leaves, "rejoins": r.rejoins}


def base_name(base: dict[str, float]) -> str:
    return f"swap {base['swap_s']:g} s" if "swap_s" in base else f"charge {base['charge_s']:g} s"


def cell(r: dict[str, Any], duration_s: float) -> str:
    ended = "" if r["mission_s"] >= duration_s else f" ({r['reason']})"
    return (f"{r['mission_s']:.0f}{ended} / {r['idleness_max_s']:.0f} / {r['idleness_mean_s']:.0f} / "
            f"{r['empty_sky_s']:.0f}")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=7200.0)
    p.add_argument("--policy", default="lookahead", choices=["lookahead", "chapter", "reach"])
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    jobs = [(e, b, n, rule, args.duration, args.policy) for n in FLEETS for e in ENDURANCES_S for b in BASES
            for rule in RULES]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(run_cell, jobs))
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"policy {args.policy}, {args.duration:g} mission s; each cell: mission s flown (why it ended early) / "
          "worst idleness s / mean idleness s / empty sky s")
    print()
    print("| UAVs (deepest hop) | endurance | base | leave % | " + " | ".join(RULES) + " | auto |")
    print("|---|---|---|---|" + "---|" * (len(RULES) + 1))
    by = {(r["fleet"], r["endurance_s"], base_name(r), r["rule"]): r for r in rows}
    for n in FLEETS:
        for e in ENDURANCES_S:
            for b in BASES:
                rs = [by[(n, e, base_name(b), rule)] for rule in RULES]
                auto = rs[0]["auto"]
                print(f"| {n} ({rs[0]['deepest_hop']}) | {e:g} s | {base_name(b)} | {rs[0]['leave_percent']:g} | "
                      + " | ".join(cell(r, args.duration) for r in rs) + f" | {auto} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
