"""Small random grid maps for the property tests that check planners and bounds by brute force."""

from __future__ import annotations

from collections.abc import Sequence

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
