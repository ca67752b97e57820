"""How long the transition rule takes to plan, and how many stages it flies, at 5 to 100 UAVs:
this tree's `plan_transition` against a reference copy (by default `main`'s, read with git)
on the same moves, measured in the same run.

    python3 bench/transition_speed.py [--uavs 5 20 50 100] [--rounds 8] [--reference-ref main] [--policy NAME]

The moves are realistic ones: the missions of `swarmctl bench controller` (200 m square, 5 m
grid, 12 m radio, layers 5 m + 0.5 m per UAV, 0.5 m separation), planned round after round by
the planner with the hop order kept, as `swarmctl simulate` flies a patrol (sim._staged):
each round's start is where the last one put everyone, its targets the new assignment (the
moves of the mission's default policy, or of `--policy`'s: the rounds, hence the moves, are the
policy's). Per swarm
size it prints the median and worst plan time of both, the ratio reference / ours, the stages
per round (mean and worst), how many moves both planned alike (rule, pace, every stage's movers,
speeds, duration and stops) and the rules chosen. Each plan is timed `--repeat` times and the
fastest counts (the reference at 100 UAVs once: it takes seconds).
"""

from __future__ import annotations

import argparse
import importlib
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import replace
from pathlib import Path
from types import ModuleType
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from swarmctl import core  # noqa: E402
from swarmctl.bench.controller import bench_mission  # noqa: E402
from swarmctl.core import transition as ours  # noqa: E402
from swarmctl.core.rounds import RoundPlanner  # noqa: E402
from swarmctl.sim.run import layer_altitudes_m  # noqa: E402
from swarmctl.world import parse_world  # noqa: E402

Case = tuple[dict[str, ours.Point], dict[str, ours.Point], str, ours.Point, float, float, float]


def reference_module(ref: str) -> ModuleType:
    """`swarmctl/core/transition.py` as it is at git `ref`, with the `transition_*` modules it
    imports as they are there too (its certificate checks and searches are most of its cost),
    imported inside swarmctl.core under a `_ref_` prefix (the other relative imports resolve to
    this tree's assign and rounds, which the rule only reads)."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(ROOT), *args], check=True, capture_output=True, text=True).stdout
    folder = Path(tempfile.mkdtemp(prefix="transition-ref-"))
    for path in git("ls-tree", "--name-only", ref, "swarmctl/core/").split():
        name = Path(path).name
        if re.fullmatch(r"transition(_\w+)?\.py", name):
            text = re.sub(r"from \.(transition\w*) import", r"from ._ref_\1 import", git("show", f"{ref}:{path}"))
            text = re.sub(r"from \. import (transition\w*)", r"from . import _ref_\1", text)
            (folder / f"_ref_{name}").write_text(text)
    core.__path__.append(str(folder))
    return importlib.import_module("swarmctl.core._ref_transition")


def cases(n: int, rounds: int, policy: str | None = None) -> list[Case]:
    world = parse_world(bench_mission(n, 14540, 10.0), f"<bench {n}>")
    m = world.mission
    uavs = m.uav_ids
    config = world.planner if policy is None else replace(world.planner, policy=policy)
    planner = RoundPlanner(world.graph, uavs, config)
    xy = world.graph.xy_m
    layers = layer_altitudes_m(world)
    bx, by = (float(v) for v in xy[world.graph.base])
    base = (bx, by, m.comm.base_antenna_m)
    positions = {u: world.graph.base for u in uavs}
    prev = None
    out: list[Case] = []
    for _ in range(rounds):
        plan = planner.plan(dict(positions))
        plan = ours.chain_ordered(plan, prev, planner.last_nodes, xy)
        if plan.master is not None and prev is not None:  # the first round leaves the base together
            pool = [u for u in uavs if u in plan.assignment]
            start = {u: (float(xy[positions[u]][0]), float(xy[positions[u]][1]), layers[u]) for u in pool}
            goals = {u: (float(xy[k][0]), float(xy[k][1]), layers[u]) for u, k in plan.assignment.items()}
            out.append((start, goals, plan.master, base, world.graph.range_m, m.flight.speed_m_s,
                        m.flight.min_separation_m))
        planner.commit(plan, dict(plan.assignment))
        positions.update(plan.assignment)
        prev = plan
    return out


def timed(mod: Any, case: Case, repeat: int = 1) -> tuple[float, Any]:
    """(the fastest of `repeat` plans, s; the plan): the machine is shared, the minimum is the
    plan's own cost."""
    start, goals, master, base, range_m, speed, sep = case
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        plan = mod.plan_transition(start, goals, master, base, range_m, speed, accel_m_s2=3.0, min_separation_m=sep)
        best = min(best, time.perf_counter() - t0)
    return best, plan


def same(p: Any, q: Any) -> bool:
    """Two plans (each of its own module's classes) say the same: rule, settings, every stage."""
    def key(t: Any) -> tuple[Any, ...]:
        return (t.rule, t.links, t.pace, t.everyone, t.mesh, t.slack,
                [(s.movers, s.speeds_m_s, s.duration_s, s.waypoints_m) for s in t.stages])
    return key(p) == key(q)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--uavs", type=int, nargs="+", default=[5, 20, 50, 100])
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=3, help="plans per move and rule (the fastest counts)")
    ap.add_argument("--reference-ref", default="main", help="git revision of the reference transition.py")
    ap.add_argument("--policy", help="the planner's policy (default: the mission's default)")
    args = ap.parse_args()
    ref = reference_module(args.reference_ref)
    print(f"{'UAVs':>4} {'moves':>5} | {'ours ms med/max':>16} {'ref ms med/max':>17} {'ref/ours':>8} | "
          f"{'stages ours mean/max':>20} {'ref':>9} | same | rules ours; reference")
    for n in args.uavs:
        cs = cases(n, args.rounds, args.policy)
        t_new, t_ref, s_new, s_ref = [], [], [], []
        r_new: Counter[str] = Counter()
        r_ref: Counter[str] = Counter()
        alike = 0
        for c in cs:
            dt, p = timed(ours, c, args.repeat)
            t_new.append(dt * 1e3)
            s_new.append(len(p.stages))
            r_new[p.rule] += 1
            dt, q = timed(ref, c, args.repeat if n < 100 else 1)
            alike += same(p, q)
            p = q
            t_ref.append(dt * 1e3)
            s_ref.append(len(p.stages))
            r_ref[p.rule] += 1
        if not cs:
            print(f"{n:>4}: no transition to plan")
            continue
        med_new, med_ref = statistics.median(t_new), statistics.median(t_ref)
        print(f"{n:>4} {len(cs):>5} | {med_new:>7.1f} / {max(t_new):>6.1f} {med_ref:>8.1f} / {max(t_ref):>6.1f} "
              f"{med_ref / med_new:>8.1f} | {statistics.mean(s_new):>9.1f} / {max(s_new):>3} "
              f"{statistics.mean(s_ref):>4.1f} / {max(s_ref):>3} | {alike:>2}/{len(cs):<2}| "
              f"{dict(r_new)}; {dict(r_ref)}", flush=True)


if __name__ == "__main__":
    main()
