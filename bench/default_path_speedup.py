"""Issue 25's dual-ascent cases, this tree against an older one, measured in the same run.

    git archive 865ee32 | tar -x -C /tmp/before    # main before issue 25's dual ascent work
    python3 bench/default_path_speedup.py --before /tmp/before [--repeats 3] [--json]

Three measurements, each in fresh processes of the two trees, alternating `--repeats` times so
both see the same load; medians over the repeats, and after / before:

- `cli`: `swarmctl simulate MISSION --max-rounds N` timed from outside as a user runs it,
  (T(long) - T(short)) / (long - short) a round: the 1 km map (38,763 nodes, 20 UAVs) and the
  reference map, both with no policy or solver named (swarmctl/bench/planner_simulate.py's
  missions), and missions/paper_70x70.yaml as written (chapter policy, dual ascent). On the
  reference map a round is below the noise of starting a process: read `split` there.
- `split`: `bench planner`'s end-to-end case (planner_simulate.run_simulate_case, this tree's
  file run inside either tree): planning (plan + commit) and the simulator's own rest, ms a round.
- `planner`: `bench planner`'s run_case, plan + commit ms a round (median of 20 rounds), on the
  reference map (5 UAVs) and the 1 km map (20 UAVs), both policies and both solvers (the older
  tree's bench skipped dual ascent beyond 2,500 nodes; the cap is lifted for this).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parents[1]
SPLIT_FILE = HERE / "swarmctl" / "bench" / "planner_simulate.py"
PAPER = HERE / "missions" / "paper_70x70.yaml"

# Runs inside the measured tree: this tree's planner_simulate.py as that tree's module.
SPLIT_PROBE = r"""
import importlib.util, json, sys
spec = importlib.util.spec_from_file_location("swarmctl.bench.planner_simulate", sys.argv[1])
ps = importlib.util.module_from_spec(spec)
sys.modules[spec.name] = ps
spec.loader.exec_module(ps)
name, rounds, mission = sys.argv[2], int(sys.argv[3]), sys.argv[4]
if mission:
    text = open(mission).read()
    ps.mission_text = lambda _: text
print(json.dumps(ps.run_simulate_case(name, rounds)))
"""

PLANNER_PROBE = r"""
import json, sys
from swarmctl.bench import planner as b
b.DUAL_ASCENT_MAX_NODES = 10**9
rows = []
for n, u in ((196, 5), (40_000, 20)):
    built = b.build_map(n, 12.0)
    for policy in ("lookahead", "chapter"):
        for solver in ("exact", "dual-ascent"):
            rows.append([n, u, policy, solver, b.run_case(built, None, u, policy, solver, 20, 0)["round_ms_median"]])
print(json.dumps(rows))
"""


def run_in_tree(tree: Path, argv: list[str]) -> str:
    """`python3 ARGV` with `tree` first on the path, from a scratch folder; its stdout."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    done = subprocess.run([sys.executable, *argv], env=env, cwd=tempfile.gettempdir(), capture_output=True, text=True)
    if done.returncode not in (0, 3):  # 3: simulate's "not covered", which a round cap means here
        raise SystemExit(f"{tree}: {' '.join(argv)} failed:\n{done.stderr}")
    return done.stdout


def _cli_ms(tree: Path, mission: Path, short: int, long: int) -> float:
    times = []
    for n in (short, long):
        t0 = time.perf_counter()
        run_in_tree(tree, ["-m", "swarmctl", "simulate", str(mission), "--max-rounds", str(n), "--json",
                           "--no-progress"])
        times.append(time.perf_counter() - t0)
    return 1e3 * (times[1] - times[0]) / (long - short)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before", type=Path, required=True, help="a source tree of the code before")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    sys.path.insert(0, str(HERE))
    from swarmctl.bench.planner_simulate import mission_text

    trees = {"before": args.before.resolve(), "after": HERE}
    out: dict[str, Any] = {"cli": [], "split": [], "planner": []}
    with tempfile.TemporaryDirectory() as tmp:
        missions = {}
        for name in ("1km", "reference"):
            missions[name] = Path(tmp) / f"{name}.yaml"
            missions[name].write_text(mission_text(name))
        cli_cases = [("1 km map, default path", missions["1km"], 5, 25),
                     ("reference map, default path", missions["reference"], 5, 40),
                     ("missions/paper_70x70.yaml (chapter, dual ascent)", PAPER, 5, 125)]
        for label, mission, short, long in cli_cases:
            got: dict[str, list[float]] = {k: [] for k in trees}
            for _ in range(args.repeats):
                for k, t in trees.items():
                    got[k].append(_cli_ms(t, mission, short, long))
            med = {k: statistics.median(v) for k, v in got.items()}
            out["cli"].append({"case": label, "rounds": [short, long],
                               **{f"{k}_ms": round(v, 3) for k, v in med.items()},
                               "after_over_before": round(med["after"] / med["before"], 4)})
        split_cases = [("reference", 40, ""), ("reference", 120, str(PAPER)), ("1km", 20, "")]
        for name, rounds, mission in split_cases:
            rows: dict[str, list[dict[str, Any]]] = {k: [] for k in trees}
            for _ in range(args.repeats):
                for k, t in trees.items():
                    argv = ["-c", SPLIT_PROBE, str(SPLIT_FILE), name, str(rounds), mission]
                    rows[k].append(json.loads(run_in_tree(t, argv)))
            for k, rs in rows.items():
                out["split"].append({"case": name if not mission else "missions/paper_70x70.yaml", "tree": k,
                                     "policy": rs[0]["policy"], "solver": rs[0]["solver"],
                                     **{key: round(statistics.median(r[key] for r in rs), 3)
                                        for key in ("round_ms_median", "planning_ms_median", "rest_ms_median",
                                                    "planning_ms_mean", "rest_ms_mean")}})
    per_tree: dict[str, list[list[list[Any]]]] = {k: [] for k in trees}
    for _ in range(args.repeats):
        for k, t in trees.items():
            per_tree[k].append(json.loads(run_in_tree(t, ["-c", PLANNER_PROBE])))
    for i, row in enumerate(per_tree["after"][0]):
        med = {k: statistics.median(rep[i][4] for rep in reps) for k, reps in per_tree.items()}
        out["planner"].append({"nodes": row[0], "uavs": row[1], "policy": row[2], "solver": row[3],
                               "before_ms": med["before"], "after_ms": med["after"],
                               "after_over_before": round(med["after"] / med["before"], 4)})
    if args.json:
        print(json.dumps(out, indent=1))
    else:
        for r in out["cli"]:
            print(f"cli   {r['case']:<50} before {r['before_ms']:9.3f}  after {r['after_ms']:8.3f} ms/round  "
                  f"after/before {r['after_over_before']:.4f}")
        for r in out["split"]:
            print(f"split {r['case']:<28} {r['tree']:<6} {r['policy']}/{r['solver']}: round {r['round_ms_median']:.3f}"
                  f"  planning {r['planning_ms_median']:.3f}  rest {r['rest_ms_median']:.3f} ms (means: planning "
                  f"{r['planning_ms_mean']:.3f}, rest {r['rest_ms_mean']:.3f})")
        for r in out["planner"]:
            print(f"plan  {r['nodes']:>6} nodes {r['uavs']:>3} UAVs {r['policy']:<8} {r['solver']:<12} before "
                  f"{r['before_ms']:9.3f}  after {r['after_ms']:8.3f} ms/round  "
                  f"after/before {r['after_over_before']:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
