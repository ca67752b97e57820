"""`swarmctl bench planner`'s end-to-end cases: `swarmctl.sim.simulate` on the default path (a
mission that names no policy and no solver), so that the simulator's own cost per round (moves,
routes, transitions, energy, records) is measured beside the planner's and cannot hide.

Two missions, written here so the bench needs no file: the reference map (missions/paper_70x70.yaml
without its `planner` section, 5 UAVs) and the 1 km x 1 km map at 5 m (38,763 nodes after 100
random 5-30 m boxes, bench/city_round.py's) with 20 UAVs on horizontal links of 12 m.

Per case: one run of `simulate` for 1 + `rounds` rounds; the first (numba's kernels loaded, the
per-map tables built) is left out. A round is the wall time between two `on_round` calls;
its planning part is the time spent in `RoundPlanner.plan` and `RoundPlanner.commit` (wrapped
for the run), the rest is the simulator's own. Medians of both, rest / planning of the medians, and
the means (a few slow rounds show there).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from ..core.rounds import RoundPlanner
from ..sim import simulate
from ..world import parse_world

__all__ = ["SIM_MISSIONS", "mission_text", "run_simulate_case"]

_HEAD = """name: {name}
origin: {{lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}}
area: {{width_m: {side_m}, height_m: {side_m}}}
grid: {{spacing_m: 5}}
base: {{x_m: {base_m}, y_m: {base_m}}}
obstacles:
  random: {{count: {boxes}, min_size_m: 5, max_size_m: {box_max_m}, seed: 0}}
comm: {comm}
coverage: {{beta: 1.0, min_visits: 1}}
flight: {{altitude_m: 10, layer_spacing_m: 2, speed_m_s: 5, arrive_tolerance_m: 1.0, round_timeout_s: 30}}
uavs:
"""
# name -> (side_m, base_m, boxes, box_max_m, comm, uavs)
SIM_MISSIONS: dict[str, tuple[int, float, int, int, str, int]] = {
    "reference": (70, 32.5, 6, 15, "{range_m: 19, base_antenna_m: 9, max_cost: 10, obstacle_penalty: 2, "
                  "penalty_radius_m: 3}", 5),
    "1km": (1000, 502.5, 100, 30, "{link_model: horizontal, range_m: 12, max_cost: 10, obstacle_penalty: 2, "
            "penalty_radius_m: 3}", 20),
}


def mission_text(name: str) -> str:
    """The case's mission file (YAML): no `planner` section, so the defaults plan it."""
    side_m, base_m, boxes, box_max_m, comm, uavs = SIM_MISSIONS[name]
    text = _HEAD.format(name=f"bench-{name}", side_m=side_m, base_m=base_m, boxes=boxes, box_max_m=box_max_m,
                        comm=comm)
    return text + "".join(f'  - {{id: uav{i}, sysid: {i}, url: "udpin://0.0.0.0:{14539 + i}"}}\n'
                          for i in range(1, uavs + 1))


@contextmanager
def _timed(cls: type, names: tuple[str, ...], spent_s: list[float]) -> Iterator[None]:
    """cls's methods `names` wrapped for the block, adding their wall time to spent_s[0]."""
    saved = {n: getattr(cls, n) for n in names}

    def wrap(fn: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                spent_s[0] += time.perf_counter() - t0
        return timed

    try:
        for n, fn in saved.items():
            setattr(cls, n, wrap(fn))
        yield
    finally:
        for n, fn in saved.items():
            setattr(cls, n, fn)


def run_simulate_case(name: str, rounds: int) -> dict[str, Any]:
    """One `simulate` run of the case's mission; planning and the rest in ms a round (medians)."""
    t0 = time.perf_counter()
    world = parse_world(mission_text(name), f"<bench {name}>")
    build_s = time.perf_counter() - t0
    spent_s = [0.0]
    marks: list[tuple[float, float]] = []  # (wall clock, planning so far) at the end of each round

    def on_round(_: int) -> None:
        marks.append((time.perf_counter(), spent_s[0]))

    with _timed(RoundPlanner, ("plan", "commit"), spent_s):
        start = (time.perf_counter(), 0.0)
        result = simulate(world, max_rounds=rounds + 1, on_round=on_round)
    ends = [start, *marks]
    per_round = [(1e3 * (b[0] - a[0]), 1e3 * (b[1] - a[1])) for a, b in zip(ends, ends[1:], strict=False)][1:]
    row: dict[str, Any] = {"case": f"simulate {name}", "nodes": world.graph.n_nodes, "uavs": len(world.mission.uavs),
                           "policy": world.planner.policy, "solver": world.planner.solver,
                           "build_s": round(build_s, 3), "rounds_measured": len(per_round),
                           "covered": result.covered, "round_ms_median": None, "planning_ms_median": None,
                           "rest_ms_median": None}
    if per_round:
        whole = statistics.median(w for w, _ in per_round)
        plan = statistics.median(p for _, p in per_round)
        rest = statistics.median(w - p for w, p in per_round)
        row.update(round_ms_median=round(whole, 3), planning_ms_median=round(plan, 3), rest_ms_median=round(rest, 3),
                   rest_over_planning=round(rest / plan, 3) if plan > 0 else None,
                   planning_ms_mean=round(statistics.fmean(p for _, p in per_round), 3),
                   rest_ms_mean=round(statistics.fmean(w - p for w, p in per_round), 3))
    return row
