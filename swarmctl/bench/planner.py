"""`swarmctl bench planner`: map build cost and plan + commit time per round, against a plain
networkx reference of the same rounds (planner_reference.py), measured in the same run.

Maps: squares of 196, 2,500, 10,000 and 40,000 grid nodes 5 m apart (70 m to 1 km a side), the
base near the centre, seeded random boxes (6 of 5-15 m on the smallest, one per hectare of
5-30 m on the others), comm range 12 m or 25 m: at 12 m the smallest is missions/paper_70x70.yaml's
map and the largest bench/city_round.py's. Swarms of 5, 20 and 50 UAVs, both policies,
both solvers. Per map: build time of `build_map_graph` and its peak memory (tracemalloc, which
numpy reports its arrays to; measured on a second build, as tracing slows building down). Per case: a live
coverage run (every UAV arrives, the counts change every round); the first round (which also
builds the planner's per-map tables) is left out, and the median of the next `--rounds` rounds
is reported, with the reference's median over the first `--reference-rounds` of them. Each
reference round is checked: its best chain to the node the planner chose costs what the
planner's chain costs (exact solver; dual ascent may be dearer by design).

Dual ascent runs on every map since it is compiled (core/mlmc.py, issue 25); a round whose chain
needs nearly every UAV still steps alpha through hundreds of whole-map trees (seconds on the
largest maps with 50 UAVs): the median hides them, `round_ms_max` shows them.

Null where it would take minutes: the reference of the lookahead policy
beyond 2,500 nodes (a state Dijkstra per candidate), and any reference round estimated at more
than a minute (REFERENCE_MAX_WORK); a case also stops its reference rounds after a minute in
all, and its own rounds after `--budget-s`. `--quick` is the smallest map only.

Then the end-to-end cases (planner_simulate.py): `simulate` on the reference map and the 1 km
map with no policy or solver named, planning ms / round against the rest of the round
(`--simulate-rounds`, 0 for none; `--quick` runs the reference map's only).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
import tracemalloc
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.geometry import random_boxes
from ..core.graph import LinearCommModel, MapGraph, build_map_graph
from ..core.policy import LookaheadPolicy, StepContext, reachable_candidates
from ..core.rounds import PlannerConfig, RoundPlanner
from ..core.vocab import Solver
from .planner_reference import ReferenceMap, reference_round
from .planner_simulate import SIM_MISSIONS, run_simulate_case

__all__ = ["add_arguments", "main", "run_case", "build_map"]

NODES = (196, 2_500, 10_000, 40_000)
RANGES_M = (12.0, 25.0)
UAVS = (5, 20, 50)
POLICIES = ("lookahead", "chapter")
SOLVERS: tuple[Solver, ...] = ("exact", "dual-ascent")
SPACING_M = 5.0
DEFAULT_REFERENCE_MAX_NODES = 2_500
# The reference's state Dijkstra relaxes up to nodes * (K + 1) * degree edges per chain, about
# 4 million a second here: a round estimated beyond this (about a minute) is not run, and a case
# stops running reference rounds once they have taken REFERENCE_BUDGET_S.
REFERENCE_MAX_WORK = 2.5e8
REFERENCE_BUDGET_S = 60.0


@dataclass(frozen=True)
class BuiltMap:
    graph: MapGraph
    build_s: float
    build_mb: float


def build_map(nodes: int, range_m: float, seed: int = 0) -> BuiltMap:
    side_m = math.sqrt(nodes) * SPACING_M
    small = nodes <= 196
    # a node next to the centre (the lattice is spacing/2 + i * spacing): the reference mission's
    # base on the smallest map, bench/city_round.py's (and the issue's 38,763 nodes) on the largest
    centre = side_m / 2 + (-1 if small else 1) * SPACING_M / 2
    count = 6 if small else max(6, round(side_m * side_m / 10_000))
    boxes = random_boxes(side_m, side_m, count, 5.0, 15.0 if small else 30.0, seed, (centre, centre),
                         clear_radius_m=SPACING_M / 2)
    model = LinearCommModel(range_m, 10.0, 2.0, 3.0)
    t0 = time.perf_counter()
    g = build_map_graph((side_m, side_m), SPACING_M, (centre, centre), boxes, model)
    build_s = time.perf_counter() - t0
    tracemalloc.start()  # a second build for the memory: tracing slows the first one down
    build_map_graph((side_m, side_m), SPACING_M, (centre, centre), boxes, model)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return BuiltMap(g, build_s, peak / 2**20)


def _round_inputs(p: RoundPlanner) -> tuple[list[int], np.ndarray, int]:
    """What the round's lookahead starts from (before plan() runs): candidates, wanted, pool size."""
    pool = p.pool()
    master = p.master if p.master in pool else pool[0]
    others = tuple(p.last_nodes[u] for u in pool if u != master)
    ctx = StepContext(p.graph, p.counts.total, p.counts.targets(), p.last_nodes[master], len(pool),
                      np.random.default_rng(0), lambda n: None, others)
    return reachable_candidates(ctx, others).tolist(), LookaheadPolicy()._wanted(ctx), len(pool)


def run_case(built: BuiltMap, ref: ReferenceMap | None, uavs: int, policy: str, solver: Solver, rounds: int,
             reference_rounds: int, seed: int = 0, budget_s: float = math.inf) -> dict[str, Any]:
    g = built.graph
    row: dict[str, Any] = {"nodes": g.n_nodes, "range_m": g.range_m, "uavs": uavs, "policy": policy, "solver": solver,
                           "build_s": round(built.build_s, 3), "build_mb": round(built.build_mb, 1),
                           "round_ms_median": None, "reference_round_ms_median": None}
    p = RoundPlanner(g, tuple(f"u{i + 1}" for i in range(uavs)), PlannerConfig(beta=1.0, policy=policy, solver=solver,
                                                                               seed=seed))
    times_ms: list[float] = []
    ref_ms: list[float] = []
    mismatches = 0
    ref_skipped = 0.0  # the estimated work of a reference round not run
    first_ms = 0.0
    started = time.perf_counter()
    for r in range(rounds + 1):
        if p.covered() or (times_ms and time.perf_counter() - started > budget_s):
            break
        inputs = _round_inputs(p) if ref is not None and 1 <= r <= reference_rounds else None
        cost_counts, counts = p.counts.cost_counts(), p.counts.total.copy()
        t0 = time.perf_counter()
        plan = p.plan()
        p.commit(plan, dict(plan.assignment))
        elapsed_ms = 1e3 * (time.perf_counter() - t0)
        if r == 0:
            first_ms = elapsed_ms
            continue
        times_ms.append(elapsed_ms)
        if inputs is not None and ref is not None and plan.master_node is not None:
            cands, wanted, k = inputs
            work = (len(cands) + 1 if policy == "lookahead" else 1) * g.n_nodes * (k + 1) * g.n_edges / g.n_nodes
            if work > REFERENCE_MAX_WORK or sum(ref_ms) > 1e3 * REFERENCE_BUDGET_S:
                ref_skipped = max(ref_skipped, work)
                continue
            t0 = time.perf_counter()
            cost = reference_round(ref, policy=policy, beta=1.0, cost_counts=cost_counts, counts=counts,
                                   wanted=wanted, candidates=cands, max_hops=k, chosen=plan.master_node)
            ref_ms.append(1e3 * (time.perf_counter() - t0))
            if solver == "exact" and not math.isclose(cost, plan.total_cost, rel_tol=1e-12, abs_tol=1e-12):
                mismatches += 1
    row["first_round_ms"] = round(first_ms, 3)
    row["rounds_measured"] = len(times_ms)
    if len(times_ms) < rounds and not p.covered():
        row["note"] = f"{len(times_ms)} rounds within the {budget_s:g} s budget of a case"
    if times_ms:
        row["round_ms_median"] = round(statistics.median(times_ms), 3)
        row["round_ms_max"] = round(max(times_ms), 3)
    if ref_ms:
        row["reference_round_ms_median"] = round(statistics.median(ref_ms), 3)
        row["reference_rounds"] = len(ref_ms)
        row["ratio"] = round(row["round_ms_median"] / row["reference_round_ms_median"], 5)
        if solver == "exact":
            row["chain_cost_mismatches"] = mismatches
    elif ref_skipped > REFERENCE_MAX_WORK:
        row["note"] = f"reference skipped: about {ref_skipped / 4e6 / 60:.0f} min a round"
    elif ref is None and policy == "lookahead" and g.n_nodes > DEFAULT_REFERENCE_MAX_NODES:
        row["note"] = f"reference skipped beyond {DEFAULT_REFERENCE_MAX_NODES} nodes for the lookahead policy (minutes)"
    return row


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="the smallest map only (a smoke test: seconds)")
    p.add_argument("--nodes", type=int, nargs="+", choices=NODES, help="map sizes (default: all)")
    p.add_argument("--range-m", type=float, nargs="+", choices=RANGES_M, help="comm ranges (default: both)")
    p.add_argument("--uavs", type=int, nargs="+", help=f"swarm sizes (default: {' '.join(map(str, UAVS))})")
    p.add_argument("--policy", nargs="+", choices=POLICIES, help="policies (default: both)")
    p.add_argument("--solver", nargs="+", choices=SOLVERS, help="solvers (default: both)")
    p.add_argument("--rounds", type=int, default=20, help="rounds timed per case after the first (default 20)")
    p.add_argument("--reference-rounds", type=int, default=5,
                   help="of those, rounds the reference also does (default 5)")
    p.add_argument("--budget-s", type=float, default=300.0,
                   help="stop timing a case after this long (it reports how many rounds it did; default 300)")
    p.add_argument("--simulate-rounds", type=int, default=20,
                   help="rounds timed per end-to-end `simulate` case after the first (default 20; 0: no such cases)")


def _print_row(row: dict[str, Any], out: Any) -> None:
    def cell(v: Any, fmt: str) -> str:
        return "null" if v is None else format(v, fmt)

    out.write(f"{row['nodes']:>7} {row['range_m']:>5g} {row['uavs']:>4} {row['policy']:>8} {row['solver']:>11} "
              f"{row['build_s']:>7.2f} {row['build_mb']:>8.1f} {cell(row['round_ms_median'], '10.3f'):>10} "
              f"{cell(row['reference_round_ms_median'], '12.1f'):>12} {cell(row.get('ratio'), '8.4f'):>8}"
              f"{'  ' + row['note'] if 'note' in row else ''}\n")
    out.flush()


def main(args: argparse.Namespace) -> int:
    nodes = (NODES[0],) if args.quick else tuple(args.nodes or NODES)
    ranges = (RANGES_M[0],) if args.quick else tuple(args.range_m or RANGES_M)
    uavs = tuple(args.uavs or ((5,) if args.quick else UAVS))
    if args.rounds < 1 or args.reference_rounds < 0 or args.simulate_rounds < 0 or any(u < 1 for u in uavs):
        print("swarmctl bench planner: --rounds and --uavs must be >= 1, --reference-rounds and --simulate-rounds"
              " >= 0", file=sys.stderr)
        return 2
    rows: list[dict[str, Any]] = []
    out = sys.stderr if args.json else sys.stdout
    out.write(f"{'nodes':>7} {'range':>5} {'uavs':>4} {'policy':>8} {'solver':>11} {'build_s':>7} {'build_mb':>8} "
              f"{'ms/round':>10} {'reference ms':>12} {'ratio':>8}\n")
    for n in nodes:
        for range_m in ranges:
            built = build_map(n, range_m)
            ref = ReferenceMap.of(built.graph) if args.reference_rounds else None
            for u in uavs:
                for policy in tuple(args.policy or POLICIES):
                    use_ref = ref if policy == "chapter" or n <= DEFAULT_REFERENCE_MAX_NODES else None
                    for solver in tuple(args.solver or SOLVERS):
                        row = run_case(built, use_ref, u, policy, solver, args.rounds, args.reference_rounds,
                                       budget_s=args.budget_s)
                        rows.append(row)
                        _print_row(row, out)
    sim_rows = []
    if args.simulate_rounds > 0:
        out.write(f"\n{'simulate, default path':<38} {'nodes':>7} {'uavs':>4} {'ms/round':>9} {'planning':>9} "
                  f"{'rest':>9} {'rest/planning':>13}\n")
        for name in tuple(SIM_MISSIONS)[:1] if args.quick else tuple(SIM_MISSIONS):
            sim = run_simulate_case(name, args.simulate_rounds)
            sim_rows.append(sim)
            out.write(f"{sim['case'] + ' ' + sim['policy'] + '/' + sim['solver']:<38} {sim['nodes']:>7} "
                      f"{sim['uavs']:>4} {sim['round_ms_median'] or 0:>9.3f} {sim['planning_ms_median'] or 0:>9.3f} "
                      f"{sim['rest_ms_median'] or 0:>9.3f} {sim.get('rest_over_planning') or 0:>13.3f}\n")
            out.flush()
    if args.json:
        print(json.dumps({"cases": rows, "simulate": sim_rows}, indent=1))
    return 0
