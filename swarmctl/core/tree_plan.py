"""The `reach` policy's round: the whole swarm's configuration planned as one connected tree.

A round puts the pool's K UAVs on K nodes that, with the base, form a connected subgraph of the
comm graph: a chain base -> master plus spares hanging off it. `lookahead` picks the master and
lets the chain solver (least c_comm) choose the relays, so relays often stand on nodes already
seen; here the relays are chosen for coverage too:

  value     each least-visited reachable target is worth its *ring pressure*: a node at hop h
            counts once for every ring j <= h it belongs to, each ring weighed by how many rounds
            it still needs (U_j / (K - j + 1): the tether bound's term, U_j the wanted nodes at
            hop >= j), raised to PRESSURE_POWER so the ring that sets the bound dominates;
  chain     for every reachable node, the hop-shortest path from the base with the most value
            on it (one pass over the hop layers: a path of h hops to a hop-h node leaves the most
            UAVs as spares); among equal values the lower c_comm;
  spares    the rest grow the tree greedily: each takes the most valuable node within range of
            the base or of the tree (ties: the lower count, the farther hop ring, the lower id);
  master    the node whose tree holds the most value; ties go to the tree nearest the current
            master (less flying), then the cheaper chain, then the lower id.

Everything is deterministic (no generator draws) and plain numpy over the CSR comm graph.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .graph import MapGraph

__all__ = ["PRESSURE_POWER", "Tree", "Layers", "ring_value", "best_paths", "chain_of", "grow_tree", "node_rank",
           "plan_tree"]

PRESSURE_POWER = 4.0


@dataclass(frozen=True)
class Tree:
    chain: tuple[int, ...]  # base first, master last
    spares: tuple[int, ...]
    value: float


def ring_value(hops: NDArray[np.int64], wanted: NDArray[np.bool_], k: int,
               power: float = PRESSURE_POWER) -> NDArray[np.float64]:
    """Per node: the sum over rings j = 1..min(hop, k) of (U_j / (k - j + 1)) ** (power - 1) /
    (k - j + 1) where it is wanted, else 0 (the marginal decrease of sum_j (U_j / (k-j+1)) ** power
    / power when the node is visited)."""
    out = np.zeros(len(hops), dtype=np.float64)
    if k < 1 or not wanted.any():
        return out
    h = np.where(wanted, np.minimum(hops, k), 0)
    at = np.bincount(h, minlength=k + 1)[: k + 1]
    u = np.cumsum(at[::-1])[::-1]  # u[j]: wanted nodes at hop >= j
    j = np.arange(1, k + 1)
    left = (k - j + 1).astype(np.float64)
    per_ring = (u[1:] / left) ** (power - 1.0) / left
    cum = np.concatenate([[0.0], np.cumsum(per_ring)])
    out[wanted] = cum[h[wanted]]
    return out


@dataclass(frozen=True)
class Layers:
    """The comm graph's edges that climb one hop ring (hop[v] == hop[u] + 1), grouped by ring:
    every hop-shortest path from the base uses only these. Made once per map."""

    tails: tuple[NDArray[np.int64], ...]
    heads: tuple[NDArray[np.int64], ...]
    costs: tuple[NDArray[np.float64], ...]

    @staticmethod
    def of(g: MapGraph) -> Layers:
        hops = g.hop_from_base
        tails = np.repeat(np.arange(g.n_nodes, dtype=np.int64), np.diff(g.indptr))
        heads = g.indices.astype(np.int64)
        up = hops[heads] == hops[tails] + 1
        t, h, c = tails[up], heads[up], g.c_comm[up].astype(np.float64)
        ring = hops[h]
        top = int(hops.max()) if len(hops) else 0
        sel = [np.flatnonzero(ring == r) for r in range(1, top + 1)]
        return Layers(tuple(t[s] for s in sel), tuple(h[s] for s in sel), tuple(c[s] for s in sel))


def best_paths(g: MapGraph, layers: Layers, value: NDArray[np.float64], k: int
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """(value, c_comm, parent) of the best hop-shortest path from the base to every node within
    k hops: the most value on its nodes (the base's excluded), then the least c_comm, then the
    lowest parent id. Nodes beyond k hops get -inf value and parent -1."""
    n = g.n_nodes
    best = np.full(n, -np.inf)
    cost = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    best[g.base], cost[g.base] = 0.0, 0.0
    for r in range(min(k, len(layers.heads))):
        t, h, c = layers.tails[r], layers.heads[r], layers.costs[r]
        if t.size == 0:
            continue
        sv, sc = best[t], cost[t] + c
        # per head: the largest path value, then the least cost, then the lowest tail id
        order = np.lexsort((t, sc, -sv, h))
        hs = h[order]
        first = np.ones(len(hs), dtype=bool)
        first[1:] = hs[1:] != hs[:-1]
        pick = order[first]
        heads = h[pick]
        best[heads] = sv[pick] + value[heads]
        cost[heads] = sc[pick]
        parent[heads] = t[pick]
    return best, cost, parent


def chain_of(parent: NDArray[np.int64], base: int, node: int) -> tuple[int, ...]:
    out = [node]
    while out[-1] != base:
        out.append(int(parent[out[-1]]))
    return tuple(reversed(out))


def grow_tree(g: MapGraph, rank: NDArray[np.int64], occupied: list[int], n_spares: int) -> list[int]:
    """Greedy spares: each takes the highest-`rank` free node (not the base, not occupied) within
    range of the base or of a node occupied so far. Fewer when nothing connected is left."""
    taken = np.zeros(g.n_nodes, dtype=bool)
    near = np.zeros(g.n_nodes, dtype=bool)
    taken[g.base] = True
    for n in [g.base, *occupied]:
        taken[n] = True
        near[g.indices[g.indptr[n]:g.indptr[n + 1]]] = True
    picks: list[int] = []
    for _ in range(n_spares):
        free = near & ~taken
        if not free.any():
            break
        s = int(np.argmax(np.where(free, rank, -1)))
        picks.append(s)
        taken[s] = True
        near[g.indices[g.indptr[s]:g.indptr[s + 1]]] = True
    return picks


def node_rank(g: MapGraph, value: NDArray[np.float64], counts: NDArray[np.int64]) -> NDArray[np.int64]:
    """A strict order of the nodes for the spares: more value, then lower count, then farther
    hop ring, then lower id; rank 0 is the worst."""
    ids = np.arange(g.n_nodes)
    order = np.lexsort((-ids, g.hop_from_base, -counts, value))
    rank = np.empty(g.n_nodes, dtype=np.int64)
    rank[order] = ids
    return rank


def plan_tree(g: MapGraph, layers: Layers, value: NDArray[np.float64], counts: NDArray[np.int64],
              k: int, master_node: int) -> Tree | None:
    """The best tree of the module docstring, or None when no node other than the base lies
    within k hops."""
    best, cost, parent = best_paths(g, layers, value, k)
    cands = np.flatnonzero(np.isfinite(best))
    cands = cands[cands != g.base]
    if cands.size == 0:
        return None
    rank = node_rank(g, value, counts)
    here = g.xy_m[master_node]
    top: tuple[float, float, float, int] | None = None  # (value, -distance, -c_comm, -id), rounded: no float ties
    out: Tree | None = None
    # a tree's value is its chain's plus its spares': try the candidates in the order of their
    # chain's value, and stop once no chain left could catch up even with the best spares
    spare_cap = float(np.sort(value)[::-1][: k - 1].sum())
    for c in cands[np.lexsort((cands, -best[cands]))].tolist():
        if top is not None and best[c] + spare_cap < top[0] - 1e-9:
            break
        hop = int(g.hop_from_base[c])
        chain = chain_of(parent, g.base, c)
        spares = grow_tree(g, rank, list(chain[1:]), k - hop)
        v = float(best[c] + value[spares].sum())
        d = float(np.hypot(*(g.xy_m[c] - here)))
        key = (round(v, 9), -round(d, 6), -round(float(cost[c]), 9), -c)
        if top is None or key > top:
            top, out = key, Tree(chain, tuple(spares), v)
    return out
