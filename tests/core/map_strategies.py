"""Small random grid maps for the property tests that check planners and bounds by brute force, and
the brute force: every configuration of a round, and the fewest rounds of any schedule."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from hypothesis import strategies as st

from swarmctl.core.geometry import Box
from swarmctl.core.graph import LinearCommModel, MapGraph, build_map_graph


def small_maps(cols: tuple[int, int], rows: tuple[int, int], ranges_m: Sequence[float],
               max_boxes: int) -> st.SearchStrategy[MapGraph]:
    """5 m grids of cols x rows nodes, the base on any node, up to max_boxes one-node boxes
    (never on the base)."""

    @st.composite
    def maps(draw: st.DrawFn) -> MapGraph:
        c, r = draw(st.integers(*cols)), draw(st.integers(*rows))
        range_m = draw(st.sampled_from(list(ranges_m)))
        base = (2.5 + 5 * draw(st.integers(0, c - 1)), 2.5 + 5 * draw(st.integers(0, r - 1)))
        boxes = []
        for _ in range(draw(st.integers(0, max_boxes))):
            x, y = draw(st.integers(0, c - 1)) * 5.0, draw(st.integers(0, r - 1)) * 5.0
            if abs(x + 2.5 - base[0]) > 1 or abs(y + 2.5 - base[1]) > 1:
                boxes.append(Box(x + 0.5, y + 0.5, 4.0, 4.0))
        return build_map_graph((5 * c, 5 * r), 5, base, boxes, LinearCommModel(range_m=range_m))

    return maps()


def configurations(g: MapGraph, k: int) -> set[frozenset[int]]:
    """Every node set S (base excluded) with 1 <= |S| <= k and S + base connected."""
    out: set[frozenset[int]] = set()
    frontier = {frozenset()}
    for _ in range(k):
        grown = set()
        for s in frontier:
            for n in {int(v) for m in (g.base, *s) for v in g.neighbors(m)} - s - {g.base}:
                grown.add(s | {n})
        out |= grown
        frontier = grown
    return out


def exact_rounds(g: MapGraph, k: int, min_visits: int) -> int:
    hops = g.hop_from_base
    targets = [int(n) for n in np.flatnonzero((hops >= 1) & (hops <= k))]
    if not targets:
        return 0
    index = {n: i for i, n in enumerate(targets)}
    # a configuration's visits as a vector over the targets; keep the maximal ones only
    moves = {tuple(int(n in s) for n in targets) for s in configurations(g, k)}
    moves = {m for m in moves if not any(o != m and all(a <= b for a, b in zip(m, o, strict=True)) for o in moves)}
    start = (0,) * len(index)
    seen, level, rounds = {start}, {start}, 0
    while True:
        rounds += 1
        nxt = set()
        for state in level:
            for m in moves:
                s = tuple(min(min_visits, a + b) for a, b in zip(state, m, strict=True))
                if min(s) == min_visits:
                    return rounds
                if s not in seen:
                    seen.add(s)
                    nxt.add(s)
        level = nxt
