"""The offline twin of the flight controller: the same planner, UAVs that arrive instantly.

Scheduled mission `events` are applied at the start of their round. A UAV that rejoins (or
comes back from a planned leave) reappears at the base station, where it would land and
recharge. Runs end when every node has `min_visits` visits or at the round cap, and then say
`covered: false` — never a silent hang.

Each move is flown along `core.route` at the UAV's own layer, round the boxes too tall for it,
and its length is counted (`distance_m` per round, `flight_distance_m` and `detour_m`, the part
beyond straight lines, per run). Routing only measures: the planner never sees it, so rounds,
chains and counts are exactly those of a run without it. A route between two map nodes always
exists (the radio links joining them cross no box at all), so routing cannot fail here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .core.rounds import RoundPlanner
from .core.route import LayerRouter, Router, path_length_m
from .mission import Event
from .records import area_record, header_record, round_record, sim_summary_record, visit_stats
from .runlog import RunLog
from .world import World

# round_record moved to records.py; listed here so `from swarmctl.sim import round_record` keeps working
__all__ = ["SimResult", "simulate", "round_record"]


JSON_KEYS = ("beta", "seed", "policy", "solver", "rounds", "covered", "max_visits", "avg_visits",
             "comm_cost_mean", "comm_cost_max", "bottleneck_max", "lower_bound")


@dataclass
class SimResult:
    beta: float
    seed: int
    policy: str
    solver: str
    rounds: int
    covered: bool
    max_visits: int
    avg_visits: float
    comm_cost_mean: float
    comm_cost_max: float
    bottleneck_max: float
    lower_bound: int
    solver_fallbacks: int = 0
    flight_distance_m: float = 0.0  # every UAV's routed moves, all rounds
    detour_m: float = 0.0  # flight_distance_m minus the straight lines of the same moves
    comm_costs: list[float] = field(default_factory=list, repr=False)
    counts: list[int] = field(default_factory=list, repr=False)

    def row(self) -> dict[str, Any]:
        """Exactly the `--json` result keys of the issue (scripts read them; extras live in the log)."""
        d = asdict(self)
        return {k: d[k] for k in JSON_KEYS}


def layer_altitudes_m(world: World) -> dict[str, float]:
    """Each UAV's layer above its home: the i-th UAV (mission order) flies altitude_m + i * spacing."""
    f = world.mission.flight
    return {u: f.altitude_m + i * f.layer_spacing_m for i, u in enumerate(world.mission.uav_ids)}


def _move_distances_m(routers: dict[str, LayerRouter], xy_m: NDArray[np.float64],
                      moves: list[tuple[str, int, int]]) -> tuple[float, float]:
    """(routed, straight) metres of the moves (uav, from node, to node), routed in one batch per
    layer router (layers that block the same boxes share one)."""
    groups: dict[int, tuple[LayerRouter, list[tuple[int, int]]]] = {}
    for u, a, b in moves:
        lr = routers[u]
        groups.setdefault(id(lr), (lr, []))[1].append((a, b))
    routed_m = straight_m = 0.0
    for lr, pairs in groups.values():
        starts, goals = xy_m[[a for a, _ in pairs]], xy_m[[b for _, b in pairs]]
        for start, r in zip(starts, lr.routes(starts, goals), strict=True):
            routed_m += path_length_m(start.tolist(), r)
        straight_m += float(np.hypot(*(goals - starts).T).sum())
    return routed_m, straight_m


def simulate(
    world: World,
    *,
    max_rounds: int | None = None,
    log: RunLog | None = None,
    on_round: Callable[[int], None] | None = None,
) -> SimResult:
    mission = world.mission
    cfg = world.planner
    uavs = mission.uav_ids
    planner = RoundPlanner(world.graph, uavs, cfg)
    cap = max_rounds if max_rounds is not None else mission.planner.max_rounds
    base = world.graph.base
    positions = {u: base for u in uavs}
    layers_m = layer_altitudes_m(world)
    router = Router(world.graph, mission.flight.obstacle_clearance_m)
    routers = {u: router.layer(alt_m) for u, alt_m in layers_m.items()}
    xy_m = world.graph.xy_m
    flown_m = straight_total_m = 0.0
    schedule: dict[int, list[Event]] = {}
    for e in mission.events:
        schedule.setdefault(e.round, []).append(e)
    if log is not None:
        log.write(header_record(
            world.graph, policy=cfg.policy, solver=cfg.solver, beta=cfg.beta, normalise=cfg.normalise,
            window=cfg.window_rounds, uavs=list(uavs), mission=mission.name, seed=cfg.seed,
            min_visits=cfg.min_visits, lower_bound=world.lower_bound, mode="simulate",
            obstacle_tops_m=[b.top_m for b in world.graph.boxes], layers_m=layers_m,
            obstacle_clearance_m=mission.flight.obstacle_clearance_m,
            area=area_record(mission.area.bounds_m, mission.area.polygon),
            targets=sorted({t.node for t in cfg.targets}),
            origin={"lat_deg": world.frame.lat_deg, "lon_deg": world.frame.lon_deg,
                    "alt_amsl_m": world.frame.alt_amsl_m},
        ))
    costs: list[float] = []
    bottlenecks: list[float] = []
    fallbacks = 0
    covered = planner.covered()
    while not covered and planner.round < cap:
        for e in schedule.get(planner.round, []):
            if planner.apply_event(e.uav, e.kind, e.rounds, reason="scheduled") and e.kind in ("rejoin",):
                positions[e.uav] = base
        flying = {u: positions[u] for u in uavs if planner.states[u].value in ("active", "busy")}
        plan = planner.plan(flying)
        outcome = planner.commit(plan, dict(plan.assignment))
        moves = [(u, positions[u], n) for u, n in plan.assignment.items() if positions[u] != n]
        round_m, straight_m = _move_distances_m(routers, xy_m, moves)
        flown_m += round_m
        straight_total_m += straight_m
        positions.update(plan.assignment)
        if plan.chain:
            costs.append(plan.comm_cost)
            bottlenecks.append(plan.bottleneck_cost)
        fallbacks += plan.solver == "exact-fallback"
        covered = outcome.covered
        if log is not None:
            log.write(round_record(plan, outcome.visits, list(plan.events) + list(outcome.events),
                                   distance_m=round_m))
        if on_round is not None:
            on_round(planner.round)
    counts = planner.counts.total
    max_visits, avg_visits = visit_stats(counts, planner.counts.targets())
    result = SimResult(
        beta=cfg.beta,
        seed=world.seed_offset,
        policy=cfg.policy,
        solver=cfg.solver,
        rounds=planner.round,
        covered=bool(covered),
        max_visits=max_visits,
        avg_visits=avg_visits,
        comm_cost_mean=round(float(np.mean(costs)), 4) if costs else 0.0,
        comm_cost_max=round(float(np.max(costs)), 4) if costs else 0.0,
        bottleneck_max=round(float(np.max(bottlenecks)), 4) if bottlenecks else 0.0,
        lower_bound=world.lower_bound,
        solver_fallbacks=fallbacks,
        flight_distance_m=round(flown_m, 3),
        detour_m=round(max(flown_m - straight_total_m, 0.0), 3),  # never negative from rounding
        comm_costs=costs,
        counts=counts.tolist(),
    )
    if log is not None:
        log.write(sim_summary_record(result.row(), result.solver_fallbacks, counts, {
            "flight_distance_m": result.flight_distance_m, "detour_m": result.detour_m}))
    return result
