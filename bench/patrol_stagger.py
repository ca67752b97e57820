"""Does staggering the battery leaves help a patrol? (issue #13: batteries that start full all reach
the leave threshold together, and the whole swarm rotates through the base at once.)

Simulates a patrol mission with batteries (seeds = maps) once per spread s: UAV i of the n with
a battery (in id order) takes its *first* leave at `battery_leave_percent` + s * i / (n - 1),
then follows the plain rule (`core.energy.must_leave`), so the swarm's trips stay spread out in
time. s = 0 is the rule as it is. The stagger is patched into `core.rotation.Rotation.due_home`
for the measurement only: it is not a mission option (it measured worse; docs/patrol.md).
Prints, per spread, the median and worst over the maps of the steady-state worst idleness in
rounds over the map's single-coverage tether bound.

    python3 bench/patrol_stagger.py missions/patrol_70x70.yaml --seeds 0-4 [--spreads 0 20 40 60] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from swarmctl.core import rotation  # noqa: E402
from swarmctl.core.energy import must_leave  # noqa: E402
from swarmctl.mission import load_mission  # noqa: E402
from swarmctl.sim import simulate  # noqa: E402
from swarmctl.sim.seeds import parse_seeds  # noqa: E402
from swarmctl.world import build_world  # noqa: E402

PLAIN_DUE_HOME = rotation.Rotation.due_home


def staggered(spread_percent: float):  # type: ignore[no-untyped-def]
    first_done: set[str] = set()

    def due_home(self: rotation.Rotation, pool: list[str], now_s: float = 0.0) -> list[str]:
        ids = sorted(self.endurance_s)
        out = []
        for u in pool:
            if u in self.trips:
                continue
            extra = 0.0 if u in first_done else spread_percent * ids.index(u) / max(len(ids) - 1, 1)
            if must_leave(self.percent(u), self.leave_percent + extra):
                first_done.add(u)
                out.append(u)
        return out

    return due_home


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("mission", type=Path)
    p.add_argument("--seeds", default="0-4")
    p.add_argument("--spreads", type=float, nargs="+", default=[0.0, 20.0, 40.0, 60.0])
    p.add_argument("--policy", default="reach", choices=["lookahead", "chapter", "reach"])
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    mission = load_mission(args.mission)
    rows = []
    for spread in args.spreads:
        ratios, worst_s = [], []
        for seed in parse_seeds(args.seeds):
            rotation.Rotation.due_home = staggered(spread) if spread > 0 else PLAIN_DUE_HOME  # type: ignore[method-assign]
            r = simulate(build_world(mission, seed, policy=args.policy))
            ratios.append(r.idleness_max_rounds / r.lower_bound)
            worst_s.append(r.idleness_max_s)
        rows.append({"spread_percent": spread, "ratio_median": round(statistics.median(ratios), 3),
                     "ratio_max": round(max(ratios), 3), "idleness_max_s_median": round(statistics.median(worst_s), 1)})
        if not args.json:
            row = rows[-1]
            print(f"spread {spread:5.1f} %  worst idleness / bound: median {row['ratio_median']:.2f}, "
                  f"max {row['ratio_max']:.2f}  (median {row['idleness_max_s_median']:.0f} s)", flush=True)
    rotation.Rotation.due_home = PLAIN_DUE_HOME  # type: ignore[method-assign]
    if args.json:
        print(json.dumps({"policy": args.policy, "mission": str(args.mission), "spreads": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
