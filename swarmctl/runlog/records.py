"""The run log's records, built in one place for the offline simulator and for flight.

The log is a file format that scripts and the manual's checks (docs/run-log.md) read: every
function here returns its keys in the order they have always been written, rounded as they have
always been (see runlog.py for the line types). The flight adds its own keys to a round record
(times, positions) and writes its samples and events itself.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from ..core.graph import MapGraph
from ..core.plan_events import PlanEvent
from ..core.rounds import RoundPlan, RoundPlanner

__all__ = [
    "area_record",
    "header_record",
    "round_record",
    "visit_stats",
    "counts_record",
    "sim_summary_record",
    "flight_summary_record",
    "patrol_record",
    "FlightOutcome",
]


def header_record(graph: MapGraph, *, policy: str, solver: str, beta: float, normalise: bool,
                  window: int | None, uavs: list[str], **extra: Any) -> dict[str, Any]:
    """The first line: the settings and the whole map; `extra` keys follow in the caller's order."""
    tails = graph.tails
    return {
        "type": "header",
        "policy": policy,
        "solver": solver,
        "beta": beta,
        "normalise": normalise,
        "window": window,
        "base": graph.base,
        "range_m": graph.range_m,
        "uavs": list(uavs),
        "nodes": [[i, round(float(x), 3), round(float(y), 3)] for i, (x, y) in enumerate(graph.xy_m)],
        "edges": [[int(u), int(v), round(float(c), 6)]
                  for u, v, c in zip(tails, graph.indices, graph.c_comm, strict=True)],
        "obstacles": [[b.x_m, b.y_m, b.width_m, b.height_m] for b in graph.boxes],
        # only maps that have polygon obstacles carry the key, so older logs read as they were
        **({"obstacle_polygons": [{"vertices": [list(v) for v in p.vertices], "top_m": p.top_m}
                                  for p in graph.polygons]} if graph.polygons else {}),
        **extra,
    }


def area_record(bounds_m: tuple[float, float, float, float],
                polygon: Sequence[Sequence[float]] | None) -> list[list[float]]:
    """The area's outline for the header (`area`): the polygon, or the rectangle's four corners."""
    if polygon is not None:
        return [[float(x), float(y)] for x, y in polygon]
    x0, y0, x1, y1 = bounds_m
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def round_record(plan: RoundPlan, visits: tuple[int, ...], events: Sequence[PlanEvent], *,
                 distance_m: float | None = None, extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """One round as planned, with the nodes it counted and the planner's events (their records);
    the simulator adds the distance its UAVs flew this round (`distance_m`), then `extra` (its
    clock, the worst idleness after the round, the batteries)."""
    rec = {
        "type": "round",
        "round": plan.round,
        "master": plan.master,
        "master_node": plan.master_node,
        "chain": list(plan.chain),
        "assignment": dict(plan.assignment),
        "relays": list(plan.relays),
        "spares": list(plan.spares),
        "visits": list(visits),
        "available": list(plan.available),
        "comm_cost": round(plan.comm_cost, 6),
        "total_cost": round(plan.total_cost, 6),
        "bottleneck_cost": round(plan.bottleneck_cost, 6),
        "solver": plan.solver,
        "events": [e.record() for e in events],
    }
    if distance_m is not None:
        rec["distance_m"] = round(distance_m, 3)
    rec.update(extra or {})
    return rec


def visit_stats(counts: npt.NDArray[np.integer[Any]], targets: npt.NDArray[np.bool_]) -> tuple[int, float]:
    """(max_visits, avg_visits) over the coverage target nodes; (0, 0.0) when there are none."""
    if not targets.any():
        return 0, 0.0
    return int(counts[targets].max()), round(float(counts[targets].mean()), 4)


def counts_record(counts: npt.NDArray[np.integer[Any]]) -> dict[str, int]:
    """Visits per node, keyed by the node id as a string (JSON object keys)."""
    return {str(i): int(c) for i, c in enumerate(counts)}


def sim_summary_record(row: Mapping[str, Any], solver_fallbacks: int,
                       counts: npt.NDArray[np.integer[Any]], extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The simulator's last line: its `--json` result row, then the fallbacks and the counts, then
    `extra` (keys added later come last, so readers of the older keys see them where they were)."""
    return {"type": "summary", **row, "solver_fallbacks": solver_fallbacks, "counts": counts_record(counts),
            **(extra or {})}


class FlightOutcome(Protocol):
    """What a flight's summary line reports (control.swarm.RunSummary has these fields)."""

    @property
    def reason(self) -> str: ...
    @property
    def rounds(self) -> int: ...
    @property
    def covered(self) -> bool: ...
    @property
    def max_visits(self) -> int: ...
    @property
    def avg_visits(self) -> float: ...
    @property
    def t_s(self) -> float: ...
    @property
    def landed(self) -> Sequence[str]: ...
    @property
    def not_landed(self) -> Sequence[str]: ...
    @property
    def lost(self) -> Sequence[str]: ...
    @property
    def records_lost(self) -> Sequence[str]: ...


def patrol_record(planner: RoundPlanner) -> dict[str, Any]:
    """The idleness figures of a run (steady state in patrol mode, else the whole run), keyed as
    the simulator's `--json` rows and summary name them."""
    patrol = planner.config.mode == "patrol"
    s = planner.idleness.stats(steady=patrol)
    return {"mode": planner.config.mode, "idleness_mean_rounds": s.mean_rounds, "idleness_max_rounds": s.max_rounds,
            "idleness_max_s": s.max_s, "idleness_mean_s": s.mean_s, "revisit_ok_fraction": s.revisit_ok_fraction,
            "steady_from_round": s.from_round if s.steady else None, "steady_from_s": s.from_s if s.steady else None,
            "leaves": planner.leaves, "rejoins": planner.rejoins}


def flight_summary_record(outcome: FlightOutcome, *, lower_bound: int,
                          counts: npt.NDArray[np.integer[Any]],
                          patrol: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """A flight's last line: how and when it ended, who is down, the final counts, then (keys
    added later come last) the idleness figures (`patrol_record`)."""
    return {"type": "summary", "reason": outcome.reason, "rounds": outcome.rounds, "covered": outcome.covered,
            "max_visits": outcome.max_visits, "avg_visits": outcome.avg_visits, "t_s": round(outcome.t_s, 3),
            "landed": list(outcome.landed), "not_landed": list(outcome.not_landed), "lost": list(outcome.lost),
            "lower_bound": lower_bound, "counts": counts_record(counts)} | (
        {"records_lost": list(outcome.records_lost)} if outcome.records_lost else {}) | dict(patrol or {})
