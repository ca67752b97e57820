"""Chain solver timings on the reference 196-node map and a 40,000-node map (1 km at 5 m).

For each (map, K): targets are drawn among nodes with hop_from_base <= K (half of them at
exactly K, where dual ascent has to work), w = c_comm + 1.0 * count[head] with random counts
0..10. Prints ms per solve and the ratios against `exact` in one run; also the map build time.

    python3 bench/bench_chain.py [--targets 20] [--big-targets 3] [--no-reference-big]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from swarmctl.core.chain import csr_to_networkx, dual_ascent_detailed, exact, exact_all, reference_networkx
from swarmctl.core.geometry import random_boxes
from swarmctl.core.graph import LinearCommModel, MapGraph, build_map_graph


def timed(fn, *args):
    t0 = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0


def build(side_m: float, boxes_count: int, max_box_m: float) -> tuple[MapGraph, float]:
    base = (side_m / 2, side_m / 2)
    boxes = random_boxes(side_m, side_m, boxes_count, 5, max_box_m, 0, base)
    return timed(build_map_graph, (side_m, side_m), 5, base, boxes, LinearCommModel())


def pick_targets(g: MapGraph, k: int, count: int, rng: np.random.Generator) -> list[int]:
    far = np.flatnonzero(g.hop_from_base == k)
    near = np.flatnonzero((g.hop_from_base > 0) & (g.hop_from_base < k))
    half = min(count // 2, len(far))
    picks = list(rng.choice(far, half, replace=False)) + list(
        rng.choice(near, min(count - half, len(near)), replace=False))
    return [int(t) for t in picks]


def bench(name: str, g: MapGraph, k: int, n_targets: int, reference: bool) -> None:
    rng = np.random.default_rng(7)
    counts = rng.integers(0, 11, g.n_nodes)
    w = g.c_comm + 1.0 * counts[g.indices]
    targets = pick_targets(g, k, n_targets, rng)
    t_da = t_ex = t_ref = 0.0
    iters = []
    worse = 0
    for t in targets:
        out, dt = timed(dual_ascent_detailed, g.indptr, g.indices, w, g.base, t, k)
        t_da += dt
        iters.append(out.iterations)
        best, dt = timed(exact, g.indptr, g.indices, w, g.base, t, k)
        t_ex += dt
        if out.chain is None or out.chain.cost > best.cost * (1 + 1e-9):
            worse += 1
    _, t_all = timed(exact_all, g.indptr, g.indices, w, g.base, k)
    if reference:
        nxg, t_conv = timed(csr_to_networkx, g.indptr, g.indices, w)
        for t in targets:
            _, dt = timed(reference_networkx, nxg, g.base, t, k)
            t_ref += dt
    m = len(targets)
    ms = lambda s: 1e3 * s / m  # noqa: E731
    line = (f"{name:>14} K={k:<3d} targets={m:<3d} dual_ascent {ms(t_da):9.2f} ms "
            f"(trees/solve median {int(np.median(iters))}, max {max(iters)}, suboptimal {worse}) | "
            f"exact {ms(t_ex):8.2f} ms | exact_all (every target) {1e3 * t_all:8.2f} ms")
    if reference:
        line += f" | networkx reference {ms(t_ref):9.2f} ms"
    print(line)
    ratio = f"{'':>14} ratios vs exact: dual_ascent x{t_da / t_ex:.1f}"
    if reference:
        ratio += f", networkx reference x{t_ref / t_ex:.1f}"
    print(ratio)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--targets", type=int, default=20)
    ap.add_argument("--big-targets", type=int, default=3)
    ap.add_argument("--no-reference-big", action="store_true", help="skip networkx on 40k nodes")
    args = ap.parse_args()
    maps = {}
    for side_m, n_boxes, max_box_m in ((70, 0, 15), (70, 6, 15), (1000, 0, 30), (1000, 100, 30)):
        g, dt = build(side_m, n_boxes, max_box_m)
        maps[(side_m, n_boxes)] = g
        print(f"build {side_m}x{side_m} m, {n_boxes:3d} boxes: {g.n_nodes:6d} nodes "
              f"{g.n_edges:8d} edges {1e3 * dt:8.1f} ms")
    for k in (5, 20):
        bench("196-node", maps[(70, 0)], k, args.targets, True)
        bench("70m+6 boxes", maps[(70, 6)], k, args.targets, True)
    for k in (5, 20):
        # Dual ascent at K=20 takes minutes per solve on 40,000 nodes: keep the target count low.
        bench("40000-node", maps[(1000, 0)], k, args.big_targets if k == 5 else 1,
              not args.no_reference_big)


if __name__ == "__main__":
    main()
