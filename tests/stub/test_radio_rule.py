"""The radio medium's pure rule (sitl_stub/radio.py): who is joined to the base, over how many
hops, against a brute-force oracle; the hard edge at range_m; boxes; the soft edge; SiK units."""

from __future__ import annotations

import math
from collections import deque

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sitl_stub.radio import (
    BASE,
    MIN_DELIVERY_P,
    Box,
    Point,
    RadioModel,
    link,
    routes,
    sik_noise,
    sik_rssi,
)

coord = st.floats(min_value=-60.0, max_value=60.0, allow_nan=False)
height = st.floats(min_value=0.0, max_value=30.0, allow_nan=False)
point = st.tuples(coord, coord, height)


def bfs_hops(base: Point, radios: dict[int, Point], range_m: float) -> dict[int, int]:
    """The oracle: breadth-first search over the graph of radios within range_m (3-D) of each other."""
    where = {BASE: base, **radios}
    hops = {BASE: 0}
    todo = deque([BASE])
    while todo:
        here = todo.popleft()
        for there, p in where.items():
            if there not in hops and math.dist(where[here], p) <= range_m:
                hops[there] = hops[here] + 1
                todo.append(there)
    return {k: h for k, h in hops.items() if k != BASE}


@settings(max_examples=300, deadline=None)
@given(
    range_m=st.floats(min_value=5.0, max_value=50.0),
    base=point,
    spots=st.lists(point, max_size=9),
)
def test_joined_and_hop_counts_match_a_bfs_over_the_radios_in_range(
    range_m: float, base: Point, spots: list[Point]
) -> None:
    radios = {sysid: p for sysid, p in enumerate(spots, start=1)}
    got = routes(RadioModel(range_m), base, radios)
    want = bfs_hops(base, radios, range_m)
    assert {k: r.hops for k, r in got.items()} == want
    where = {BASE: base, **radios}
    for sysid, r in got.items():
        assert r.path[0] == sysid and r.path[-1] == BASE and len(set(r.path)) == len(r.path)
        assert all(math.dist(where[a], where[b]) <= range_m for a, b in zip(r.path, r.path[1:], strict=False))
        assert r.delivery_p == 1.0  # the hard edge delivers every datagram of a joined vehicle


@settings(max_examples=100, deadline=None)
@given(base=point, spots=st.lists(point, max_size=7))
def test_the_same_positions_give_the_same_routes_whatever_the_order_of_the_radios(
    base: Point, spots: list[Point]
) -> None:
    radios = {sysid: p for sysid, p in enumerate(spots, start=1)}
    backwards = dict(reversed(list(radios.items())))
    assert routes(RadioModel(25.0), base, radios) == routes(RadioModel(25.0), base, backwards)


def test_the_hard_edge_holds_exactly_at_range_m_in_3d_and_not_a_hair_beyond() -> None:
    model = RadioModel(5.0)
    base = (0.0, 0.0, 2.0)  # an antenna 2 m up
    at_edge = (3.0, 0.0, 6.0)  # 3-4-5: exactly 5 m away in 3-D, 3 m on the ground plane
    assert math.dist(base, at_edge) == 5.0
    assert routes(model, base, {1: at_edge})[1].hops == 1
    beyond = (3.0, 0.0, math.nextafter(6.0, math.inf))
    assert routes(model, base, {1: beyond}) == {}
    # the ground plane would say 3 m: the height counts
    assert routes(model, base, {1: (3.0, 0.0, 12.0)}) == {}


def test_a_relay_joins_a_vehicle_beyond_the_base_and_the_chain_breaks_without_it() -> None:
    model = RadioModel(10.0)
    base = (0.0, 0.0, 0.0)
    far, relay = (18.0, 0.0, 0.0), (9.0, 0.0, 0.0)
    joined = routes(model, base, {1: relay, 2: far})
    assert joined[2].path == (2, 1, BASE) and joined[2].hops == 2
    assert joined[1].path == (1, BASE)
    assert set(routes(model, base, {2: far})) == set()


def test_the_fewest_hops_win_and_ties_break_on_the_radios_keys() -> None:
    model = RadioModel(10.0)
    base = (0.0, 0.0, 0.0)
    # two relays, both in range of the base and of the far vehicle: the lower key relays
    radios = {3: (16.0, 0.0, 0.0), 5: (8.0, 1.0, 0.0), 4: (8.0, -1.0, 0.0)}
    assert routes(model, base, radios)[3].path == (3, 4, BASE)


def test_a_box_between_blocks_the_link_and_a_relay_round_it_joins() -> None:
    wall = Box(4.0, -5.0, 6.0, 5.0)  # 2 m thick, 10 m wide, taller than any radio
    model = RadioModel(30.0, boxes=(wall,))
    base, behind = (0.0, 0.0, 0.0), (20.0, 0.0, 0.0)
    lk = link(model, BASE, base, 1, behind)
    assert lk.boxes_crossed == 1 and lk.delivery_p == 0.0  # 20 dB: 3 m of reach left, 20 m needed
    assert routes(model, base, {1: behind}) == {}
    round_it = (5.0, 12.0, 0.0)  # north of the wall, in sight of both
    assert routes(model, base, {1: behind, 2: round_it})[1].path == (1, 2, BASE)


def test_a_link_over_a_low_box_or_along_its_wall_is_not_blocked() -> None:
    low = Box(4.0, -5.0, 6.0, 5.0, top_m=3.0)
    model = RadioModel(30.0, boxes=(low,))
    assert link(model, BASE, (0.0, 0.0, 10.0), 1, (20.0, 0.0, 10.0)).boxes_crossed == 0  # over it
    assert link(model, BASE, (0.0, 0.0, 1.0), 1, (20.0, 0.0, 1.0)).boxes_crossed == 1  # through it
    # the planner's rule: grazing a wall or touching the top is not crossing
    assert link(model, BASE, (0.0, 5.0, 1.0), 1, (20.0, 5.0, 1.0)).boxes_crossed == 0
    assert link(model, BASE, (0.0, 0.0, 3.0), 1, (20.0, 0.0, 3.0)).boxes_crossed == 0


def test_a_box_costs_obstacle_loss_db_of_margin() -> None:
    wall = Box(4.0, -5.0, 6.0, 5.0)
    clear, blocked = RadioModel(100.0), RadioModel(100.0, boxes=(wall,), obstacle_loss_db=6.0)
    a, b = (0.0, 0.0, 0.0), (20.0, 0.0, 0.0)
    assert link(clear, BASE, a, 1, b).margin_db - link(blocked, BASE, a, 1, b).margin_db == pytest.approx(6.0)


def test_the_soft_edge_is_one_half_at_range_m_without_shadowing_and_fades_past_it() -> None:
    model = RadioModel(10.0, soft_edge=True, shadowing_sigma_db=0.0)
    assert link(model, BASE, (0.0, 0.0, 0.0), 1, (10.0, 0.0, 0.0)).delivery_p == pytest.approx(0.5)
    nearer = link(model, BASE, (0.0, 0.0, 0.0), 1, (8.0, 0.0, 0.0)).delivery_p
    farther = link(model, BASE, (0.0, 0.0, 0.0), 1, (12.0, 0.0, 0.0)).delivery_p
    assert 0.5 < nearer < 1.0 and MIN_DELIVERY_P < farther < 0.5
    r = routes(model, (0.0, 0.0, 0.0), {1: (12.0, 0.0, 0.0)})
    assert r[1].delivery_p == pytest.approx(farther)
    assert routes(model, (0.0, 0.0, 0.0), {1: (40.0, 0.0, 0.0)}) == {}  # below MIN_DELIVERY_P: unused


def test_soft_edge_shadowing_is_seeded_per_pair_of_radios() -> None:
    a, b = (0.0, 0.0, 0.0), (9.0, 0.0, 0.0)
    m0, m1 = RadioModel(10.0, soft_edge=True, seed=0), RadioModel(10.0, soft_edge=True, seed=1)
    assert link(m0, 1, a, 2, b) == link(m0, 2, b, 1, a)  # symmetric
    assert link(m0, 1, a, 2, b) == link(RadioModel(10.0, soft_edge=True, seed=0), 1, a, 2, b)
    assert link(m0, 1, a, 2, b).margin_db != link(m1, 1, a, 2, b).margin_db
    assert link(m0, 1, a, 2, b).margin_db != link(m0, 1, a, 3, b).margin_db


def test_the_soft_edge_routes_round_a_weak_link_by_expected_transmissions() -> None:
    model = RadioModel(10.0, soft_edge=True, shadowing_sigma_db=0.0)
    base = (0.0, 0.0, 0.0)
    # one long hop of 11 m (p < 0.5, ETX > 2) or two short hops of 5.5 m (p > 0.9 each)
    r = routes(model, base, {1: (11.0, 0.0, 0.0), 2: (5.5, 0.0, 0.0)})
    assert r[1].path == (1, 2, BASE)
    assert r[1].delivery_p == pytest.approx(r[2].delivery_p ** 2)


def test_sik_units_rise_with_the_margin_and_the_edge_reads_just_above_the_noise() -> None:
    assert sik_noise() < sik_rssi(0.0) < sik_rssi(10.0) < sik_rssi(40.0) <= 254
    assert sik_rssi(-200.0) == 0 and sik_rssi(500.0) == 254
    # SiK: dBm = units / 1.9 - 127; the edge is -115 dBm, the noise floor -121 dBm
    assert sik_rssi(0.0) / 1.9 - 127 == pytest.approx(-115.0, abs=0.5)


def test_bad_models_are_refused() -> None:
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError):
            RadioModel(bad)
    with pytest.raises(ValueError):
        Box(5.0, 0.0, 4.0, 1.0)
    with pytest.raises(ValueError):
        routes(RadioModel(10.0), (0.0, 0.0, 0.0), {BASE: (1.0, 0.0, 0.0)})
