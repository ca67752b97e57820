"""Golden runs of the round planner: what it planned, round by round, on fixed maps and seeds.

The fixture tests/data/planner_golden.json was written by this module from the planner as it was
before the performance work of issue 12 (commit 365628d); tests/core/test_planner_golden.py
replays every case and demands the same rounds, bit for bit. Regenerate it only when a change
of behaviour is intended, and say so in the commit:

    python3 -m tests.core.golden_planner --write   (from the repository root)

Cases added later are recorded from the planner of their day, before the change they guard,
without touching the recorded ones (`ADDED` names the commit they were recorded from):

    python3 -m tests.core.golden_planner --add

Each round is recorded as its chain in clear plus a digest of everything else the planner
decided: master, master node, assignment, spares, solver, the three costs (exact floats), the
plan's and the outcome's events, the nodes counted and the whole visit-count vector after the
commit. The first rounds of a case are also kept in full, to show what differs.

Cases cover both policies and both solvers, beta 0 and > 0, normalised and windowed counts,
patrol (min_visits 2), targets with tasks, UAVs lost, leaving, rejoining and busy, operator
targets and master choices, rounds in which not every UAV arrives, and maps from the
reference 196 nodes up to the 1 km city map with 20 and 50 UAVs.
"""

from __future__ import annotations

import hashlib
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from swarmctl.core.geometry import random_boxes
from swarmctl.core.graph import LinearCommModel, MapGraph, build_map_graph
from swarmctl.core.rounds import PlannerConfig, RoundPlan, RoundPlanner, TargetSpec

FIXTURE = Path(__file__).resolve().parents[1] / "data" / "planner_golden.json"
FULL_ROUNDS = 3  # rounds kept in full per case (the rest as chain + digest)


@dataclass(frozen=True)
class MapSpec:
    """A square-ish map as the missions build it: grid, base, seeded random boxes, linear comm."""

    width_m: float
    height_m: float
    spacing_m: float
    base_xy_m: tuple[float, float]
    boxes: int
    box_min_m: float
    box_max_m: float
    box_seed: int
    range_m: float

    def build(self) -> MapGraph:
        boxes = random_boxes(self.width_m, self.height_m, self.boxes, self.box_min_m, self.box_max_m,
                             self.box_seed, self.base_xy_m, clear_radius_m=self.spacing_m / 2)
        model = LinearCommModel(self.range_m, 10.0, 2.0, 3.0)
        return build_map_graph((self.width_m, self.height_m), self.spacing_m, self.base_xy_m, boxes, model)


# missions/paper_70x70.yaml (seed offset 0 and 3)
PAPER = MapSpec(70, 70, 5, (32.5, 32.5), 6, 5, 15, 0, 12)
PAPER3 = MapSpec(70, 70, 5, (32.5, 32.5), 6, 5, 15, 3, 12)
# 2,500 nodes, both ranges of the bench
MID12 = MapSpec(250, 250, 5, (127.5, 127.5), 20, 5, 20, 1, 12)
MID25 = MapSpec(250, 250, 5, (127.5, 127.5), 20, 5, 20, 1, 25)
# 10,000 nodes
BIG = MapSpec(500, 500, 5, (252.5, 252.5), 40, 5, 25, 2, 12)
# bench/city_round.py: 1 km at 5 m, 100 boxes (38,763 nodes)
CITY = MapSpec(1000, 1000, 5, (502.5, 502.5), 100, 5, 30, 0, 12)


@dataclass(frozen=True)
class Case:
    name: str
    map: MapSpec
    uavs: int
    config: PlannerConfig
    rounds: int  # cap; a case also ends at coverage
    # round -> [(call, args)]: ("event", uav, kind, rounds) / ("target", node) / ("master", uav)
    script: dict[int, list[tuple[Any, ...]]] = field(default_factory=dict)
    miss_every: int = 0  # every n-th round the last UAV of the assignment does not arrive


def _uav_ids(n: int) -> tuple[str, ...]:
    return tuple(f"u{i + 1}" for i in range(n))


EVENTS: dict[int, list[tuple[Any, ...]]] = {
    3: [("event", "u3", "missing", None)],
    6: [("event", "u2", "busy", 3), ("event", "u4", "busy", None)],
    9: [("event", "u3", "rejoin", None), ("target", 150)],
    11: [("event", "u4", "free", None), ("event", "u5", "leave", None)],
    14: [("master", "u4"), ("event", "u1", "missing", None)],
    18: [("event", "u5", "rejoin", None), ("event", "u1", "rejoin", None), ("target", 5)],
    22: [("event", "u2", "leave", None), ("event", "u2", "rejoin", None), ("event", "u3", "free", None)],
}


def cases() -> list[Case]:
    out: list[Case] = []
    # the fixture names the cases as they were recorded, when `lookahead` was called `default`
    for name, policy in (("default", "lookahead"), ("chapter", "chapter")):
        for solver in ("exact", "dual-ascent"):
            for beta in (0.0, 1.0):
                out.append(Case(f"paper-{name}-{solver}-b{beta:g}", PAPER, 5,
                                PlannerConfig(beta=beta, policy=policy, solver=solver, seed=0), 400))
        out.append(Case(f"paper3-{name}-exact-b0.5", PAPER3, 5,
                        PlannerConfig(beta=0.5, policy=policy, solver="exact", seed=3), 400))
        out.append(Case(f"paper-{name}-patrol", PAPER, 5,
                        PlannerConfig(beta=1.0, policy=policy, solver="exact", seed=1, min_visits=2), 500))
        out.append(Case(f"paper-{name}-normalise", PAPER, 5,
                        PlannerConfig(beta=2.0, policy=policy, solver="exact", seed=2, normalise=True), 150))
        out.append(Case(f"paper-{name}-window", PAPER, 5,
                        PlannerConfig(beta=1.0, policy=policy, solver="dual-ascent", seed=4, window_rounds=7), 150))
        targets = (TargetSpec(40, 2, 20.0), TargetSpec(120, None, 0.0), TargetSpec(77, 1, 5.0))
        for solver in ("exact", "dual-ascent"):
            out.append(Case(f"paper-{name}-{solver}-events", PAPER, 5,
                            PlannerConfig(beta=1.0, policy=policy, solver=solver, seed=5, targets=targets),
                            120, EVENTS, miss_every=5))
        out.append(Case(f"mid12-{name}", MID12, 20, PlannerConfig(beta=1.0, policy=policy, solver="exact"), 40))
        out.append(Case(f"mid25-{name}", MID25, 20, PlannerConfig(beta=1.0, policy=policy, solver="exact",
                                                                   seed=7), 40))
        out.append(Case(f"mid12-{name}-5uav-dual", MID12, 5,
                        PlannerConfig(beta=1.0, policy=policy, solver="dual-ascent", seed=8), 30))
        out.append(Case(f"big-{name}-50uav", BIG, 50, PlannerConfig(beta=1.0, policy=policy, solver="exact",
                                                                     seed=9), 12, miss_every=4))
        out.append(Case(f"city-{name}-20uav", CITY, 20, PlannerConfig(beta=1.0, policy=policy, solver="exact"),
                        12))
        # issue 25 (dual ascent compiled): the default solver on every map size
        out.append(Case(f"paper3-{name}-dual-b0.5", PAPER3, 5,
                        PlannerConfig(beta=0.5, policy=policy, solver="dual-ascent", seed=3), 400))
        out.append(Case(f"mid25-{name}-dual", MID25, 20, PlannerConfig(beta=1.0, policy=policy, seed=7), 40))
        out.append(Case(f"big-{name}-50uav-dual", BIG, 50, PlannerConfig(beta=1.0, policy=policy, seed=9), 12,
                        miss_every=4))
        out.append(Case(f"city-{name}-20uav-dual", CITY, 20, PlannerConfig(beta=1.0, policy=policy), 12))
    return out


# the cases above that were recorded after the fixture (`--add`), and the code they came from
ADDED = {"main at 865ee32, before issue 25": ("paper3-default-dual-b0.5", "paper3-chapter-dual-b0.5",
                                            "mid25-default-dual", "mid25-chapter-dual",
                                            "big-default-50uav-dual", "big-chapter-50uav-dual",
                                            "city-default-20uav-dual", "city-chapter-20uav-dual")}


ADDED_KEYS = ("idleness", "leaves_rejoins", "short_run")


def _digest(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:16]


def _round_record(plan: RoundPlan, visits: tuple[int, ...], out_events: list[dict[str, Any]],
                  counts: np.ndarray) -> dict[str, Any]:
    return {
        "master": plan.master,
        "master_node": plan.master_node,
        "chain": list(plan.chain),
        "assignment": sorted(plan.assignment.items()),
        "spares": list(plan.spares),
        "available": list(plan.available),
        "costs": [plan.comm_cost, plan.total_cost, plan.bottleneck_cost],
        "solver": plan.solver,
        "events": [e.record() for e in plan.events],
        "outcome_events": out_events,
        "visits": list(visits),
        "counts": hashlib.sha256(np.ascontiguousarray(counts, dtype=np.int64).tobytes()).hexdigest()[:16],
    }


def run_case(case: Case, graph: MapGraph | None = None) -> dict[str, Any]:
    """Fly the case's rounds (everyone arrives instantly, except the scripted misses)."""
    g = case.map.build() if graph is None else graph
    uavs = _uav_ids(case.uavs)
    p = RoundPlanner(g, uavs, case.config)
    rounds: list[dict[str, Any]] = []
    while not p.covered() and p.round < case.rounds:
        for call in case.script.get(p.round, []):
            if call[0] == "event":
                p.apply_event(call[1], call[2], call[3], reason="golden")
            elif call[0] == "target":
                p.set_master_target(call[1])
            elif call[0] == "master" and p.states[call[1]].value == "active":
                p.set_master(call[1])
        plan = p.plan()
        reached = dict(plan.assignment)
        if case.miss_every and p.round % case.miss_every == case.miss_every - 1 and len(reached) > 1:
            reached.pop(sorted(reached)[-1])
        outcome = p.commit(plan, reached)
        rounds.append(_round_record(plan, outcome.visits, [e.record() for e in outcome.events], p.counts.total))
    return {
        "nodes": g.n_nodes,
        "edges": g.n_edges,
        "rounds": len(rounds),
        "covered": p.covered(),
        "chains": [r["chain"] for r in rounds],
        "digests": [_digest(r) for r in rounds],
        "first_rounds": rounds[:FULL_ROUNDS],
        # the snapshot as the golden run's planner had it: the patrol work (issue 13) added the
        # idleness and the leave / rejoin counts to it, the flight's short steps (issue 21) the
        # count of them in a row, none of which the golden planner kept
        "final": _digest({"snapshot": {k: v for k, v in p.snapshot().items() if k not in ADDED_KEYS}}),
    }


def write(path: Path = FIXTURE) -> None:
    data: dict[str, Any] = {"generated_from": "planner before issue 12 (commit 365628d)", "cases": {}}
    graphs: dict[MapSpec, MapGraph] = {}
    for case in cases():
        g = graphs.setdefault(case.map, case.map.build())
        data["cases"][case.name] = run_case(case, g)
        print(case.name, data["cases"][case.name]["rounds"], file=sys.stderr)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, separators=(",", ":")) + "\n")


def add(path: Path = FIXTURE) -> None:
    """Record the cases the fixture lacks, leaving the recorded ones as they are."""
    data = json.loads(path.read_text())
    data.setdefault("added", {}).update({k: list(v) for k, v in ADDED.items()})
    graphs: dict[MapSpec, MapGraph] = {}
    for case in cases():
        if case.name not in data["cases"]:
            g = graphs.setdefault(case.map, case.map.build())
            data["cases"][case.name] = run_case(case, g)
            print(case.name, data["cases"][case.name]["rounds"], file=sys.stderr)
    path.write_text(json.dumps(data, separators=(",", ":")) + "\n")


if __name__ == "__main__":
    if sys.argv[1:] == ["--write"]:
        write()
    elif sys.argv[1:] == ["--add"]:
        add()
    else:
        sys.exit("usage: python3 -m tests.core.golden_planner --write | --add")
