"""The planner cases of issue 12, this tree against an older one, measured in the same run.

    git archive 365628d | tar -x -C /tmp/before    # the planner before issue 12
    python3 bench/planner_speedup.py --before /tmp/before [--repeats 3] [--json]

Cases: the reference map (missions/paper_70x70.yaml's map, 169 free nodes, 5 UAVs) and the 1 km
city map (bench/city_round.py's, 38,763 nodes, 20 UAVs), each with the default and the chapter
policy on the exact solver, plus the city map's build. Each measurement runs in a fresh process
of its tree (only core APIs both trees have: build_map_graph, random_boxes, RoundPlanner), the
two trees alternating `--repeats` times, so both see the same machine load; reported are the
medians over the repeats of each process's median plan + commit wall time per round (rounds
1..N of a live coverage run, round 0 left out), and the ratio after / before.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

# Runs inside the measured tree: prints {"build_s": ..., "round_ms": ...}.
PROBE = r"""
import json, statistics, sys, time
from swarmctl.core.geometry import random_boxes
from swarmctl.core.graph import LinearCommModel, build_map_graph
from swarmctl.core.rounds import PlannerConfig, RoundPlanner
side, base, boxes, box_max, uavs, policy, rounds = json.loads(sys.argv[1])
bx = random_boxes(side, side, boxes, 5, box_max, 0, (base, base), clear_radius_m=2.5)
t0 = time.perf_counter()
g = build_map_graph((side, side), 5, (base, base), bx, LinearCommModel(12, 10, 2, 3))
build_s = time.perf_counter() - t0
p = RoundPlanner(g, tuple(f"u{i + 1}" for i in range(uavs)), PlannerConfig(beta=1.0, policy=policy, solver="exact"))
times = []
for r in range(rounds + 1):
    if p.covered():
        break
    t0 = time.perf_counter()
    plan = p.plan()
    p.commit(plan, dict(plan.assignment))
    if r:
        times.append(1e3 * (time.perf_counter() - t0))
print(json.dumps({"build_s": build_s, "round_ms": statistics.median(times), "nodes": g.n_nodes}))
"""

CASES = [  # name, [side_m, base_m, boxes, box_max_m, uavs, policy, rounds]
    ("reference map, lookahead policy", [70, 32.5, 6, 15, 5, "lookahead", 40]),
    ("reference map, chapter policy", [70, 32.5, 6, 15, 5, "chapter", 40]),
    ("1 km map, 20 UAVs, lookahead policy", [1000, 502.5, 100, 30, 20, "lookahead", 20]),
    ("1 km map, 20 UAVs, chapter policy", [1000, 502.5, 100, 30, 20, "chapter", 20]),
]


def probe(tree: Path, args: list[object]) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(tree))
    out = subprocess.run([sys.executable, "-c", PROBE, json.dumps(args)], cwd=tree, env=env, check=True,
                         capture_output=True, text=True, timeout=1800)
    got: dict[str, float] = json.loads(out.stdout)
    return got


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--before", type=Path, required=True, help="source tree of the older planner")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    rows = []
    for name, args in CASES:
        runs: dict[str, list[dict[str, float]]] = {"before": [], "after": []}
        for _ in range(a.repeats):
            runs["before"].append(probe(a.before.resolve(), args))
            runs["after"].append(probe(HERE, args))
        med = {k: {f: statistics.median(r[f] for r in v) for f in ("build_s", "round_ms")} for k, v in runs.items()}
        rows.append({"case": name, "nodes": int(runs["after"][0]["nodes"]),
                     "before_round_ms": round(med["before"]["round_ms"], 3),
                     "after_round_ms": round(med["after"]["round_ms"], 3),
                     "ratio": round(med["after"]["round_ms"] / med["before"]["round_ms"], 4),
                     "before_build_s": round(med["before"]["build_s"], 3),
                     "after_build_s": round(med["after"]["build_s"], 3)})
        r = rows[-1]
        print(f"{name:<36} {r['nodes']:>6} nodes  before {r['before_round_ms']:9.3f} ms  after "
              f"{r['after_round_ms']:8.3f} ms  after/before {r['ratio']:.4f}  build {r['before_build_s']:.2f} s -> "
              f"{r['after_build_s']:.2f} s", file=sys.stderr if a.json else sys.stdout, flush=True)
    if a.json:
        print(json.dumps({"repeats": a.repeats, "cases": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
