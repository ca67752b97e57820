"""The cover cycle: a short cover of the map, flown once for a coverage and over and over for a
patrol (the `reach` policy's rounds on maps up to policy_reach.MAX_CYCLE_TARGETS targets).

A patrol's worst idleness I (in rounds) means every I rounds in a row cover every target, so I is
at least the fewest rounds that cover the map once; a cycle of L configurations that together
cover every target, played in order, keeps every target's idleness at or below L. So the
patrol's worst idleness is, at best, the length of the shortest cover one can find, and chasing
the stalest nodes round by round does not find one: `reach` did that before, and on edge-corridor
seed 1 it patrolled at 37 rounds where its own single coverage took 35 and this cycle takes 34
(docs/patrol.md).

The cycle for a pool of k UAVs, made once per pool size:

  greedy   the `reach` policy's own single coverage from nothing (core.tree_plan: ring pressure
           of the targets not covered yet, the master where the last tree left it);
  improve  the cover programme's columns (core.cover_bound: the greedy's trees, then cheap
           looks priced by the duals until none prices above 1, at most MAX_LOOKS rounds of
           them), and when the programme's optimum over them leaves room below the greedy's
           length, an integer programme over them (HiGHS, stopped after NODE_LIMIT
           branch-and-bound nodes: never a time limit, so the cycle does not depend on the
           machine's speed); kept when shorter;
  prune    a configuration whose targets the others all hold is dropped, so each one holds a
           target that only it holds (the play rule below relies on it);
  order    the configurations by nearest master, from the base out (less flying between rounds).

Play (`pick`): in visits mode, the first configuration holding a least-visited target, so one
coverage takes at most L rounds. In a patrol, each round the configuration holding the target
with the largest period-weighted idleness, ties to the earlier one. From the start (every target equally stale)
this plays the cycle in order, and then again: the configuration played longest ago holds the
stalest target, one that only it holds. With hot spots (shorter revisit periods) the
configurations holding them come round more often. It reads the idleness only, so a planner
restored from a checkpoint picks exactly what the one before would have.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import Bounds, LinearConstraint, milp

from .cover_bound import cheap_sets, cover_matrix, pool_lp, priced_out
from .graph import MapGraph
from .tree_plan import Layers, Tree, plan_tree, ring_value

__all__ = ["NODE_LIMIT", "MAX_LOOKS", "cover_cycle", "greedy_cover", "pick", "prune", "tree_nodes", "tree_of_set"]

# measured on edge-corridor seeds 0-4: 50 nodes took 4-16 s a map, 1,000 nodes 4-78 s; 1,000 found
# 27 on seed 4 where 50 found 29 (28 pruned), and on the others nothing shorter than 50 or the greedy
NODE_LIMIT = 50
MAX_LOOKS = 60  # column generation rounds (the family's maps need 14-20)


def tree_nodes(t: Tree) -> frozenset[int]:
    """The nodes a tree's UAVs stand on (the base not among them)."""
    return frozenset(t.chain[1:]) | frozenset(t.spares)


def greedy_cover(g: MapGraph, layers: Layers, k: int, targets: NDArray[np.bool_]) -> list[Tree]:
    """`reach`'s single coverage of `targets` from nothing: one tree per round until every target
    a tree can reach is held (a round that gains nothing ends it)."""
    counts = np.zeros(g.n_nodes, dtype=np.int64)
    left = targets.copy()
    master = g.base
    out: list[Tree] = []
    while left.any():
        t = plan_tree(g, layers, ring_value(g.hop_from_base, left, k), counts, k, master)
        if t is None:
            break
        nodes = list(tree_nodes(t))
        if not left[nodes].any():
            break
        out.append(t)
        counts[nodes] += 1
        left[nodes] = False
        master = t.chain[-1]
    return out


def tree_of_set(g: MapGraph, nodes: frozenset[int]) -> Tree:
    """A connected set (base excluded) as a tree: the chain to its node deepest from the base
    within the set, over the hop-shortest path inside the set with the least c_comm (ties: the
    lower ids), the rest spares."""
    inside = set(nodes)
    depth = {g.base: 0}
    layer = [g.base]
    while layer:  # breadth first inside the set
        nxt = sorted({int(v) for u in layer for v in g.neighbors(u) if int(v) in inside and int(v) not in depth})
        for v in nxt:
            depth[v] = depth[layer[0]] + 1
        layer = nxt
    if len(depth) != len(inside) + 1:
        raise ValueError("the set is not connected to the base")
    cost = {g.base: 0.0}
    parent: dict[int, int] = {}
    for v in sorted(inside, key=lambda v: (depth[v], v)):
        ups = [int(u) for u in g.neighbors(v) if int(u) in depth and depth[int(u)] == depth[v] - 1]
        u = min(ups, key=lambda u: (cost[u] + g.edge_cost(u, v), u))
        parent[v], cost[v] = u, cost[u] + g.edge_cost(u, v)
    master = max(inside, key=lambda v: (depth[v], -cost[v], -v))
    chain = [master]
    while chain[-1] != g.base:
        chain.append(parent[chain[-1]])
    spares = tuple(sorted(inside - set(chain)))
    return Tree(tuple(reversed(chain)), spares, 0.0)


def prune(trees: list[Tree], targets: NDArray[np.bool_]) -> list[Tree]:
    """Drop, fewest targets first, every tree whose targets the others all hold (order kept)."""
    held = [np.flatnonzero(targets[list(tree_nodes(t))]) for t in trees]
    sets = [np.asarray(list(tree_nodes(t)), dtype=np.int64)[h] for t, h in zip(trees, held, strict=True)]
    times = np.zeros(len(targets), dtype=np.int64)
    for s in sets:
        times[s] += 1
    keep = [True] * len(trees)
    for i in sorted(range(len(trees)), key=lambda i: (len(sets[i]), i)):
        if sets[i].size == 0 or bool((times[sets[i]] >= 2).all()):
            keep[i] = False
            times[sets[i]] -= 1
    return [t for t, ok in zip(trees, keep, strict=True) if ok]


def _improve(g: MapGraph, layers: Layers, k: int, targets: NDArray[np.bool_], greedy: list[Tree]) -> list[Tree]:
    """A shorter cover from the programme's columns (see the module), else `greedy`."""
    tgt = np.flatnonzero(targets).astype(np.int64)
    depth_value = np.where(targets, g.hop_from_base, 0).astype(np.float64)
    pool = {tree_nodes(t) for t in greedy} | set(cheap_sets(g, layers, depth_value, k))
    for _ in range(MAX_LOOKS):
        optimum, price = pool_lp(g, sorted(pool, key=sorted), tgt)
        fresh = priced_out(g, layers, price, k, pool)
        if not fresh:
            break
        pool.update(fresh)
    else:  # stopped at the cap: the optimum of the pool as it now is
        optimum, _ = pool_lp(g, sorted(pool, key=sorted), tgt)
    if math.ceil(optimum - 1e-6) >= len(greedy):
        return greedy  # the greedy is already as short as these columns allow
    sets = sorted(pool, key=sorted)
    a = cover_matrix(sets, tgt)
    res = milp(np.ones(len(sets)), constraints=LinearConstraint(a, np.ones(len(tgt)), np.inf),
               integrality=np.ones(len(sets), dtype=np.int64), bounds=Bounds(0, 1),
               options={"node_limit": NODE_LIMIT})
    if res.x is None:
        return greedy
    chosen = [sets[j] for j in np.flatnonzero(res.x > 0.5).tolist()]
    if len(chosen) >= len(greedy):
        return greedy
    return [tree_of_set(g, s) for s in chosen]


def _order(g: MapGraph, trees: list[Tree]) -> list[Tree]:
    """Nearest master next, starting from the one nearest the base (ties: the earlier tree)."""
    left = list(range(len(trees)))
    out: list[Tree] = []
    here = g.xy_m[g.base]
    while left:
        d = [float(np.hypot(*(g.xy_m[trees[i].chain[-1]] - here))) for i in left]
        i = left.pop(int(np.argmin(d)))
        out.append(trees[i])
        here = g.xy_m[trees[i].chain[-1]]
    return out


def cover_cycle(g: MapGraph, layers: Layers, k: int, targets: NDArray[np.bool_], improve: bool = True
                ) -> tuple[Tree, ...]:
    """The cycle of the module for a pool of k UAVs and the `targets` it can reach (empty when
    no tree reaches any)."""
    reach = targets & (g.hop_from_base >= 1) & (g.hop_from_base <= k)
    greedy = prune(greedy_cover(g, layers, k, reach), reach)
    if not greedy:
        return ()
    covered = np.zeros(g.n_nodes, dtype=bool)
    for t in greedy:
        covered[list(tree_nodes(t))] = True
    reach &= covered  # the columns must cover what the programme asks for
    best = prune(_improve(g, layers, k, reach, greedy), reach) if improve else greedy
    return tuple(_order(g, best))


def pick(cycle: tuple[Tree, ...], weight: NDArray[np.float64]) -> int:
    """The index of the tree holding the largest `weight` (ties: the lowest index)."""
    scores = [float(weight[list(tree_nodes(t))].max()) for t in cycle]
    return int(np.argmax(scores))
