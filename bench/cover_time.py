"""How long `swarmctl simulate MISSION` takes to its end, as a user runs it, in two source trees,
measured in the same run: fresh processes alternating, three of each, medians; with each run's
rounds, policy and mean chain cost from its JSON (issue 25: a default policy that makes a cover
cycle first pays for it before the first round, which no per-round figure shows).

    git archive 777ee19 | tar -x -C /tmp/before_default    # lookahead still the default
    python3 bench/cover_time.py /tmp/before_default . MISSION [MISSION ...]

Prints one JSON line per mission.
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from default_path_speedup import run_in_tree  # the same run in a tree (exit 3, not covered, is a result)

REPEATS = 3


def one(tree: Path, mission: Path) -> tuple[float, dict[str, Any]]:
    t0 = time.perf_counter()
    out = run_in_tree(tree, ["-m", "swarmctl", "simulate", str(mission), "--json", "--no-progress"])
    took = time.perf_counter() - t0
    r = json.loads(out)["results"][0]
    return took, {k: r[k] for k in ("policy", "rounds", "lower_bound", "covered", "comm_cost_mean")}


def main() -> int:
    if len(sys.argv) < 4:
        raise SystemExit(__doc__)
    trees = {"before": Path(sys.argv[1]).resolve(), "after": Path(sys.argv[2]).resolve()}
    for mission in (Path(m).resolve() for m in sys.argv[3:]):
        times: dict[str, list[float]] = {k: [] for k in trees}
        result: dict[str, dict[str, Any]] = {}
        for _ in range(REPEATS):
            for k, tree in trees.items():
                took, result[k] = one(tree, mission)
                times[k].append(took)
        medians = {f"{k}_s": round(statistics.median(v), 2) for k, v in times.items()}
        print(json.dumps({"mission": str(mission), **medians, **result}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
