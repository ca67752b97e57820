"""What the spare UAVs are worth: the lookahead policy with spares covering (as shipped) against
the same policy with spares parked at the base (its lookahead told they add nothing).

    python3 bench/spares_ablation.py

Prints median rounds to single coverage and mean chain cost over the reference maps (seeds
0-9, beta 1). The parked variant is made by replacing the spare tree's growth in this process
only (no spare is ever grown, so the lookahead counts none and spares() parks them all at the
base); nothing in the package changes.
"""

from __future__ import annotations

import statistics
from pathlib import Path

import swarmctl.core.spares as spares
from swarmctl.mission import load_mission
from swarmctl.sim import simulate
from swarmctl.world import build_world

MISSION = Path(__file__).resolve().parents[1] / "missions" / "paper_70x70.yaml"


def sweep(label: str) -> float:
    m = load_mission(MISSION)
    runs = [simulate(build_world(m, s, beta=1.0, policy="lookahead"), max_rounds=2000) for s in range(10)]
    rounds = statistics.median(r.rounds for r in runs)
    cost = statistics.median(r.comm_cost_mean for r in runs)
    print(f"{label:<34} median rounds {rounds:6.1f}  covered {sum(r.covered for r in runs)}/10  "
          f"chain cost mean {cost:.2f}")
    return rounds


if __name__ == "__main__":
    covering = sweep("spares cover (shipped)")
    spares.SpareGrower.grow = lambda self, occupied, n: []  # type: ignore[method-assign]
    parked = sweep("spares park at the base")
    print(f"parked / covering rounds: {parked / covering:.2f}x")
