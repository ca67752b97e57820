"""The patrol's cover cycle (core/cover_cycle.py): its trees against every configuration of small
random maps and against the exact fewest rounds (brute force), the play rule against a patrol
replayed on a clock, and the planner's patrol holding the worst idleness to the cycle's length."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.bench.coverage import FAMILIES, family_mission, load_families
from swarmctl.core import policy_reach
from swarmctl.core.cover_cycle import cover_cycle, greedy_cover, pick, prune, tree_nodes, tree_of_set
from swarmctl.core.graph import MapGraph
from swarmctl.core.policy import StepContext
from swarmctl.core.policy_reach import ReachPolicy
from swarmctl.core.rounds import PlannerConfig, RoundPlanner
from swarmctl.core.tree_plan import Layers, Tree
from swarmctl.world import build_world

from .map_strategies import configurations, small_maps

maps = small_maps(cols=(2, 5), rows=(2, 4), ranges_m=(5.5, 7.5), max_boxes=2)


def targets_of(g: MapGraph, k: int) -> np.ndarray:
    return (g.hop_from_base >= 1) & (g.hop_from_base <= k)


def assert_valid(g: MapGraph, k: int, t: Tree, configs: set[frozenset[int]] | None = None) -> None:
    assert t.chain[0] == g.base and len(t.chain) - 1 <= k
    for a, b in itertools.pairwise(t.chain):
        assert b in g.neighbors(a).tolist(), f"chain hop {a}-{b} is no link"
    s = tree_nodes(t)
    assert len(s) == len(t.chain) - 1 + len(t.spares) and len(s) <= k and g.base not in s
    if configs is not None:
        assert s in configs


@settings(max_examples=60, deadline=None)
@given(g=maps, k=st.integers(1, 4))
def test_the_cycle_covers_every_target_with_connected_trees_and_no_spare_tree(g, k):
    targets = targets_of(g, k)
    cycle = cover_cycle(g, Layers.of(g), k, targets)
    if not targets.any():
        assert cycle == ()
        return
    configs = configurations(g, k)
    for t in cycle:
        assert_valid(g, k, t, configs)
    held = [tree_nodes(t) & set(np.flatnonzero(targets).tolist()) for t in cycle]
    assert set().union(*held) == set(np.flatnonzero(targets).tolist())
    for i, h in enumerate(held):  # each tree holds a target no other tree holds (pruned)
        assert h - set().union(*(o for j, o in enumerate(held) if j != i))
    assert len(cycle) <= len(prune(greedy_cover(g, Layers.of(g), k, targets), targets))


@settings(max_examples=60, deadline=None)
@given(g=maps, k=st.integers(1, 4), data=st.data())
def test_a_connected_set_becomes_a_tree_over_the_same_tree_nodes(g, k, data):
    configs = sorted(configurations(g, k), key=sorted)
    if not configs:
        return
    s = data.draw(st.sampled_from(configs))
    t = tree_of_set(g, s)
    assert tree_nodes(t) == s
    assert_valid(g, k, t)
    # the chain ends on a node deepest from the base inside the set (breadth first over it)
    depth = {g.base: 0}
    frontier = [g.base]
    while frontier:
        nxt = []
        for u in frontier:
            for v in g.neighbors(u).tolist():
                if v in s and v not in depth:
                    depth[v] = depth[u] + 1
                    nxt.append(v)
        frontier = nxt
    assert len(t.chain) - 1 == max(depth.values())


def play(cycle: tuple[Tree, ...], targets: np.ndarray, rounds: int, durations_s: list[float],
         period_s: np.ndarray) -> tuple[list[int], dict[int, int]]:
    """A patrol on a clock: each round plays `pick` on the period-weighted idleness; returns the
    picks and every target's longest gap in rounds after the first pass."""
    last_s = np.zeros(len(targets))
    last_r = np.zeros(len(targets), dtype=np.int64)
    seen = np.zeros(len(targets), dtype=bool)
    now_s = 0.0
    picks: list[int] = []
    worst: dict[int, int] = {}
    for r in range(rounds):
        weight = np.where(targets, (now_s - last_s) / period_s, 0.0)
        i = pick(cycle, weight)
        picks.append(i)
        now_s += durations_s[r % len(durations_s)]
        for v in tree_nodes(cycle[i]):
            if targets[v]:
                if seen[v]:
                    worst[v] = max(worst.get(v, 0), r + 1 - int(last_r[v]))
                seen[v], last_s[v], last_r[v] = True, now_s, r + 1
    return picks, worst


@settings(max_examples=40, deadline=None)
@given(g=maps, k=st.integers(2, 4), durations=st.lists(st.floats(1.0, 30.0), min_size=1, max_size=7))
def test_with_one_period_the_play_rule_plays_the_cycle_in_order(g, k, durations):
    targets = targets_of(g, k)
    cycle = cover_cycle(g, Layers.of(g), k, targets)
    if not cycle:
        return
    n = len(cycle)
    picks, worst = play(cycle, targets, 3 * n, durations, np.ones(len(targets)))
    assert picks == list(range(n)) * 3
    assert max(worst.values()) <= n  # the patrol's worst idleness: the cycle's length


def test_a_hot_spot_comes_round_more_often():
    """One target with a period a quarter of the others': the tree holding it plays more often
    than any other, and the hot spot waits less than the rest."""
    g = build_world(family_mission(FAMS["edge-open"], 0), 0, policy="reach").graph
    k = 4
    targets = targets_of(g, k)
    cycle = cover_cycle(g, Layers.of(g), k, targets)
    hot = max(tree_nodes(cycle[-1]) & set(np.flatnonzero(targets).tolist()))
    period = np.full(len(targets), 4.0)
    period[hot] = 1.0
    picks, worst = play(cycle, targets, 10 * len(cycle), [10.0], period)
    plays = np.bincount(picks, minlength=len(cycle))
    holder = [i for i, t in enumerate(cycle) if hot in tree_nodes(t)]
    others = [i for i in range(len(cycle)) if i not in holder]
    assert plays[holder].sum() >= 2 * plays[others].max()
    assert worst[hot] < max(worst.values())


FAMS = {f["name"]: f for f in load_families(FAMILIES)}


def test_the_integer_programme_shortens_the_greedy_on_a_corridor_map():
    """edge-corridor seed 1 (docs/patrol.md): the greedy covers in 35 rounds, the
    cycle from the cover programme's columns in 34 (the cover bound proves 33 at least)."""
    g = build_world(family_mission(FAMS["edge-corridor"], 1), 0, policy="reach").graph
    k = 8
    targets = targets_of(g, k)
    greedy = prune(greedy_cover(g, Layers.of(g), k, targets), targets)
    cycle = cover_cycle(g, Layers.of(g), k, targets)
    assert len(cycle) < len(greedy)
    for t in cycle:
        assert_valid(g, k, t)
    assert set().union(*(tree_nodes(t) for t in cycle)) >= set(np.flatnonzero(targets).tolist())
    assert len(cover_cycle(g, Layers.of(g), k, targets, improve=False)) == len(greedy)


def test_the_planners_patrol_repeats_the_cycle_and_resumes_it_from_a_checkpoint():
    """`reach` in patrol mode: after the first pass each round's configuration is the one L rounds
    before it, the steady-state worst idleness is L rounds, and a planner restored from a
    checkpoint mid-cycle plans the same rounds."""
    g = build_world(family_mission(FAMS["corner-corridor"], 0), 0, policy="reach").graph
    uavs = ("a", "b", "c")
    cfg = PlannerConfig(policy="reach", mode="patrol", seed=0)
    p = RoundPlanner(g, uavs, cfg)
    assert isinstance(p.policy, ReachPolicy)
    cycle = p.policy.cycle(g, 3, p.counts.targets())
    n = len(cycle)
    assert n > 2
    seen: list[frozenset[int]] = []
    snap = None
    t_s = 0.0
    for r in range(3 * n):
        if r == n + 1:
            snap = p.snapshot()
        plan = p.plan()
        seen.append(frozenset(plan.assignment.values()) - {g.base})
        t_s += 7.0 + (r % 3)  # rounds of different lengths: the cycle is kept in seconds too
        p.commit(plan, dict(plan.assignment), t_s=t_s)
    assert all(seen[r] == seen[r - n] for r in range(n, 3 * n))
    assert {frozenset(tree_nodes(t)) for t in cycle} == set(seen[:n])
    assert p.idleness.stats(steady=True).max_rounds == n
    q = RoundPlanner(g, uavs, cfg)
    assert snap is not None
    q.restore(snap)
    assert frozenset(q.plan().assignment.values()) - {g.base} == seen[n + 1]


def test_prune_drops_the_trees_the_others_cover_fewest_targets_first():
    targets = np.ones(8, dtype=bool)
    targets[0] = False  # the base
    a, b = Tree((0, 1, 2), (3,), 0.0), Tree((0, 4, 5), (6,), 0.0)
    c = Tree((0, 1), (4,), 0.0)  # both of its targets held by a and b
    d = Tree((0, 1, 2, 3), (5, 7), 0.0)  # holds 7, which nobody else does
    assert prune([a, c, b, d], targets) == [b, d]  # c goes first (fewest), then a (d holds 1, 2, 3)
    assert prune([a, b], targets) == [a, b]
    assert prune([Tree((0,), (), 0.0), a], targets) == [a]  # a tree holding no target


def test_without_idleness_the_policy_plays_the_tree_holding_the_lowest_level():
    """A caller that passes staleness levels only: the level (0 stalest) decides the tree."""
    g = build_world(family_mission(FAMS["corner-corridor"], 0), 0, policy="reach").graph
    targets = targets_of(g, 3)
    policy = ReachPolicy()
    cycle = policy.cycle(g, 3, targets)
    stale = max(tree_nodes(cycle[2]) - set().union(*(tree_nodes(t) for j, t in enumerate(cycle) if j != 2)))
    levels = np.where(targets, 20, 32).astype(np.int64)
    levels[stale] = 0
    ctx = StepContext(g, levels, targets, g.base, 3, np.random.default_rng(0), lambda n: None, staleness=True)
    assert policy.configuration(ctx) == cycle[2]
    ctx.max_hops = 0  # nothing in reach: no tree (the planner then holds the master's node)
    assert policy.configuration(ctx) is None


def test_a_map_too_big_for_a_cycle_patrols_by_chasing_the_stalest_tree_nodes(monkeypatch):
    """Above MAX_CYCLE_TARGETS no cycle is made (its cost would stall the round loop): the patrol
    plans each round's tree for the stalest level, as before the cycle."""
    g = build_world(family_mission(FAMS["corner-corridor"], 0), 0, policy="reach").graph
    uavs = ("a", "b", "c")
    cfg = PlannerConfig(policy="reach", mode="patrol", seed=0)
    made: list[int] = []
    real = policy_reach.cover_cycle
    monkeypatch.setattr(policy_reach, "cover_cycle", lambda *a, **kw: made.append(1) or real(*a, **kw))
    small = RoundPlanner(g, uavs, cfg)
    small.plan()
    assert made  # within the limit: the cycle is made
    made.clear()
    monkeypatch.setattr(policy_reach, "MAX_CYCLE_TARGETS", int(small.counts.targets().sum()) - 1)
    p = RoundPlanner(g, uavs, cfg)
    visited = np.zeros(g.n_nodes, dtype=bool)
    for r in range(60):
        plan = p.plan()
        assert plan.solver == "tree"
        out = p.commit(plan, dict(plan.assignment), t_s=10.0 * (r + 1))
        visited[list(out.visits)] = True
    assert not made
    assert visited[p.counts.targets()].all()  # the chase still patrols the whole map


@settings(max_examples=40, deadline=None)
@given(g=maps, k=st.integers(1, 4))
def test_single_coverage_flies_the_cycle_in_order_skipping_trees_with_nothing_left(g, k):
    """visits mode: each round the first tree of the cycle still holding a target not visited,
    so coverage takes at most the cycle's length."""
    uavs = tuple(f"u{i}" for i in range(k))
    p = RoundPlanner(g, uavs, PlannerConfig(policy="reach", seed=0))
    assert isinstance(p.policy, ReachPolicy)
    cycle = p.policy.cycle(g, k, p.counts.targets())
    if not cycle:
        return
    trees = [tree_nodes(t) for t in cycle]
    order: list[int] = []
    while not p.covered():
        plan = p.plan()
        order.append(trees.index(frozenset(plan.assignment.values()) - {g.base}))
        p.commit(plan, dict(plan.assignment))
        assert len(order) <= len(cycle)
    assert order == sorted(order)
    for i in set(range(len(cycle))) - set(order):  # a tree skipped: the earlier ones had covered it
        assert trees[i] & set(np.flatnonzero(p.counts.targets()).tolist()) <= set().union(
            *(trees[j] for j in order if j < i))


def test_a_pool_that_shrinks_and_grows_flies_the_cycle_of_its_size():
    """A UAV leaves mid-patrol and rejoins: each round is a tree of the cycle for the pool of that
    round (no tree of another pool size), and the patrol goes on covering."""
    g = build_world(family_mission(FAMS["edge-corridor"], 0), 0, policy="reach").graph
    uavs = tuple(f"u{i}" for i in range(8))
    p = RoundPlanner(g, uavs, PlannerConfig(policy="reach", mode="patrol", seed=0))
    assert isinstance(p.policy, ReachPolicy)
    t_s = 0.0
    sizes = []
    for r in range(90):
        if r == 30:
            assert p.apply_event("u3", "leave")
        if r == 60:
            assert p.apply_event("u3", "rejoin")
        plan = p.plan()
        k = len(plan.available)
        sizes.append(k)
        cycle = [tree_nodes(t) for t in p.policy.cycle(g, k, p.counts.targets())]
        assert frozenset(plan.assignment.values()) - {g.base} in cycle, r
        t_s += 10.0
        reached = {u: n for u, n in plan.assignment.items()}
        p.commit(plan, reached, t_s=t_s)
    assert sizes[:30] == [8] * 30 and set(sizes[30:60]) == {7} and sizes[60:] == [8] * 30
