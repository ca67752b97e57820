"""A mission made concrete: its map graph, local frame, targets and planner settings.

This is the one place that turns the mission's YAML vocabulary into the core's plain
parameters, so the core never imports the mission models.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .core.geometry import Box, random_boxes
from .core.graph import LinearCommModel, MapGraph, build_map_graph, tether_lower_bound
from .core.rounds import PlannerConfig, TargetSpec
from .geo import LocalFrame
from .mission import Mission

__all__ = ["World", "MapBuildError", "build_world"]


class MapBuildError(ValueError):
    """The mission (with this seed offset) gives no usable map: bad input, not a crash."""


@dataclass(frozen=True)
class World:
    mission: Mission
    graph: MapGraph
    frame: LocalFrame
    planner: PlannerConfig
    seed_offset: int

    @property
    def lower_bound(self) -> int:
        k = len(self.mission.uavs)
        hops = self.graph.hop_from_base
        # nodes beyond k hops can never be covered and are not coverage targets
        return tether_lower_bound(hops[hops <= k], k, self.planner.min_visits)


def mission_boxes(mission: Mission, seed_offset: int = 0) -> tuple[Box, ...]:
    fixed = tuple(Box(b.x_m, b.y_m, b.width_m, b.height_m) for b in mission.obstacles.boxes)
    r = mission.obstacles.random
    if r is None or r.count == 0:
        return fixed
    min_x, min_y, max_x, max_y = mission.area.bounds_m
    rand = random_boxes(
        max_x - min_x, max_y - min_y, r.count, r.min_size_m, r.max_size_m, r.seed + seed_offset,
        (mission.base.x_m - min_x, mission.base.y_m - min_y),
        clear_radius_m=mission.grid.spacing_m / 2,  # keep the base's own node free
    )
    return fixed + tuple(Box(b.x_m + min_x, b.y_m + min_y, b.width_m, b.height_m) for b in rand)


def build_world(
    mission: Mission,
    seed_offset: int = 0,
    *,
    beta: float | None = None,
    policy: str | None = None,
    solver: str | None = None,
    min_visits: int | None = None,
    timed_targets: bool = False,
) -> World:
    """Build the map for `mission`; a seed offset shifts both the random obstacles and the planner.

    The offline simulator turns a target's task_s into rounds; a flight (`timed_targets`)
    times the task on its clock instead, so the planner holds the UAV until it is freed."""
    area = (mission.area.width_m, mission.area.height_m) if mission.area.polygon is None else mission.area.polygon
    c = mission.comm
    model = LinearCommModel(c.range_m, c.max_cost, c.obstacle_penalty, c.penalty_radius_m, c.penalty_reference)
    try:
        graph = build_map_graph(
            area, mission.grid.spacing_m, (mission.base.x_m, mission.base.y_m),
            mission_boxes(mission, seed_offset), model,
        )
    except ValueError as exc:
        raise MapBuildError(f"seed offset {seed_offset}: {exc}") from exc
    p = mission.planner
    targets = tuple(
        TargetSpec(graph.nearest_node(t.x_m, t.y_m),
                   None if timed_targets else max(1, math.ceil(t.task_s / p.sim_round_s)))
        for t in mission.targets
    )
    cfg = PlannerConfig(
        beta=mission.coverage.beta if beta is None else beta,
        policy=p.policy if policy is None else policy,
        solver=p.solver if solver is None else solver,
        seed=p.seed + seed_offset,
        min_visits=mission.coverage.min_visits if min_visits is None else min_visits,
        normalise=mission.coverage.normalise,
        window_rounds=mission.coverage.window_rounds,
        targets=targets,
    )
    o = mission.origin
    return World(mission, graph, LocalFrame(o.lat_deg, o.lon_deg, o.alt_amsl_m), cfg, seed_offset)
