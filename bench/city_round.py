"""Planner time per round on a city-scale map: 1 km x 1 km at 5 m (38,763 free nodes after 100
random 5-30 m obstacles), 20 UAVs, both policies on the exact solver.

    python3 bench/city_round.py

Dual ascent is left out on purpose: at this size one solve can take minutes (bench_chain.py).
"""

from __future__ import annotations

import time
from pathlib import Path

import yaml

from swarmctl.core.rounds import RoundPlanner
from swarmctl.mission import parse_mission
from swarmctl.world import build_world

MISSION = Path(__file__).resolve().parents[1] / "missions" / "paper_70x70.yaml"


def main(rounds: int = 5) -> None:
    data = yaml.safe_load(MISSION.read_text())
    data["area"] = {"width_m": 1000, "height_m": 1000}
    data["base"] = {"x_m": 502.5, "y_m": 502.5}
    data["obstacles"] = {"random": {"count": 100, "min_size_m": 5, "max_size_m": 30, "seed": 0}}
    data["uavs"] = [{"id": f"u{i}", "sysid": i + 1, "url": f"udpin://0.0.0.0:{15000 + i}"} for i in range(20)]
    data["flight"]["layer_spacing_m"] = 1
    for policy in ("default", "chapter"):
        data["planner"] = {"policy": policy, "solver": "exact", "seed": 0}
        mission = parse_mission(yaml.safe_dump(data), "city")
        t0 = time.perf_counter()
        world = build_world(mission)
        built_s = time.perf_counter() - t0
        planner = RoundPlanner(world.graph, mission.uav_ids, world.planner)
        positions = {u: world.graph.base for u in mission.uav_ids}
        t0 = time.perf_counter()
        for _ in range(rounds):
            plan = planner.plan(positions)
            planner.commit(plan, dict(plan.assignment))
            positions.update(plan.assignment)
        per_round_s = (time.perf_counter() - t0) / rounds
        print(f"{policy:<8} nodes {world.graph.n_nodes}  edges {world.graph.n_edges}  "
              f"build {built_s:.2f} s  plan+commit {per_round_s:.3f} s/round")


if __name__ == "__main__":
    main()
