"""The offline twin of the flight controller: the same planner, UAVs that arrive instantly.

Scheduled mission `events` are applied at the start of their round. A UAV that rejoins (or
comes back from a planned leave) reappears at the base station, where it would land and
recharge. Runs end when every node has `min_visits` visits or at the round cap, and then say
`covered: false` — never a silent hang.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .core.rounds import RoundPlanner
from .mission import Event
from .records import header_record, round_record, sim_summary_record, visit_stats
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
    comm_costs: list[float] = field(default_factory=list, repr=False)
    counts: list[int] = field(default_factory=list, repr=False)

    def row(self) -> dict[str, Any]:
        """Exactly the `--json` result keys of the issue (scripts read them; extras live in the log)."""
        d = asdict(self)
        return {k: d[k] for k in JSON_KEYS}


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
    schedule: dict[int, list[Event]] = {}
    for e in mission.events:
        schedule.setdefault(e.round, []).append(e)
    if log is not None:
        log.write(header_record(
            world.graph, policy=cfg.policy, solver=cfg.solver, beta=cfg.beta, normalise=cfg.normalise,
            window=cfg.window_rounds, uavs=list(uavs), mission=mission.name, seed=cfg.seed,
            min_visits=cfg.min_visits, lower_bound=world.lower_bound, mode="simulate",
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
        positions.update(plan.assignment)
        if plan.chain:
            costs.append(plan.comm_cost)
            bottlenecks.append(plan.bottleneck_cost)
        fallbacks += plan.solver == "exact-fallback"
        covered = outcome.covered
        if log is not None:
            log.write(round_record(plan, outcome.visits, list(plan.events) + list(outcome.events)))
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
        comm_costs=costs,
        counts=counts.tolist(),
    )
    if log is not None:
        log.write(sim_summary_record(result.row(), result.solver_fallbacks, counts))
    return result
