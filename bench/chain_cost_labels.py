"""Where a policy's chain cost comes from: the master's place, the relays, or which UAV is master.

    python3 bench/chain_cost_labels.py [--mission missions/paper_70x70.yaml | --family corner-open]
                                       [--seeds 0-2] [--policies lookahead reach reach-ahead]

For every round of a single coverage (the mission's beta; `chapter` also at beta 0, its naive
chain) it reads three figures, each a mean over the run's rounds:

  chain     the round's chain c_comm, as `swarmctl simulate` reports it (comm_cost_mean);
  master    the least c_comm of any chain of at most K hops to the same master node: what the
            master's place costs, whoever picks the relays (chain - master: the relays' part);
  dearest   the same least c_comm to the dearest node any UAV of the round stands on: what the
            round's configuration costs whichever UAV is called master (spares stand on nodes
            of the comm tree too; a policy whose master stands near the base and whose spares
            stand beyond it has a cheap chain and a dear configuration).

Prints one line per policy and seed and the medians.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from swarmctl.bench.coverage import FAMILIES, family_mission, load_families
from swarmctl.core.round_chains import ChainKernel, RoundChains
from swarmctl.mission import Mission, load_mission
from swarmctl.runlog.writer import RunLog
from swarmctl.sim import simulate
from swarmctl.sim.seeds import parse_seeds
from swarmctl.world import World, build_world

MISSION = Path(__file__).resolve().parents[1] / "missions" / "paper_70x70.yaml"


def world_of(args: argparse.Namespace, seed: int, policy: str, beta: float | None) -> World:
    if args.family:
        fam = {f["name"]: f for f in load_families(FAMILIES)}[args.family]
        m: Mission = family_mission(fam, seed)
        w = build_world(m, 0, policy=policy, beta=beta)
        return replace(w, planner=replace(w.planner, seed=seed))  # as `swarmctl bench coverage`
    return build_world(load_mission(Path(args.mission)), seed, policy=policy, beta=beta)


def least_cost(chains: RoundChains, node: int) -> float:
    nodes = chains.nodes_to(node)
    assert nodes is not None  # the round flew a chain of at most K hops to it
    return chains.path_cost(nodes)


def figures(w: World) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.jsonl"
        with RunLog(path) as log:
            r = simulate(w, log=log)
        rounds = [d for d in map(json.loads, path.read_text().splitlines()) if d["type"] == "round" and d["chain"]]
    g = w.graph
    kernel = ChainKernel(g)
    chain, master, dearest = [], [], []
    for d in rounds:
        cheapest = RoundChains(kernel, None, len(d["available"]))  # beta 0: c_comm alone
        chain.append(float(d["comm_cost"]))
        master.append(least_cost(cheapest, int(d["chain"][-1])))
        dearest.append(max(least_cost(cheapest, int(n)) for n in set(d["assignment"].values()) if n != g.base))
    return {"rounds": r.rounds, "ratio": round(r.rounds / r.lower_bound, 3), "chain": float(np.mean(chain)),
            "master": float(np.mean(master)), "dearest": float(np.mean(dearest))}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--mission", default=str(MISSION))
    p.add_argument("--family", default=None, help="a family of `swarmctl bench coverage` instead of a mission")
    p.add_argument("--seeds", default="0-2")
    p.add_argument("--policies", nargs="+", default=["lookahead", "reach", "reach-ahead"])
    args = p.parse_args()
    runs = [(pol, None) for pol in args.policies] + [("chapter", 0.0)]
    print(f"{'policy':<16}{'seed':>5}{'rounds':>8}{'ratio':>7}{'chain':>8}{'master':>8}{'dearest':>9}")
    for pol, beta in runs:
        label = pol if beta is None else f"{pol} b{beta:g}"
        rows = []
        for s in parse_seeds(args.seeds):
            f = figures(world_of(args, s, pol, beta))
            rows.append(f)
            print(f"{label:<16}{s:>5}{f['rounds']:>8}{f['ratio']:>7.3f}{f['chain']:>8.2f}{f['master']:>8.2f}"
                  f"{f['dearest']:>9.2f}")
        med = {k: statistics.median(r[k] for r in rows) for k in ("ratio", "chain", "master", "dearest")}
        print(f"{label + ' median':<29}{med['ratio']:>7.3f}{med['chain']:>8.2f}{med['master']:>8.2f}"
              f"{med['dearest']:>9.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
