"""How long a round's plan holds the round loop when the pool changes size: `reach` (the cover
cycle made inside the round) against `reach-ahead` (made in a worker thread, core/policy_reach_ahead.py).

    python3 bench/cycle_stall.py [--families corner-open edge-corridor ...] [--seeds 0-2] [--round-s 3]

Each map of the family file: the planner plans and commits 3 rounds with every UAV, one UAV
leaves, and the next AHEAD_ROUNDS + 2 rounds are planned; the figures are the first round's
`plan()` and the longest single `plan()` after the leave, in wall seconds. A flight flies
between two plans (seconds: one move of a grid spacing at the least, then the settle; the
simulator's rounds of the reference mission take 5.7 mission seconds each) and takes off between
making the planner and its first plan: for reach-ahead, whose worker computes meanwhile, the
bench waits --round-s wall seconds at those times (before the first plan and before each plan up
to the cycle's due round); `reach` computes in the round, so waiting changes nothing for it and
it does not wait. Prints one line per map and the worst per policy.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from swarmctl.bench.coverage import FAMILIES, family_mission, load_families
from swarmctl.control.cycle_jobs import ThreadJobs
from swarmctl.core.policy_reach_ahead import AHEAD_ROUNDS
from swarmctl.core.rounds import PlannerConfig, RoundPlanner
from swarmctl.sim.seeds import parse_seeds
from swarmctl.world import build_world


def stall_s(family: dict[str, Any], seed: int, policy: str, round_s: float) -> tuple[float, float]:
    """(the first round's plan, the longest plan after the leave), wall seconds."""
    m = family_mission(family, seed)
    g = build_world(m, 0).graph
    flies = policy == "reach-ahead"
    # as a flight makes it (control.swarm): reach-ahead's cycles on a worker thread
    p = RoundPlanner(g, tuple(m.uav_ids), PlannerConfig(policy=policy, seed=seed), jobs=ThreadJobs() if flies else None)
    if flies:
        time.sleep(round_s)  # the take-off
    first = 0.0
    longest = 0.0
    for r in range(3 + AHEAD_ROUNDS + 2):
        if flies and 0 < r <= 3 + AHEAD_ROUNDS:
            time.sleep(round_s)  # the round before this one is flown
        if r == 3:
            p.apply_event(m.uav_ids[1], "leave")
        t0 = time.perf_counter()
        plan = p.plan()
        took = time.perf_counter() - t0
        if r == 0:
            first = took
        elif r >= 3:
            longest = max(longest, took)
        p.commit(plan, dict(plan.assignment))
    return first, longest


def main() -> int:
    fams = {f["name"]: f for f in load_families(FAMILIES)}
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--families", nargs="+", default=list(fams))
    ap.add_argument("--seeds", default="0-2")
    ap.add_argument("--round-s", type=float, default=3.0, help="wall seconds of a flight's round and take-off")
    args = ap.parse_args()
    worst = {"reach": 0.0, "reach-ahead": 0.0}
    print(f"{'map':<22}{'policy':<13}{'first round s':>14}{'after leave s':>15}")
    for name in args.families:
        for s in parse_seeds(args.seeds):
            for pol in worst:
                first, after = stall_s(fams[name], s, pol, args.round_s)
                worst[pol] = max(worst[pol], after)
                print(f"{name + '-s' + str(s):<22}{pol:<13}{first:>14.3f}{after:>15.3f}", flush=True)
    for pol, w in worst.items():
        print(f"worst plan after a leave, {pol}: {w:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
