"""The default policy's spare tree, grown greedily: each spare takes the least-visited node within
radio range of the base or of a node already occupied this round, farthest from the base first,
ties drawn with the seeded generator (policy.py says why).

Performance (issue 12): the policy's lookahead grows one tree per candidate master node, so on
a city map with 20 UAVs this runs ~200 times a round with ~15 spares each. The plain version
rebuilt and sorted the whole frontier set for every spare. Here every node's neighbours are
kept per round as a sorted list of integers key * N + node (so the order is (key, node), and the
least key's nodes come off in ascending order: exactly the sorted options of the plain code),
built once and shared by every candidate's tree; a tree's frontier is the k-way merge of the
lists of the base, its chain and its picks (a heap of one cursor per list), and taken nodes
are skipped when they surface. The draws are the plain code's draws: the same
tie sets in the same order, drawn with `Generator.integers(0, m)`, which is what
`Generator.choice` of an m-element array does (the same stream, one value per draw).
"""

from __future__ import annotations

import heapq

import numpy as np
from numpy.typing import NDArray

from .graph import MapGraph

__all__ = ["FAR_SCALE", "SpareGrower", "far_cm", "draw"]

FAR_SCALE = 10**9  # > any distance in cm on maps up to 10,000 km: count dominates the key


def far_cm(g: MapGraph) -> NDArray[np.int64]:
    """Whole centimetres from the base: an integer key, so ties are exact, not float noise."""
    cm: NDArray[np.int64] = np.round(np.linalg.norm(g.xy_m - g.xy_m[g.base], axis=1) * 100).astype(np.int64)
    return cm


def draw(rng: np.random.Generator, options: list[int]) -> int:
    """One of `options` (as ordered), drawn as `rng.choice(np.asarray(options))` would draw it."""
    return options[0] if len(options) == 1 else options[int(rng.integers(0, len(options)))]


class SpareGrower:
    """Grows spare trees for one round: the counts and the keys are fixed for its lifetime."""

    def __init__(self, g: MapGraph, counts: NDArray[np.int64], far: NDArray[np.int64], rng: np.random.Generator):
        self.g = g
        self.n = g.n_nodes
        self.rng = rng
        # least visited first, then the farthest from the base: key = count * FAR_SCALE - far_cm
        # (a Python list: the loops below read single entries, which numpy serves slowly)
        self._key: list[int] = (counts * FAR_SCALE - far).tolist()
        self._entries: dict[int, list[int]] = {}

    def entries(self, node: int) -> list[int]:
        """Heap entries key * N + m of the neighbours m of `node`, ascending (built once per round)."""
        got = self._entries.get(node)
        if got is None:
            key, n = self._key, self.n
            got = sorted([key[m] * n + m for m in self.g.neighbors(node).tolist()])
            self._entries[node] = got
        return got

    def grow(self, occupied: list[int], n_spares: int) -> list[int]:
        """Up to `n_spares` spare nodes for a round whose chain occupies `occupied`."""
        if n_spares <= 0:
            return []
        n = self.n
        taken = set(occupied)
        taken.add(self.g.base)
        # The frontier is the merge of the sorted neighbour lists of the base, the chain and the
        # picks: a heap of one cursor per list, (its next entry, list), not of every entry. A
        # tie group's nodes that are not picked go back as entries of their own (list -1).
        entries = self.entries
        lists = [entries(self.g.base)] + [entries(node) for node in occupied]
        at = [0] * len(lists)
        heap = [(lst[0], i) for i, lst in enumerate(lists) if lst]
        heapq.heapify(heap)
        pop, push = heapq.heappop, heapq.heappush
        picks: list[int] = []
        while len(picks) < n_spares:
            key: int | None = None
            group: list[int] = []
            while heap:
                e, i = heap[0]
                m = e % n
                if key is None:
                    if m not in taken:
                        key = e // n
                elif e // n != key:
                    break
                pop(heap)
                if i >= 0:  # move the list's cursor on
                    at[i] += 1
                    if at[i] < len(lists[i]):
                        push(heap, (lists[i][at[i]], i))
                if key is not None and m not in taken and (not group or group[-1] != m):
                    group.append(m)  # a node in several lists comes off several times in a row
            if key is None:
                break  # nothing connected left to take
            pick = draw(self.rng, group)
            for m in group:
                if m != pick:
                    push(heap, (key * n + m, -1))  # still on the frontier
            picks.append(pick)
            taken.add(pick)
            nxt = self.entries(pick)
            if nxt:
                lists.append(nxt)
                at.append(0)
                push(heap, (nxt[0], len(lists) - 1))
        return picks
