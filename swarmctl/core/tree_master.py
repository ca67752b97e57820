"""Which UAV of a planned tree is called master: the node whose chain within the tree is cheapest.

A round's tree (core.tree_plan, a cover cycle's configuration) puts K UAVs on K nodes that with
the base form one connected set; every UAV is linked to the base through the others, whichever
of them is master. The master is the end of the round's chain, and the chain's c_comm is the
round's chain cost (`comm_cost` of a plan, `comm_cost_mean` of a run). `reach` names the deep
end of the tree master (the hop-shortest path with the most value on it), so its chains run the
whole depth of the tree and cost about twice `lookahead`'s (docs/policies.md, "What the chains
cost"). Here the tree keeps its nodes, hence the round its coverage, and the master is named
anew:

  chain    for every node of the tree, the least-c_comm path from the base to it through the
           tree's nodes only (its relays are the tree's UAVs; it has at most K hops, the tree
           having K nodes);
  master   among the tree's `eligible` nodes (the caller's: the least-visited targets it holds),
           else among all of them, the one whose chain costs least; ties to fewer hops, then the
           lower id. The rest of the tree are spares, each within range of the base or of
           another node of the tree, as before.
"""

from __future__ import annotations

import heapq
from collections.abc import Collection

from .graph import MapGraph
from .tree_plan import Tree

__all__ = ["cheapest_chains", "cheapest_master"]


def cheapest_chains(g: MapGraph, nodes: Collection[int]) -> dict[int, tuple[float, tuple[int, ...]]]:
    """Per node of `nodes` reached from the base through `nodes` alone: (c_comm, chain base
    first) of its least-c_comm chain; among equal costs the fewer hops, then the lexically
    smaller chain (so the answer is one, whatever the set's order)."""
    inside = set(int(n) for n in nodes) - {g.base}
    best: dict[int, tuple[float, int, tuple[int, ...]]] = {}
    heap: list[tuple[float, int, tuple[int, ...]]] = [(0.0, 0, (g.base,))]
    while heap:
        cost, hops, chain = heapq.heappop(heap)
        u = chain[-1]
        if u in best:
            continue
        if u != g.base:
            best[u] = (cost, hops, chain)
        for v in g.neighbors(u).tolist():
            if v in inside and v not in best:
                heapq.heappush(heap, (cost + g.edge_cost(u, v), hops + 1, (*chain, v)))
    return {v: (c, ch) for v, (c, _, ch) in best.items()}


def cheapest_master(g: MapGraph, tree: Tree, eligible: Collection[int] = ()) -> Tree:
    """`tree` with the same nodes, its master named as the module says (the chain to it, the
    rest spares in ascending order). The tree's value is kept: its nodes are."""
    nodes = set(tree.chain[1:]) | set(tree.spares)
    chains = cheapest_chains(g, nodes)
    if len(chains) != len(nodes):
        raise ValueError("the tree's nodes are not connected to the base through themselves")
    pool = [v for v in chains if v in set(eligible)] or list(chains)
    master = min(pool, key=lambda v: (round(chains[v][0], 9), len(chains[v][1]), v))
    chain = chains[master][1]
    return Tree(chain, tuple(sorted(nodes - set(chain))), tree.value)
