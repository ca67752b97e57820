"""The plain reference for `swarmctl bench planner`: one planning round's chain work written the
obvious way on a networkx DiGraph, to time against the planner on the same round.

It does what a round needs without any of the planner's shortcuts: the round's weights
c_tot = c_comm + beta * count are written onto every edge; the chapter policy then needs one
chain (Dijkstra over states (node, hops used), `chain.reference_networkx`); the lookahead policy
needs the best chain to every candidate (that Dijkstra for each), a spare tree per candidate
(the frontier set sorted per spare) and the frontier distance (a BFS from the wanted nodes).
The chain to the node the planner chose is returned, so the bench can check the two agree on
its cost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import networkx as nx
import numpy as np
from numpy.typing import NDArray

from ..core.chain import reference_networkx
from ..core.graph import MapGraph

__all__ = ["ReferenceMap", "reference_round"]


@dataclass
class ReferenceMap:
    graph: MapGraph
    nxg: nx.DiGraph[int]

    @classmethod
    def of(cls, g: MapGraph) -> ReferenceMap:
        nxg: nx.DiGraph[int] = nx.DiGraph()
        nxg.add_nodes_from(range(g.n_nodes))
        nxg.add_weighted_edges_from(zip(g.tails.tolist(), g.indices.tolist(), g.c_comm.tolist(), strict=True),
                                    weight="c_comm")
        return cls(g, nxg)


def _set_weights(ref: ReferenceMap, beta: float, counts: NDArray[np.float64]) -> None:
    for _, v, d in ref.nxg.edges(data=True):
        d["weight"] = d["c_comm"] + beta * float(counts[v])


def _plain_spares(g: MapGraph, counts: NDArray[np.int64], occupied: list[int], n_spares: int) -> list[int]:
    far = np.round(np.linalg.norm(g.xy_m - g.xy_m[g.base], axis=1) * 100).astype(np.int64)
    taken = set(occupied) | {g.base}
    frontier = {int(m) for n in [g.base, *occupied] for m in g.neighbors(n)}
    picks: list[int] = []
    for _ in range(n_spares):
        options = np.asarray(sorted(frontier - taken), dtype=np.int64)
        if options.size == 0:
            break
        key = counts[options] * 10**9 - far[options]
        pick = int(options[key == key.min()][0])  # the planner draws among ties; the work is the same
        picks.append(pick)
        taken.add(pick)
        frontier.update(int(m) for m in g.neighbors(pick))
    return picks


def reference_round(ref: ReferenceMap, *, policy: str, beta: float, cost_counts: NDArray[np.float64],
                    counts: NDArray[np.int64], wanted: NDArray[np.bool_], candidates: list[int],
                    max_hops: int, chosen: int) -> float:
    """The round's work done plainly; returns the cost of the best chain to `chosen` (inf if none)."""
    g = ref.graph
    _set_weights(ref, beta, cost_counts)
    if policy == "chapter":
        found = reference_networkx(ref.nxg, g.base, chosen, max_hops)
        return math.inf if found is None else found.cost
    allowed = [n for n in range(g.n_nodes) if g.hop_from_base[n] <= max_hops and n != g.base]
    sub = ref.nxg.subgraph(allowed)
    sources = [int(n) for n in np.flatnonzero(wanted)]
    if sources:
        nx.multi_source_dijkstra_path_length(sub, sources, weight=None)
    cost = math.inf
    for c in dict.fromkeys([*candidates, chosen]):
        found = reference_networkx(ref.nxg, g.base, c, max_hops)
        if found is not None:
            _plain_spares(g, counts, list(found.nodes[1:]), max_hops - found.hops)
            if c == chosen:
                cost = found.cost
    return cost
