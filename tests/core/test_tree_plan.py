"""The `reach` policy's whole-swarm tree (core/tree_plan.py), checked by brute force on small
random maps: the ring value against its formula, the layered best paths against every
hop-shortest path, the greedy spares against a re-scan, and the chosen tree against every
candidate master's tree."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core.geometry import Box
from swarmctl.core.graph import LinearCommModel, MapGraph, build_map_graph
from swarmctl.core.rounds import PlannerConfig, RoundPlanner
from swarmctl.core.tree_plan import Layers, best_paths, chain_of, grow_tree, node_rank, plan_tree, ring_value

from .map_strategies import small_maps

maps = small_maps(cols=(2, 6), rows=(2, 6), ranges_m=(5.5, 7.5, 10.5), max_boxes=2)


def shortest_paths(g: MapGraph, node: int) -> list[tuple[int, ...]]:
    """Every hop-shortest path base -> node (depth-first, backwards along the rings)."""
    h = g.hop_from_base
    if node == g.base:
        return [(g.base,)]
    out = []
    for p in g.neighbors(node).tolist():
        if h[p] == h[node] - 1:
            out += [q + (node,) for q in shortest_paths(g, p)]
    return out


def path_value(value: np.ndarray, path: tuple[int, ...]) -> float:
    return float(value[list(path[1:])].sum())


def path_cost(g: MapGraph, path: tuple[int, ...]) -> float:
    return sum(g.edge_cost(a, b) for a, b in itertools.pairwise(path))


def random_state(data: st.DataObject, g: MapGraph) -> tuple[np.ndarray, np.ndarray, int]:
    counts = np.asarray(data.draw(st.lists(st.integers(0, 2), min_size=g.n_nodes, max_size=g.n_nodes)),
                        dtype=np.int64)
    k = data.draw(st.integers(1, 6))
    reach = (g.hop_from_base <= k) & (np.arange(g.n_nodes) != g.base)
    wanted = reach & (counts == counts[reach].min()) if reach.any() else reach
    return counts, wanted, k


@settings(max_examples=150, deadline=None)
@given(hops=st.lists(st.integers(0, 8), min_size=1, max_size=40), data=st.data(), k=st.integers(1, 8),
       power=st.sampled_from([2.0, 4.0]))
def test_ring_value_is_the_sum_of_the_pressure_of_each_ring_a_node_is_in(hops, data, k, power):
    h = np.asarray(hops, dtype=np.int64)
    wanted = np.asarray(data.draw(st.lists(st.booleans(), min_size=len(h), max_size=len(h)))) & (h >= 1) & (h <= k)
    got = ring_value(h, wanted, k, power)
    for n in range(len(h)):
        want = 0.0
        if wanted[n]:
            for j in range(1, h[n] + 1):
                u = sum(1 for m in range(len(h)) if wanted[m] and h[m] >= j)
                want += (u / (k - j + 1)) ** (power - 1) / (k - j + 1)
        assert abs(got[n] - want) <= 1e-9 * max(1.0, want)


@settings(max_examples=80, deadline=None)
@given(g=maps, data=st.data())
def test_best_paths_are_the_most_valuable_then_cheapest_hop_shortest_paths(g, data):
    counts, wanted, k = random_state(data, g)
    value = ring_value(g.hop_from_base, wanted, k)
    best, cost, parent = best_paths(g, Layers.of(g), value, k)
    for n in range(g.n_nodes):
        if g.hop_from_base[n] > k:
            assert best[n] == -np.inf and parent[n] == -1
            continue
        paths = shortest_paths(g, n)
        top = max(path_value(value, p) for p in paths)
        assert abs(best[n] - top) <= 1e-9 * max(1.0, top)
        cheapest = min(path_cost(g, p) for p in paths if path_value(value, p) >= top - 1e-9)
        assert abs(cost[n] - cheapest) <= 1e-6
        if n != g.base:  # the parent links rebuild one of those paths
            assert g.has_edge(int(parent[n]), n) and g.hop_from_base[parent[n]] == g.hop_from_base[n] - 1


@settings(max_examples=80, deadline=None)
@given(g=maps, data=st.data())
def test_spares_are_connected_distinct_and_each_the_best_free_neighbour(g, data):
    counts, wanted, k = random_state(data, g)
    value = ring_value(g.hop_from_base, wanted, k)
    rank = node_rank(g, value, counts)
    assert sorted(rank.tolist()) == list(range(g.n_nodes))  # a strict order
    occupied = data.draw(st.lists(st.sampled_from(range(g.n_nodes)), max_size=3, unique=True))
    occupied = [n for n in occupied if n != g.base]
    n_spares = data.draw(st.integers(0, 5))
    picks = grow_tree(g, rank, occupied, n_spares)
    tree = {g.base, *occupied}
    for s in picks:
        free = {m for t in tree for m in g.neighbors(t).tolist()} - tree
        assert s in free and rank[s] == max(rank[m] for m in free)
        tree.add(s)
    free = {m for t in tree for m in g.neighbors(t).tolist()} - tree
    assert len(picks) == n_spares or not free  # fewer only when nothing connected is left


@settings(max_examples=60, deadline=None)
@given(g=maps, data=st.data())
def test_the_tree_is_connected_within_reach_and_the_best_of_every_candidate_masters(g, data):
    counts, wanted, k = random_state(data, g)
    master = data.draw(st.sampled_from(range(g.n_nodes)))
    value = ring_value(g.hop_from_base, wanted, k)
    tree = plan_tree(g, Layers.of(g), value, counts, k, master)
    reach = [n for n in range(g.n_nodes) if n != g.base and g.hop_from_base[n] <= k]
    if not reach:
        assert tree is None
        return
    assert tree is not None
    chain = tree.chain
    assert chain[0] == g.base and len(chain) - 1 == g.hop_from_base[chain[-1]] <= k
    assert all(g.has_edge(a, b) for a, b in itertools.pairwise(chain))
    nodes = set(chain[1:]) | set(tree.spares)
    assert len(nodes) == len(chain) - 1 + len(tree.spares) <= k and g.base not in nodes
    # connected: every spare is within range of the base or of a node before it
    seen = set(chain)
    for s in tree.spares:
        assert any(g.has_edge(s, t) for t in seen)
        seen.add(s)
    assert abs(tree.value - sum(value[list(nodes)])) <= 1e-9 * max(1.0, tree.value)
    # exhaustive over candidate masters (no pruning): each one's best path (checked above against
    # every shortest path) plus its greedy spares; the chosen tree is worth the most of them
    best, _, parent = best_paths(g, Layers.of(g), value, k)
    rank = node_rank(g, value, counts)
    trees = []
    for c in reach:
        path = chain_of(parent, g.base, c)
        trees.append(best[c] + sum(value[grow_tree(g, rank, list(path[1:]), k - len(path) + 1)]))
    assert abs(tree.value - max(trees)) <= 1e-6


def test_the_planner_flies_the_tree_and_covers_a_corridor():
    """Through the planner: every round's chain is a hop-shortest path of comm links and the run
    covers a map whose far half lies behind a wall with one gap."""
    g = build_map_graph((30, 30), 5, (2.5, 2.5), (Box(0, 14.5, 22, 1),), LinearCommModel(range_m=7.5))
    p = RoundPlanner(g, ("a", "b", "c", "d", "e", "f", "g"), PlannerConfig(policy="reach", seed=1))
    for _ in range(100):
        plan = p.plan()
        assert plan.solver == "tree"
        assert all(g.has_edge(a, b) for a, b in itertools.pairwise(plan.chain))
        assert len(plan.chain) - 1 == g.hop_from_base[plan.master_node]
        if p.commit(plan, dict(plan.assignment)).covered:
            break
    assert p.covered()


@settings(max_examples=25, deadline=None)
@given(g=maps, data=st.data())
def test_every_round_of_a_reach_run_is_one_connected_tree_through_leaves_and_rejoins(g, data):
    uavs = tuple(f"u{i}" for i in range(data.draw(st.integers(1, 5))))
    p = RoundPlanner(g, uavs, PlannerConfig(policy="reach", seed=data.draw(st.integers(0, 99))))
    for _ in range(12):
        u = data.draw(st.sampled_from(uavs))
        p.apply_event(u, data.draw(st.sampled_from(["leave", "rejoin", "missing", "rejoin"])))
        plan = p.plan()
        if plan.master is None:
            continue
        occupied = {n for n in plan.assignment.values() if n != g.base}
        # each occupied node links to the base through occupied nodes
        seen, todo = {g.base}, [g.base]
        while todo:
            for m in g.neighbors(todo.pop()).tolist():
                if m in occupied and m not in seen:
                    seen.add(m)
                    todo.append(m)
        assert occupied <= seen
        assert len(plan.chain) - 1 <= len(plan.available)
        p.commit(plan, dict(plan.assignment))
