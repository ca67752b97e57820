"""The cover bound (core/cover_bound.py): its column generation reaches the optimum of the same
linear programme written out over every configuration of small random maps, its exact look finds
the most valuable connected set that enumeration finds, and its rounds never exceed the exact
optimum of any schedule."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from swarmctl.core.cover_bound import best_connected_set, cover_bound
from swarmctl.core.geometry import Box
from swarmctl.core.graph import LinearCommModel, MapGraph, build_map_graph, tether_lower_bound
from swarmctl.core.pocket_bound import pocket_bound_of

from .map_strategies import configurations, exact_rounds, small_maps

maps = small_maps(cols=(2, 4), rows=(1, 3), ranges_m=(5.5, 7.5), max_boxes=3)


def lp_over_every_configuration(g: MapGraph, k: int, min_visits: int) -> float:
    hops = g.hop_from_base
    targets = [int(v) for v in np.flatnonzero((hops >= 1) & (hops <= k))]
    sets = sorted(configurations(g, k), key=sorted)
    a = np.array([[1.0 if v in s else 0.0 for s in sets] for v in targets])
    res = linprog(np.ones(len(sets)), A_ub=-a, b_ub=-float(min_visits) * np.ones(len(targets)), bounds=(0, None),
                  method="highs")
    return float(res.fun)


@settings(max_examples=40, deadline=None)
@given(g=maps, k=st.integers(1, 3), min_visits=st.integers(1, 2), cheap=st.booleans())
def test_the_generated_bound_is_the_programmes_optimum_and_below_every_schedule(g: MapGraph, k: int,
                                                                               min_visits: int, cheap: bool) -> None:
    if min_visits > 1 and g.n_nodes > 9:
        min_visits = 1  # 3^n visit states for the exact schedule search
    hops = g.hop_from_base
    b = cover_bound(g, k, min_visits, cheap_looks=cheap)
    if not ((hops >= 1) & (hops <= k)).any():
        assert b.rounds == 0
        return
    assert b.exact
    assert abs(b.value - lp_over_every_configuration(g, k, min_visits)) <= 1e-6
    assert b.rounds <= exact_rounds(g, k, min_visits)


@settings(max_examples=40, deadline=None)
@given(g=maps, k=st.integers(1, 3), data=st.data())
def test_the_exact_look_finds_the_most_valuable_connected_set(g: MapGraph, k: int, data: st.DataObject) -> None:
    weight = np.asarray(data.draw(st.lists(st.integers(0, 9), min_size=g.n_nodes, max_size=g.n_nodes)), dtype=float)
    weight[g.base] = 0.0
    found, upper, chosen = best_connected_set(g, k, weight)
    sets = configurations(g, k)
    best = max((weight[list(s)].sum() for s in sets), default=0.0)
    assert found == best and upper >= found - 1e-9 and upper <= best + 1e-6
    assert chosen == frozenset() or chosen in sets
    assert weight[list(chosen)].sum() == found


def test_two_arms_need_three_rounds_where_the_ring_bounds_say_two() -> None:
    """K = 3 on seven nodes (a box takes the one north of the base):

        NW  #  N1  N2
        W   B  E1  E2

    Hops: W, E1 1; NW, N1, E2 2; N2 3. Two rounds of three UAVs would do by the rings (tether and
    pocket bounds 2), but the east arm's four nodes need two rounds of their own and the west arm
    one more: the cover programme's optimum is 2.5, so 3 rounds, the exact optimum."""
    g = build_map_graph((20, 10), 5, (7.5, 2.5), [Box(5.5, 5.5, 4.0, 4.0)], LinearCommModel(range_m=5.5))
    hops = g.hop_from_base
    assert sorted(hops.tolist()) == [0, 1, 1, 2, 2, 2, 3]
    assert tether_lower_bound(hops, 3) == 2 == pocket_bound_of(g, 3)
    b = cover_bound(g, 3)
    assert b.exact and abs(b.value - 2.5) <= 1e-6
    assert b.rounds == 3 == exact_rounds(g, 3, 1)
