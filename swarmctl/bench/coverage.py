"""`swarmctl bench coverage`: rounds to single coverage against the tether bound, over a map family.

Every (family, seed) of the family file (default: the repository's tests/data/families) is a
map; each policy asked for covers it once (visits mode, min_visits 1) and the case reports its
rounds, the tether lower bound of the map, their ratio, its mean chain c_comm (comm_cost_mean of
`swarmctl simulate`; bench/chain_cost_labels.py says what it is made of), and the same ratio in
mission seconds against a time bound (the tether bound's rounds, each at least one move of one grid spacing), and the
rounds against the pocket bound (core/pocket_bound.py: the tether bound tightened by the pockets
a chain to the far rings cannot pass through; no schedule of any policy needs fewer), and with
`--cover-bound` against the cover bound (core/cover_bound.py: the set-cover LP over every
connected configuration, seconds to minutes a map; `cover_exact` false when its time ran out,
the figure then a weaker bound still). With
`--patrol R` each case also patrols for R rounds and reports its steady-state worst idleness
against the same single-coverage bound.

    swarmctl bench coverage [--families FILE] [--seeds 0-4] [--policies lookahead chapter]
                            [--only NAME ...] [--patrol 400] [--cover-bound [--cover-time-s 600]]
                            [--jobs 2] [--json]

`--json` prints {"cases": [{"family", "seed", "uavs", "policy", "rounds", "lower_bound",
"ratio", "pocket_bound", "pocket_ratio", "comm_cost_mean", ...}], "families": [per family and
policy: median and worst ratio and pocket ratio, median comm_cost_mean, ...]}.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..core.cover_bound import cover_bound
from ..core.energy import PX4_DEFAULTS
from ..core.pocket_bound import pocket_bound_of
from ..mission import Mission, parse_mission
from ..mission.model import Planner
from ..mission.yamlsafe import load_yaml
from ..sim import simulate
from ..sim.seeds import parse_seeds
from ..world import build_world

__all__ = ["add_arguments", "main", "family_mission", "FAMILIES", "run_case"]

FAMILIES = Path(__file__).resolve().parents[2] / "tests" / "data" / "families" / "families.yaml"
POLICIES = ("lookahead", "chapter", "reach", "reach-ahead", "reach-cheap")
DEFAULT_POLICY = Planner().policy  # what a mission that names no policy flies
WALL_M = 1.0  # a corridor wall's thickness: between two node rows, it cuts the links across


def _node_xy(i: int, spacing_m: float) -> float:
    return spacing_m / 2 + i * spacing_m


def _walls(width_m: float, height_m: float, spacing_m: float, walls: int,
           rng: np.random.Generator) -> list[dict[str, float]]:
    """Walls across the area between node rows, each with one gap two nodes wide, the gaps
    alternating between the west and the east half (a serpentine) at seeded places."""
    rows = int(height_m // spacing_m)
    out = []
    for k in range(walls):
        y = round((k + 1) * rows / (walls + 1)) * spacing_m  # between rows: no node is lost
        cols = int(width_m // spacing_m)
        half = range(0, cols // 2 - 1) if k % 2 == 0 else range(cols // 2, cols - 2)
        gap = int(rng.choice(list(half)))
        x0, x1 = gap * spacing_m, (gap + 2) * spacing_m
        for a, b in ((0.0, x0), (x1, width_m)):
            if b - a > 0:
                out.append({"x_m": a, "y_m": y - WALL_M / 2, "width_m": b - a, "height_m": WALL_M})
    return out


def family_mission(fam: dict[str, Any], seed: int) -> Mission:
    """The mission of one family member (the seed draws its boxes or gaps)."""
    width_m, height_m = (float(v) for v in fam["area"])
    s = float(fam["spacing_m"])
    cx, cy = _node_xy(int(width_m / s / 2), s), _node_xy(int(height_m / s / 2), s)
    base = {"centre": (cx, cy), "edge": (cx, s / 2), "corner": (s / 2, s / 2)}[fam["base"]]
    obstacles: dict[str, Any] = {}
    if fam["clutter"] == "cluttered":
        obstacles = {"random": {"count": int(fam["boxes"]), "min_size_m": 5, "max_size_m": 15, "seed": seed}}
    elif fam["clutter"] == "corridor":
        obstacles = {"boxes": _walls(width_m, height_m, s, int(fam["walls"]), np.random.default_rng(seed))}
    data = {
        "name": f"{fam['name']}-s{seed}",
        "origin": {"lat_deg": 44.4056, "lon_deg": 8.9463, "alt_amsl_m": 50.0},
        "area": {"width_m": width_m, "height_m": height_m},
        "grid": {"spacing_m": s},
        "base": {"x_m": base[0], "y_m": base[1]},
        "obstacles": obstacles,
        # the chapter's plane: these maps measure the planner against its bounds, not a flight
        "comm": {"range_m": float(fam["range_ratio"]) * s, "max_cost": 10, "obstacle_penalty": 2,
                 "penalty_radius_m": 3, "link_model": "horizontal"},
        "coverage": {"beta": 1.0, "min_visits": 1},
        "planner": {"seed": 0, "max_rounds": 5000},
        "uavs": [{"id": f"uav{i + 1}", "sysid": i + 1, "url": f"udpin://0.0.0.0:{14540 + i}"}
                 for i in range(int(fam["uavs"]))],
        "flight": {"altitude_m": 10, "layer_spacing_m": 2, "speed_m_s": 5, "max_altitude_m": 120},
    }
    return parse_mission(json.dumps(data), f"{fam['name']} (seed {seed})")


def run_case(fam: dict[str, Any], seed: int, policy: str, patrol_rounds: int | None,
             cover_time_s: float | None = None) -> dict[str, Any]:
    m = family_mission(fam, seed)
    # the map seed is the family's (boxes, gaps); the planner's seed follows it too
    w = build_world(m, 0, policy=policy)
    w = replace(w, planner=replace(w.planner, seed=seed))
    r = simulate(w)
    spacing_s = PX4_DEFAULTS.move_s(m.grid.spacing_m, m.flight.speed_m_s)
    time_bound_s = r.lower_bound * spacing_s
    pocket = pocket_bound_of(w.graph, len(m.uavs), w.planner.min_visits)
    case: dict[str, Any] = {
        "family": fam["name"], "seed": seed, "uavs": len(m.uavs), "policy": policy, "rounds": r.rounds,
        "lower_bound": r.lower_bound, "ratio": round(r.rounds / r.lower_bound, 4), "covered": r.covered,
        "mission_s": r.mission_s, "time_bound_s": round(time_bound_s, 3),
        "time_ratio": round(r.mission_s / time_bound_s, 4) if time_bound_s else None,
        "nodes": w.graph.n_nodes, "range_ratio": fam["range_ratio"],
        "pocket_bound": pocket, "pocket_ratio": round(r.rounds / pocket, 4) if pocket else None,
        "comm_cost_mean": r.comm_cost_mean,
    }
    if cover_time_s is not None:
        cb = cover_bound(w.graph, len(m.uavs), w.planner.min_visits, time_limit_s=cover_time_s, now_s=time.monotonic)
        # a cover bound cut by its time limit may fall below the others: the best of the three is the yardstick
        best = max(r.lower_bound, pocket or 0, cb.rounds)
        case.update({"cover_bound": cb.rounds, "cover_value": round(cb.value, 4), "cover_exact": cb.exact,
                     "cover_ratio": round(r.rounds / cb.rounds, 4) if cb.rounds else None,
                     "best_bound": best, "best_ratio": round(r.rounds / best, 4) if best else None})
    if patrol_rounds:
        pw = replace(w, planner=replace(w.planner, mode="patrol"))
        p = simulate(pw, max_rounds=patrol_rounds)
        case["patrol_idleness_max_rounds"] = p.idleness_max_rounds
        case["patrol_ratio"] = round(p.idleness_max_rounds / r.lower_bound, 4)
        case["patrol_pocket_ratio"] = round(p.idleness_max_rounds / pocket, 4) if pocket else None
        case["patrol_steady"] = p.steady_from_round is not None
    return case


def load_families(path: Path) -> list[dict[str, Any]]:
    data = load_yaml(path.read_text(), str(path)).data
    fams = data["families"] if isinstance(data, dict) else None
    if not isinstance(fams, list):
        raise ValueError(f"{path}: no `families:` list")
    return fams


def summarise(cases: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for fam in dict.fromkeys(c["family"] for c in cases):
        for pol in dict.fromkeys(c["policy"] for c in cases):
            cs = [c for c in cases if c["family"] == fam and c["policy"] == pol]
            if not cs:
                continue
            ratios = [c["ratio"] for c in cs]
            pockets = [c["pocket_ratio"] for c in cs if c["pocket_ratio"] is not None]
            row = {"family": fam, "policy": pol, "maps": len(cs), "uavs": cs[0]["uavs"],
                   "covered": sum(c["covered"] for c in cs), "ratio_median": round(statistics.median(ratios), 3),
                   "ratio_max": round(max(ratios), 3),
                   "pocket_ratio_median": round(statistics.median(pockets), 3) if pockets else None,
                   "pocket_ratio_max": round(max(pockets), 3) if pockets else None,
                   "time_ratio_median": round(statistics.median(c["time_ratio"] for c in cs), 3),
                   "comm_cost_median": statistics.median(c["comm_cost_mean"] for c in cs)}
            covers = [c["cover_ratio"] for c in cs if c.get("cover_ratio") is not None]
            if covers:
                row["cover_ratio_median"] = round(statistics.median(covers), 3)
                row["cover_ratio_max"] = round(max(covers), 3)
                row["cover_exact"] = sum(bool(c["cover_exact"]) for c in cs)
                bests = [c["best_ratio"] for c in cs if c.get("best_ratio") is not None]
                row["best_ratio_median"] = round(statistics.median(bests), 3)
                row["best_ratio_max"] = round(max(bests), 3)
            if "patrol_ratio" in cs[0]:
                row["patrol_ratio_median"] = round(statistics.median(c["patrol_ratio"] for c in cs), 3)
                row["patrol_ratio_max"] = round(max(c["patrol_ratio"] for c in cs), 3)
                pp = [c["patrol_pocket_ratio"] for c in cs if c["patrol_pocket_ratio"] is not None]
                row["patrol_pocket_ratio_median"] = round(statistics.median(pp), 3) if pp else None
                row["patrol_pocket_ratio_max"] = round(max(pp), 3) if pp else None
            out.append(row)
    return out


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--families", type=Path, default=FAMILIES,
                   help="the family file (YAML; default: the bundled bench families)")
    p.add_argument("--seeds", default="0-4", help="maps per family: 0-4, 3, 0,2,5 (default 0-4)")
    p.add_argument("--policies", nargs="+", default=[DEFAULT_POLICY], choices=POLICIES,
                   help=f"planner policies to compare (default: {DEFAULT_POLICY}, the mission's default)")
    p.add_argument("--only", nargs="+", default=None, metavar="NAME",
                   help="only these families (default: every family)")
    p.add_argument("--patrol", type=int, default=None, metavar="ROUNDS",
                   help="also patrol each map this many rounds (steady-state worst idleness / bound; "
                        "default: no patrol)")
    p.add_argument("--cover-bound", action="store_true",
                   help="also the cover bound of each map (core/cover_bound.py; slow: seconds to minutes a map)")
    p.add_argument("--cover-time-s", type=float, default=600.0, metavar="S",
                   help="seconds for each map's cover bound (then the best bound so far; default 600)")
    p.add_argument("--jobs", type=int, default=1, help="parallel worker processes (default 1)")


def main(args: argparse.Namespace) -> int:
    try:
        fams = load_families(args.families)
    except (OSError, ValueError) as exc:
        print(f"swarmctl bench coverage: {exc}", file=sys.stderr)
        return 2
    if args.only:
        fams = [f for f in fams if f["name"] in set(args.only)]
    cover = args.cover_time_s if args.cover_bound else None
    tasks = [(f, s, pol, args.patrol, cover) for f in fams for s in parse_seeds(args.seeds) for pol in args.policies]
    if args.jobs > 1 and len(tasks) > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            cases = list(pool.map(run_case, *zip(*tasks, strict=True)))
    else:
        cases = [run_case(*t) for t in tasks]
    table = summarise(cases)
    if args.json:
        print(json.dumps({"cases": cases, "families": table}, indent=1))
        return 0
    cols = ["family", "policy", "maps", "uavs", "covered", "ratio_median", "ratio_max", "pocket_ratio_median",
            "pocket_ratio_max", "time_ratio_median", "comm_cost_median"]
    if args.cover_bound:
        cols += ["cover_ratio_median", "cover_ratio_max", "cover_exact", "best_ratio_median", "best_ratio_max"]
    if args.patrol:
        cols += ["patrol_ratio_median", "patrol_ratio_max", "patrol_pocket_ratio_median", "patrol_pocket_ratio_max"]
    print("  ".join(f"{c:>17}" for c in cols))
    for row in table:
        print("  ".join(f"{row[c]!s:>17}" for c in cols))
    return 0
