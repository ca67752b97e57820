"""Planner time per round on a city-scale map: 1 km x 1 km at 5 m (38,763 free nodes after 100
random 5-30 m obstacles), 20 UAVs, both policies on the exact solver, with the plain networkx
reference of the same rounds where it takes seconds (the chapter policy).

    python3 bench/city_round.py

A thin wrapper of `swarmctl bench planner` (swarmctl/bench/planner.py), which runs every map
size, range, swarm size, policy and solver, dual ascent (the default solver) included.
"""

from __future__ import annotations

from swarmctl.bench.planner import build_map, run_case
from swarmctl.bench.planner_reference import ReferenceMap


def main(rounds: int = 20) -> None:
    built = build_map(40_000, 12.0)
    ref = ReferenceMap.of(built.graph)
    g = built.graph
    for policy in ("lookahead", "chapter"):
        row = run_case(built, ref if policy == "chapter" else None, 20, policy, "exact", rounds, 3)
        ref_ms = row["reference_round_ms_median"]
        vs = f"  reference {ref_ms:.0f} ms/round (ours / reference {row['ratio']:.4f})" if ref_ms else ""
        print(f"{policy:<8} nodes {g.n_nodes}  edges {g.n_edges}  build {built.build_s:.2f} s "
              f"({built.build_mb:.0f} MB peak)  plan+commit {row['round_ms_median']:.1f} ms/round "
              f"(median of {row['rounds_measured']}){vs}")


if __name__ == "__main__":
    main()
