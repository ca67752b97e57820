"""The pocket bound (core/pocket_bound.py) against the exact optimum of small random maps
(map_strategies.exact_rounds: every configuration enumerated, then a search over visit counts)."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core.geometry import Box
from swarmctl.core.graph import LinearCommModel, MapGraph, build_map_graph, tether_lower_bound
from swarmctl.core.pocket_bound import pocket_bound_of, pocket_lower_bound, reach_depth

from .map_strategies import exact_rounds, small_maps

maps = small_maps(cols=(2, 4), rows=(1, 3), ranges_m=(5.5, 7.5), max_boxes=3)


@settings(max_examples=60, deadline=None)
@given(g=maps, k=st.integers(1, 3), min_visits=st.integers(1, 2))
def test_the_bound_lies_between_the_tether_bound_and_the_optimum(g: MapGraph, k: int, min_visits: int) -> None:
    if min_visits > 1 and g.n_nodes > 9:
        min_visits = 1  # 3^n visit states: the search stays small
    hops = g.hop_from_base
    bound = pocket_bound_of(g, k, min_visits)
    assert bound is not None
    assert tether_lower_bound(hops[(hops >= 0) & (hops <= k)], k, min_visits) <= bound <= exact_rounds(g, k, min_visits)


def reach_depth_by_search(g: MapGraph) -> list[int]:
    """For each node u at hop i: the deepest node reached from u by a walk whose later nodes all
    stand above ring i (depth-first search per node)."""
    hops = g.hop_from_base
    out = []
    for u in range(g.n_nodes):
        i = int(hops[u])
        best, stack, seen = i, [int(v) for v in g.neighbors(u) if hops[v] > i], set()
        while stack:
            v = stack.pop()
            if v in seen:
                continue
            seen.add(v)
            best = max(best, int(hops[v]))
            stack += [int(w) for w in g.neighbors(v) if hops[w] > i and w not in seen]
        out.append(best if i >= 0 else -1)
    return out


@settings(max_examples=60, deadline=None)
@given(g=maps)
def test_reach_depth_is_the_deepest_hop_a_node_leads_to_above_its_ring(g: MapGraph) -> None:
    assert reach_depth(g.indptr, g.indices, g.hop_from_base).tolist() == reach_depth_by_search(g)


def pocket_map() -> MapGraph:
    """Five nodes on a 4 x 2 grid (boxes take the other three):

        .  .  N  .
        W  B  E  F

    With K = 2: W, E at hop 1, F, N at hop 2. The tether bound is 2 (two UAVs a round, one at
    hop 2 at most). But a round that reaches F or N stands on E, so W, a pocket, gets no UAV in
    those two rounds: 3 rounds are needed, and the pocket bound says so."""
    boxes = [Box(0.5, 5.5, 4.0, 4.0), Box(5.5, 5.5, 4.0, 4.0), Box(15.5, 5.5, 4.0, 4.0)]
    return build_map_graph((20, 10), 5, (7.5, 2.5), boxes, LinearCommModel(range_m=5.5))


def test_a_pocket_raises_the_bound_above_the_tether_bound_to_the_optimum() -> None:
    g = pocket_map()
    hops = g.hop_from_base
    assert g.n_nodes == 5 and sorted(hops.tolist()) == [0, 1, 1, 2, 2]
    assert tether_lower_bound(hops, 2) == 2
    assert pocket_bound_of(g, 2) == 3 == exact_rounds(g, 2, 1)


def test_no_target_and_too_many_uavs() -> None:
    g = build_map_graph((5, 5), 5, (2.5, 2.5), [], LinearCommModel(range_m=5.5))
    assert pocket_lower_bound(g.indptr, g.indices, g.hop_from_base, 3) == 0
    g = pocket_map()
    assert pocket_lower_bound(g.indptr, g.indices, g.hop_from_base, 41) is None
