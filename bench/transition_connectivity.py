"""Is the relay chain connected while the UAVs fly between rounds? Old (legacy) and new (chain)
transitions, flown with the real controller and mavsdk against the bundled sitl_stub.

    python3 bench/transition_connectivity.py [--rounds 8] [--speed-factor 10] [--missions demo.yaml paper_70x70.yaml]
        [--link-models horizontal 3d]

For each mission and variant it flies a fixed number of rounds (then everyone lands) and reads
the flight log alone: every 2 Hz `sample` time between a round's `t_s` and its `arrived_t_s` is
connected when some chain of UAVs, each link within `comm.range_m` in 3D, joins the base (on
the ground at the header's base node) to the round's master. It prints the fraction for both
variants and their ratio, the same fraction with horizontal distances only (the planner's link
model, which ignores the altitude layers), the rounds' worst `link_margin_m`, and the minimum
distance between any two UAVs over all samples, split into take-off (before the first round),
rounds, and landing (after the last round arrived).
"""

from __future__ import annotations

import argparse
import asyncio
import itertools
import json
import math
import sys
import tempfile
from collections import defaultdict
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sitl_stub.ports import PortLease, lease_udp_ports  # noqa: E402
from swarmctl.control import round_exec  # noqa: E402
from swarmctl.control.clock import ScaledClock  # noqa: E402
from swarmctl.control.sitl import fleet_for_mission  # noqa: E402
from swarmctl.control.swarm import Swarm  # noqa: E402
from swarmctl.mission import Mission, parse_mission  # noqa: E402

_LEASES: list[PortLease] = []  # a lease's TCP tokens close when it is collected: kept for the run

Point = tuple[float, float, float]


def load(name: str, link_model: str | None = None) -> Mission:
    """A bundled mission on fresh loopback ports (so the bench runs beside anything else),
    optionally with another `comm.link_model`."""
    path = ROOT / "missions" / name
    data = yaml.safe_load(path.read_text())
    if link_model is not None:
        data["comm"]["link_model"] = link_model
    _LEASES.append(lease_udp_ports(len(data["uavs"])))
    ports = _LEASES[-1].ports
    for u, p in zip(data["uavs"], ports, strict=True):
        u["url"] = f"udpin://127.0.0.1:{p}"
    return parse_mission(yaml.safe_dump(data), str(path))


def _reaches(points: dict[str, Point], base: Point, master: str, range_m: float, planar: bool) -> bool:
    def d(a: Point, b: Point) -> float:
        return math.dist(a[:2], b[:2]) if planar else math.dist(a, b)

    seen, todo = set(), [base]
    names = list(points)
    while todo:
        here = todo.pop()
        for u in names:
            if u not in seen and d(here, points[u]) <= range_m:
                seen.add(u)
                todo.append(points[u])
    return master in seen


def analyse(recs: list[dict[str, Any]]) -> dict[str, Any]:
    """Connectivity during transitions and separation, from a flight log's records alone."""
    header = recs[0]
    nodes = {i: (x, y) for i, x, y in header["nodes"]}
    bx, by = nodes[header["base"]]
    base = (bx, by, float(header.get("base_antenna_m", 0.0)))
    range_m = float(header.get("radio_range_m", header["range_m"]))  # the radio's, not the planner's
    samples: dict[float, dict[str, Point]] = defaultdict(dict)
    for r in recs:
        if r["type"] == "sample":
            samples[r["t_s"]][r["uav"]] = (r["x_m"], r["y_m"], r["alt_m"])
    rounds = [r for r in recs if r["type"] == "round"]
    ok = {"3d": 0, "2d": 0}
    total = 0
    for r in rounds:
        if r["master"] is None or r["arrived_t_s"] is None:
            continue
        for t, pts in samples.items():
            if r["t_s"] <= t <= r["arrived_t_s"]:
                total += 1
                ok["3d"] += _reaches(pts, base, r["master"], range_m, planar=False)
                ok["2d"] += _reaches(pts, base, r["master"], range_m, planar=True)
    first = min((r["t_s"] for r in rounds), default=math.inf)
    last = max((r["arrived_t_s"] or r["t_s"] for r in rounds), default=-math.inf)
    sep: dict[str, float] = {"takeoff": math.inf, "rounds": math.inf, "landing": math.inf, "all": math.inf}
    worst: dict[str, Any] = {}
    for t, pts in samples.items():
        phase = "takeoff" if t < first else "landing" if t > last else "rounds"
        for (u, a), (v, b) in itertools.combinations(sorted(pts.items()), 2):
            dd = math.dist(a, b)
            if dd < sep[phase]:
                sep[phase] = dd
            if dd < sep["all"]:
                sep["all"] = dd
                worst = {"t_s": t, "pair": [u, v], "a": a, "b": b}
    margins = [r["link_margin_m"] for r in rounds if r.get("link_margin_m") is not None]
    rules = [e["rule"] for e in recs if e["type"] == "event" and e["kind"] == "transition"]
    return {"samples": total, "connected_3d": ok["3d"] / total if total else math.nan,
            "connected_2d": ok["2d"] / total if total else math.nan, "rounds": len(rounds),
            "min_link_margin_m": min(margins, default=None), "min_separation_m": sep, "closest": worst,
            "rules": {k: rules.count(k) for k in sorted(set(rules))}}


async def fly(mission: Mission, variant: str, rounds: int, speed_factor: float, log: Path) -> list[dict[str, Any]]:
    round_exec.TRANSITION = "chain" if variant == "new" else "legacy"
    async with fleet_for_mission(mission, speed_factor=speed_factor):
        async with Swarm(mission, clock=ScaledClock(speed_factor), log_path=log, max_rounds=rounds) as swarm:
            await swarm.run()
    return [json.loads(line) for line in log.read_text().splitlines() if line.strip()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--speed-factor", type=float, default=10.0)
    ap.add_argument("--missions", nargs="+", default=["paper_70x70.yaml", "demo.yaml"])
    ap.add_argument("--link-models", nargs="+", choices=["horizontal", "3d"], default=None,
                    help="fly each mission once per comm.link_model (default: the mission's own)")
    ap.add_argument("--keep-logs", type=Path, default=None, help="write the flight logs into this directory")
    args = ap.parse_args()
    out_dir = args.keep_logs or Path(tempfile.mkdtemp(prefix="transition-"))
    out_dir.mkdir(parents=True, exist_ok=True)
    report: dict[str, dict[str, Any]] = {}
    cases = [(n, lm) for n in args.missions for lm in (args.link_models or [None])]
    for mission_name, link_model in cases:
        name = mission_name if link_model is None else f"{mission_name}:{link_model}"
        for variant in ("old", "new"):
            log = out_dir / f"{Path(mission_name).stem}-{link_model or 'own'}-{variant}.jsonl"
            recs = asyncio.run(fly(load(mission_name, link_model), variant, args.rounds, args.speed_factor, log))
            report[f"{name} {variant}"] = a = analyse(recs)
            s = a["min_separation_m"]
            print(f"{name:24} {variant}: rounds {a['rounds']}, transition samples {a['samples']}, "
                  f"connected 3D {a['connected_3d']:.3f}, horizontal {a['connected_2d']:.3f}, "
                  f"min link_margin_m {a['min_link_margin_m']}, rules {a['rules']}, min separation "
                  f"{s['all']:.2f} m (take-off {s['takeoff']:.2f}, rounds {s['rounds']:.2f}, "
                  f"landing {s['landing']:.2f}); "
                  f"closest {a['closest']}", flush=True)
        old, new = report[f"{name} old"], report[f"{name} new"]
        for key in ("connected_3d", "connected_2d"):
            ratio = new[key] / old[key] if old[key] else math.inf
            print(f"{name:24} {key}: old {old[key]:.3f}  new {new[key]:.3f}  new/old {ratio:.2f}")
    print(f"logs in {out_dir}")


if __name__ == "__main__":
    main()
