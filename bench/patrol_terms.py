"""Which coverage term keeps a long patrol's idleness lowest? (issue #13; the chapter's remark:
counts grow without bound in long-term operation; normalise them, or count in a window.)

Patrols the reference map (`missions/paper_70x70.yaml`, seeds = maps) with the lookahead policy,
no batteries (only the term differs), for a fixed number of rounds, once per term:

  counts           the visit counts, as in visits mode (c_cov = beta * count; the policy chases
                   the least-visited band)
  normalise        counts less their minimum in c_cov (the policy reads the same counts)
  window-W         c_cov counts only the last W rounds
  idleness-L       staleness levels (core.patrol, L levels) for both the policy and c_cov

and prints, per term, the median and worst over the maps of the steady-state worst idleness in
rounds divided by the map's single-coverage tether bound, and the median mean idleness.

    python3 bench/patrol_terms.py --seeds 0-9 --rounds 600 [--json] [--jobs 2]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from swarmctl.mission import load_mission  # noqa: E402
from swarmctl.sim import simulate  # noqa: E402
from swarmctl.sim.seeds import parse_seeds  # noqa: E402
from swarmctl.world import build_world  # noqa: E402

TERMS: dict[str, dict[str, object]] = {
    "counts": {"patrol_term": "counts"},
    "normalise": {"patrol_term": "counts", "normalise": True},
    "window-40": {"patrol_term": "counts", "window_rounds": 40},
    "window-100": {"patrol_term": "counts", "window_rounds": 100},
    "idleness-2": {"patrol_term": "idleness", "patrol_levels": 2},
    "idleness-4": {"patrol_term": "idleness", "patrol_levels": 4},
    "idleness-8": {"patrol_term": "idleness", "patrol_levels": 8},
    "idleness-16": {"patrol_term": "idleness", "patrol_levels": 16},
    "idleness-32": {"patrol_term": "idleness", "patrol_levels": 32},
    "idleness-64": {"patrol_term": "idleness", "patrol_levels": 64},
    "idleness-256": {"patrol_term": "idleness", "patrol_levels": 256},
}


def one(mission_path: str, seed: int, term: str, rounds: int, beta: float) -> dict[str, object]:
    m = load_mission(mission_path)
    w = build_world(m, seed, beta=beta, policy="lookahead")
    w = replace(w, planner=replace(w.planner, mode="patrol", **TERMS[term]))  # type: ignore[arg-type]
    r = simulate(w, max_rounds=rounds)
    return {"term": term, "seed": seed, "lower_bound": r.lower_bound, "rounds": r.rounds,
            "idleness_max_rounds": r.idleness_max_rounds, "idleness_mean_rounds": r.idleness_mean_rounds,
            "ratio": round(r.idleness_max_rounds / r.lower_bound, 4), "steady_from_round": r.steady_from_round}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--mission", default=str(REPO / "missions" / "paper_70x70.yaml"))
    p.add_argument("--seeds", default="0-9")
    p.add_argument("--rounds", type=int, default=600)
    p.add_argument("--beta", type=float, default=1.0)
    p.add_argument("--terms", nargs="+", default=list(TERMS), choices=list(TERMS))
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    tasks = [(a.mission, s, t, a.rounds, a.beta) for t in a.terms for s in parse_seeds(a.seeds)]
    if a.jobs > 1:
        with ProcessPoolExecutor(a.jobs) as pool:
            rows = list(pool.map(one, *zip(*tasks, strict=True)))
    else:
        rows = [one(*t) for t in tasks]
    table = []
    for t in a.terms:
        rs = [r for r in rows if r["term"] == t]
        ratios = [float(r["ratio"]) for r in rs]  # type: ignore[arg-type]
        table.append({"term": t, "maps": len(rs), "worst_idleness_ratio_median": round(statistics.median(ratios), 3),
                      "worst_idleness_ratio_max": round(max(ratios), 3),
                      "mean_idleness_rounds_median": round(statistics.median(
                          float(r["idleness_mean_rounds"]) for r in rs), 2)})  # type: ignore[arg-type]
    if a.json:
        print(json.dumps({"runs": rows, "terms": table}, indent=1))
        return 0
    print(f"{'term':>12} {'maps':>5} {'worst/bound med':>16} {'worst/bound max':>16} {'mean idle (rounds)':>19}")
    for r in table:
        print(f"{r['term']:>12} {r['maps']:>5} {r['worst_idleness_ratio_median']:>16.3f} "
              f"{r['worst_idleness_ratio_max']:>16.3f} {r['mean_idleness_rounds_median']:>19.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
