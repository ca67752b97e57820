"""core.mesh: a round's spares are placed where the base still hears them (fake plans, no I/O),
checked against a brute-force flood fill over every radio."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core.mesh import keep_spares_in_mesh
from swarmctl.core.rounds import RoundPlan

GRID = np.array([(x * 5.0 + 2.5, y * 5.0 + 2.5) for y in range(8) for x in range(8)])
BASE = (2.5, 2.5, 4.0)


def plan(chain: tuple[int, ...], holders: list[str], spares: dict[str, int]) -> RoundPlan:
    assignment = dict(zip(holders, chain[1:], strict=True)) | spares
    return RoundPlan(1, holders[-1], chain[-1], chain, assignment, chain[1:-1], tuple(spares.values()),
                     tuple(assignment), 0.0, 0.0, 0.0, "test")


def heard(p: RoundPlan, layers: dict[str, float], range_m: float) -> set[str]:
    pts = {u: (GRID[n][0], GRID[n][1], layers[u]) for u, n in p.assignment.items()}
    seen: set[str] = set()
    todo = [BASE]
    while todo:
        here = todo.pop()
        for u, q in pts.items():
            if u not in seen and math.dist(here, q) <= range_m:
                seen.add(u)
                todo.append(q)
    return seen


def test_a_spare_out_of_the_mesh_moves_to_the_nearest_node_it_is_heard_from() -> None:
    layers = {"a": 10.0, "m": 12.0, "s": 14.0}
    p = plan((0, 1, 2), ["a", "m"], {"s": 63})  # the far corner: nobody hears it
    kept, moved = keep_spares_in_mesh(p, GRID, np.ones(64, dtype=bool), BASE, layers, 15.0, {"s": 0})
    assert heard(kept, layers, 15.0) == {"a", "m", "s"}
    assert [(m.uav, m.planned_node) for m in moved] == [("s", 63)]
    assert kept.assignment["a"] == 1 and kept.assignment["m"] == 2  # the chain is not touched
    # the nearest node to the corner the chain's radios still reach
    ok = [n for n in range(64) if n not in (1, 2) and min(
        math.dist((GRID[n][0], GRID[n][1], 14.0), q) for q in [BASE, (*GRID[1], 10.0), (*GRID[2], 12.0)]) <= 15.0]
    assert kept.assignment["s"] == min(ok, key=lambda n: math.dist(GRID[n], GRID[63]))


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.integers(1, 4), st.lists(st.integers(0, 63), min_size=1, max_size=4, unique=True),
       st.floats(9.0, 25.0))
def test_every_uav_is_heard_after_the_rule(hops: int, spare_nodes: list[int], range_m: float) -> None:
    chain = tuple(range(hops + 1))  # along the bottom row from the base's node
    holders = [f"h{i}" for i in range(hops)]
    spares = {f"s{i}": n for i, n in enumerate(spare_nodes) if n not in chain}
    if not spares:
        return
    layers = {u: 10.0 + 2.0 * i for i, u in enumerate([*holders, *spares])}
    p = plan(chain, holders, spares)
    if heard(plan(chain, holders, {}), layers, range_m) != set(holders):
        return  # the chain itself is not heard: not a plan the planner makes
    kept, moved = keep_spares_in_mesh(p, GRID, np.ones(64, dtype=bool), BASE, layers, range_m, {})
    assert heard(kept, layers, range_m) == set(kept.assignment)
    assert len(set(kept.assignment.values())) == len(kept.assignment)  # one UAV a node
    before = heard(p, layers, range_m)
    for u in set(spares) & before:  # a spare heard where the planner put it keeps its node
        assert kept.assignment[u] == p.assignment[u]
    assert {m.uav for m in moved} <= set(spares) - before
