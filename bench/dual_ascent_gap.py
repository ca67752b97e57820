"""How often, and by how much, does dual ascent (Algorithm 1) miss the exact optimum?

Two populations:
  1. random small directed graphs (4-9 nodes, random edge density, weights drawn from integers
     0..3 (ties, zeros) or uniform floats), K = 1..5, every reachable target;
  2. the reference 70x70 map (5 m grid, 12 m range, 6 random boxes), w = c_comm + beta*count
     with random counts, base -> every node, K = 5.
For each (graph, target) where an exact chain exists, dual ascent is either optimal (within
1e-9 relative), suboptimal (gap = its cost / optimum - 1), or fails (returns None).

    python3 bench/dual_ascent_gap.py [--graphs 1000] [--maps 10] [--seed 0]
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np

from swarmctl.core.chain import dual_ascent_detailed, exact_all
from swarmctl.core.geometry import random_boxes
from swarmctl.core.graph import LinearCommModel, build_map_graph


def hull_prediction(cost_by_hops: np.ndarray, k: int) -> float:
    """What Lagrangian theory says Algorithm 1 returns: the cost D_h of the largest h <= k that
    is a vertex of the lower convex hull of the points (h, D_h), D_h = best cost with <= h hops.

    Dual ascent walks alpha through the breakpoints of min_h (D_h + alpha * h); at a breakpoint
    the tie goes to fewer hops, so points on a hull edge but not hull vertices are skipped.
    """
    pts = [(h, float(c)) for h, c in enumerate(cost_by_hops) if np.isfinite(c)]
    hull: list[tuple[int, float]] = []
    for p in pts:
        while len(hull) >= 2:
            (x1, y1), (x2, y2) = hull[-2], hull[-1]
            cross = (x2 - x1) * (p[1] - y1) - (y2 - y1) * (p[0] - x1)
            if cross <= 1e-9 * max(1.0, abs(y1), abs(p[1])):  # drop non-convex and collinear
                hull.pop()
            else:
                break
        hull.append(p)
    return max((p for p in hull if p[0] <= k), key=lambda p: p[0])[1]


class Tally:
    def __init__(self) -> None:
        self.cases = 0
        self.optimal = 0
        self.gaps: list[float] = []
        self.fails: Counter[str] = Counter()
        self.hull_agree = 0
        self.hull_checked = 0

    def check_hull(self, predicted: float, got_cost: float | None) -> None:
        self.hull_checked += 1
        if got_cost is not None and abs(predicted - got_cost) <= 1e-9 * max(1.0, predicted):
            self.hull_agree += 1

    def add(self, best_cost: float, got_cost: float | None, reason: str) -> None:
        self.cases += 1
        if got_cost is None:
            self.fails[reason] += 1
        elif got_cost <= best_cost * (1 + 1e-9) + 1e-12:
            self.optimal += 1
        else:
            self.gaps.append(got_cost / best_cost - 1 if best_cost > 0 else float("inf"))

    def report(self, title: str) -> None:
        sub = len(self.gaps)
        fail = sum(self.fails.values())
        print(f"{title}: {self.cases} feasible (graph, target) cases")
        print(f"  optimal     {self.optimal:7d}  {100 * self.optimal / self.cases:6.2f}%")
        print(f"  suboptimal  {sub:7d}  {100 * sub / self.cases:6.2f}%", end="")
        if sub:
            g = np.array(self.gaps)
            fin = g[np.isfinite(g)]
            zero_opt = f"  (+{len(g) - len(fin)} vs a 0-cost optimum)" if len(fin) < len(g) else ""
            print(f"   gap median {100 * np.median(fin):.1f}%  mean {100 * fin.mean():.1f}%  "
                  f"max {100 * fin.max():.1f}%" + zero_opt)
        else:
            print()
        print(f"  failed      {fail:7d}  {100 * fail / self.cases:6.2f}%   reasons {dict(self.fails)}")
        if self.hull_checked:
            print(f"  dual ascent cost == lower-convex-hull prediction in {self.hull_agree}/{self.hull_checked} cases")


def random_graph(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, int]:
    n = int(rng.integers(4, 10))
    density = rng.uniform(0.15, 0.7)
    mask = rng.random((n, n)) < density
    np.fill_diagonal(mask, False)
    tails, heads = np.nonzero(mask)  # row-major: CSR order
    if rng.random() < 0.5:
        w = rng.integers(0, 4, len(tails)).astype(np.float64)
    else:
        w = rng.uniform(0, 10, len(tails))
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(tails, minlength=n), out=indptr[1:])
    return indptr, heads.astype(np.int64), w, int(rng.integers(0, n)), int(rng.integers(1, 6))


def small_graphs(count: int, seed: int) -> Tally:
    rng = np.random.default_rng(seed)
    tally = Tally()
    for _ in range(count):
        indptr, indices, w, source, k = random_graph(rng)
        n = len(indptr) - 1
        table = exact_all(indptr, indices, w, source, max(n, k))  # all hop counts (hull check)
        for t in range(n):
            if t == source or not np.isfinite(table.cost[k, t]):
                continue
            out = dual_ascent_detailed(indptr, indices, w, source, t, k)
            got = out.chain.cost if out.chain else None
            tally.add(float(table.cost[k, t]), got, out.reason)
            tally.check_hull(hull_prediction(table.cost[:, t], k), got)
    return tally


def paper_maps(count: int, seed: int, beta: float, k: int, max_count: int) -> tuple[Tally, float, float]:
    tally = Tally()
    t_da = t_ex = 0.0
    for s in range(count):
        boxes = random_boxes(70, 70, 6, 5, 15, seed + s, (32.5, 32.5))
        g = build_map_graph((70, 70), 5, (32.5, 32.5), boxes, LinearCommModel())
        rng = np.random.default_rng(1000 + seed + s)
        counts = rng.integers(0, max_count + 1, g.n_nodes)
        w = g.c_comm + beta * counts[g.indices]
        t0 = time.perf_counter()
        table = exact_all(g.indptr, g.indices, w, g.base, k)
        t_ex += time.perf_counter() - t0
        deep = exact_all(g.indptr, g.indices, w, g.base, g.n_nodes - 1)  # for the hull check
        for t in range(g.n_nodes):
            if t == g.base or not np.isfinite(table.cost[k, t]):
                continue
            t0 = time.perf_counter()
            out = dual_ascent_detailed(g.indptr, g.indices, w, g.base, t, k)
            t_da += time.perf_counter() - t0
            got = out.chain.cost if out.chain else None
            tally.add(float(table.cost[k, t]), got, out.reason)
            tally.check_hull(hull_prediction(deep.cost[:, t], k), got)
    return tally, t_da, t_ex


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--graphs", type=int, default=1000)
    ap.add_argument("--maps", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    small_graphs(args.graphs, args.seed).report(f"random graphs ({args.graphs}, 4-9 nodes, K 1..5)")
    for beta, max_count in ((0.0, 0), (1.0, 10), (1.0, 40), (0.5, 10)):
        tally, t_da, t_ex = paper_maps(args.maps, args.seed, beta, 5, max_count)
        tally.report(f"70x70 map, {args.maps} seeds, K=5, beta={beta}, counts U{{0..{max_count}}}")
        print(f"  time: dual ascent {1e3 * t_da / max(tally.cases, 1):.2f} ms/target, "
              f"exact_all {1e3 * t_ex / args.maps:.2f} ms/map (all targets)")


if __name__ == "__main__":
    main()
