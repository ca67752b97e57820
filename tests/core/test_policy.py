"""Policies: where the master steps and what spare UAVs do, on small hand-built maps."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core import chain as chain_mod
from swarmctl.core.geometry import Box
from swarmctl.core.graph import LinearCommModel, build_map_graph
from swarmctl.core.policy import ChapterPolicy, LookaheadPolicy, StepContext, make_policy, reachable_candidates
from swarmctl.core.spares import SpareGrower, far_cm

# 4 x 4 grid, 5 m apart, range 7.5 m: 8-neighbourhood; base at the south-west corner (node 0)
GRID = build_map_graph((20, 20), 5, (2.5, 2.5), (), LinearCommModel(range_m=7.5))
# 8 nodes in a line, range 6 m: a path graph, hop = index
LINE = build_map_graph((40, 5), 5, (2.5, 2.5), (), LinearCommModel(range_m=6))


def ctx_for(g, counts, master_node, k, seed=0, pool_nodes=()):
    counts = np.asarray(counts, dtype=np.int64)
    targets = (g.hop_from_base <= k) & (np.arange(g.n_nodes) != g.base)
    w = g.c_comm + counts[g.indices]

    def chain_to(n):
        c = chain_mod.exact(g.indptr, g.indices, w, g.base, n, k)
        return None if c is None else c.nodes

    return StepContext(g, counts, targets, master_node, k, np.random.default_rng(seed), chain_to, tuple(pool_nodes))


def test_make_policy_names():
    assert isinstance(make_policy("chapter"), ChapterPolicy)
    assert isinstance(make_policy("lookahead"), LookaheadPolicy)
    with pytest.raises(ValueError, match="unknown policy 'greedy'"):
        make_policy("greedy")


def test_candidates_never_include_the_base_and_respect_reach():
    ctx = ctx_for(LINE, np.zeros(8), master_node=1, k=5)
    assert reachable_candidates(ctx).tolist() == [2]  # node 0 is the base
    ctx = ctx_for(LINE, np.zeros(8), master_node=5, k=5)
    assert reachable_candidates(ctx).tolist() == [4]  # node 6 is 6 hops out
    # stranded: the pool shrank to 2 under a master at hop 5: retreat to the nearest node in reach
    ctx = ctx_for(LINE, np.zeros(8), master_node=5, k=2)
    assert reachable_candidates(ctx).tolist() == [2]


@settings(max_examples=200, deadline=None)
@given(counts=st.lists(st.integers(0, 3), min_size=16, max_size=16), master=st.integers(1, 15),
       seed=st.integers(0, 1000))
def test_chapter_step_is_a_least_visited_neighbour(counts, master, seed):
    counts[0] = 0
    ctx = ctx_for(GRID, counts, master, k=5, seed=seed)
    step = ChapterPolicy().master_step(ctx)
    nbrs = [int(n) for n in GRID.neighbors(master) if n != GRID.base]
    assert step in nbrs
    assert counts[step] == min(counts[n] for n in nbrs)


def test_chapter_ties_are_drawn_with_the_seed():
    picks = {ChapterPolicy().master_step(ctx_for(GRID, np.zeros(16), 5, 5, seed=s)) for s in range(30)}
    assert picks == {int(n) for n in GRID.neighbors(5) if n != 0}  # all 7 tied neighbours drawn
    again = [ChapterPolicy().master_step(ctx_for(GRID, np.zeros(16), 5, 5, seed=s)) for s in range(30)]
    assert again == [ChapterPolicy().master_step(ctx_for(GRID, np.zeros(16), 5, 5, seed=s)) for s in range(30)]


def test_chapter_spares_hold_at_the_base():
    ctx = ctx_for(GRID, np.zeros(16), 5, 5)
    assert ChapterPolicy().spares(ctx, [5], 3) == [0, 0, 0]


def test_default_spares_grow_a_connected_tree_least_visited_first_far_first():
    g = GRID
    counts = np.zeros(16, dtype=np.int64)
    counts[[1, 4, 5]] = 3  # visited near the base
    ctx = ctx_for(g, counts, 5, 5)
    occupied = [5]
    picks = LookaheadPolicy().spares(ctx, occupied, 3)
    assert len(picks) == 3 and len(set(picks)) == 3 and 0 not in picks and 5 not in picks
    placed = {0, *occupied}
    for p in picks:
        # each spare is within radio range of the base or of a node taken before it
        assert any(g.has_edge(q, p) for q in placed), (p, placed)
        placed.add(p)
    # the first pick: unvisited and the farthest such node adjacent to node 5 or the base
    frontier = {int(n) for n in g.neighbors(5)} | {int(n) for n in g.neighbors(0)}
    frontier -= {0, 5}
    best = [n for n in frontier if counts[n] == 0]
    far = {n: np.linalg.norm(g.xy_m[n] - g.xy_m[0]) for n in best}
    assert picks[0] in [n for n in best if far[n] == max(far.values())]


def test_default_spares_left_over_hold_at_the_base():
    tiny = build_map_graph((10, 5), 5, (2.5, 2.5), (), LinearCommModel(range_m=6))  # 2 nodes
    ctx = ctx_for(tiny, np.zeros(2), 1, 5)
    assert LookaheadPolicy().spares(ctx, [1], 3) == [0, 0, 0]


@settings(max_examples=60, deadline=None)
@given(counts=st.lists(st.integers(0, 2), min_size=16, max_size=16), master=st.integers(1, 15),
       k=st.integers(1, 5), seed=st.integers(0, 100))
def test_default_step_is_in_reach_and_never_the_base(counts, master, k, seed):
    counts[0] = 0
    ctx = ctx_for(GRID, counts, master, k, seed=seed, pool_nodes=(0, 3))
    step = LookaheadPolicy().master_step(ctx)
    assert step != GRID.base
    assert GRID.hop_from_base[step] <= k


def test_default_step_brings_the_most_unvisited_nodes():
    # line map, 3 UAVs, master on node 2, nodes 1-2 visited: stepping back to 1 brings no
    # unvisited node into the round, stepping on to 3 (hop 3, in reach) brings node 3
    counts = np.array([0, 1, 1, 0, 0, 0, 0, 0])
    ctx = ctx_for(LINE, counts, master_node=2, k=3)
    assert LookaheadPolicy().master_step(ctx) == 3


def plain_grow(g, counts, rng, occupied, n_spares):
    """The spare tree as policy.py grew it before issue 12: the whole frontier sorted per spare."""
    far = np.round(np.linalg.norm(g.xy_m - g.xy_m[g.base], axis=1) * 100).astype(np.int64)
    taken = set(occupied) | {g.base}
    frontier = {int(m) for m in g.neighbors(g.base)}
    for n in occupied:
        frontier.update(int(m) for m in g.neighbors(n))
    picks = []
    for _ in range(n_spares):
        options = np.asarray(sorted(frontier - taken), dtype=np.int64)
        if options.size == 0:
            break
        key = counts[options] * 10**9 - far[options]
        best = options[key == key.min()]
        pick = int(best[0]) if best.size == 1 else int(rng.choice(best))
        picks.append(pick)
        taken.add(pick)
        frontier.update(int(m) for m in g.neighbors(pick))
    return picks


# 12 x 12 grid with two boxes, range 12 m: many equal distances from the base, so many ties
BOXED = build_map_graph((60, 60), 5, (27.5, 27.5), (Box(5, 40, 12, 8), Box(38, 8, 6, 14)),
                        LinearCommModel(range_m=12))


@settings(max_examples=300, deadline=None)
@given(data=st.data(), seed=st.integers(0, 10**6), n_spares=st.integers(0, 30))
def test_spare_grower_grows_the_plain_tree_with_the_same_draws(data, seed, n_spares):
    g = BOXED
    counts = np.asarray(data.draw(st.lists(st.integers(0, 2), min_size=g.n_nodes, max_size=g.n_nodes)))
    counts[g.base] = 0
    occupied = data.draw(st.lists(st.integers(0, g.n_nodes - 1).filter(lambda n: n != g.base), unique=True,
                                  max_size=6))
    a, b = np.random.default_rng(seed), np.random.default_rng(seed)
    want = plain_grow(g, counts, a, occupied, n_spares)
    got = SpareGrower(g, counts, far_cm(g), b).grow(occupied, n_spares)
    assert got == want
    assert b.bit_generator.state == a.bit_generator.state  # the same draws, so later rounds agree
