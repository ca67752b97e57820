"""The lookahead policy's spare tree, grown greedily: each spare takes the least-visited node within
radio range of the base or of a node already occupied this round, farthest from the base first,
ties drawn with the seeded generator (policy.py says why).

Performance (issue 12): the policy's lookahead grows one tree per candidate master node, so on
a city map with 20 UAVs this runs ~200 times a round with ~15 spares each. The plain version
rebuilt and sorted the whole frontier set for every spare. Here every node's neighbours are
kept per round as a sorted list of integers key * N + node (so the order is (key, node), and the
least key's nodes come off in ascending order: exactly the sorted options of the plain code),
built once and shared by every candidate's tree; a tree's frontier is the k-way merge of the
lists of the base, its chain and its picks (a heap of one cursor per list, or for a handful of
lists a scan of their heads), and taken nodes are skipped when they surface. The draws are
the plain code's draws: the same tie sets in the same order, drawn with `Generator.integers(0, m)`, which is what
`Generator.choice` of an m-element array does (the same stream, one value per draw).
"""

from __future__ import annotations

import heapq

import numpy as np
from numpy.typing import NDArray

from .graph import MapGraph

__all__ = ["FAR_SCALE", "NeighbourLists", "SpareGrower", "far_cm", "draw"]

FAR_SCALE = 10**9  # > any distance in cm on maps up to 10,000 km: count dominates the key
# Up to this many lists (base, chain, picks) a tree reads the lists' heads in turn; beyond, it
# keeps them in a heap (measured: the scan wins for the reference map's 5 UAVs, the heap for 20)
SCAN_MAX_LISTS = 12
WHOLE_KEY_NODES = 20_000  # up to this map size a round's keys are made a Python list at once
END = 1 << 256  # beyond every heap entry key * N + node: a list that has run out


def far_cm(g: MapGraph) -> NDArray[np.int64]:
    """Whole centimetres from the base: an integer key, so ties are exact, not float noise."""
    cm: NDArray[np.int64] = np.round(np.linalg.norm(g.xy_m - g.xy_m[g.base], axis=1) * 100).astype(np.int64)
    return cm


def draw(rng: np.random.Generator, options: list[int]) -> int:
    """One of `options` (as ordered), drawn as `rng.choice(np.asarray(options))` would draw it."""
    return options[0] if len(options) == 1 else options[int(rng.integers(0, len(options)))]


class NeighbourLists:
    """Each node's neighbours as a Python list, kept from round to round (the graph does not
    change); bounded, so a long run over a huge map does not keep every node's list."""

    MAX_NODES = 50_000

    def __init__(self, g: MapGraph):
        self.g = g
        self._lists: dict[int, list[int]] = {}

    def __call__(self, node: int) -> list[int]:
        got = self._lists.get(node)
        if got is None:
            if len(self._lists) >= self.MAX_NODES:
                self._lists.clear()
            got = self._lists[node] = self.g.neighbors(node).tolist()
        return got


class SpareGrower:
    """Grows spare trees for one round: the counts and the keys are fixed for its lifetime."""

    def __init__(self, g: MapGraph, counts: NDArray[np.int64], far: NDArray[np.int64], rng: np.random.Generator,
                 neighbours: NeighbourLists | None = None):
        self.g = g
        self.n = g.n_nodes
        self.rng = rng
        self._neighbours = neighbours or NeighbourLists(g)
        # least visited first; among equals the farthest from the base: far nodes are the
        # costliest to reach later (they need the longest chains), near ones get covered by
        # relays passing through anyway. key = count * FAR_SCALE - far_cm;
        # as a Python list on maps small enough to convert whole (the loops below read single
        # entries, which numpy serves slowly), else read per node from the arrays
        self._counts, self._far = counts, far
        self.key_array: NDArray[np.int64] = counts * FAR_SCALE - far
        self._key: list[int] | None = self.key_array.tolist() if self.n <= WHOLE_KEY_NODES else None
        self._entries: dict[int, list[int]] = {}

    def entries(self, node: int) -> list[int]:
        """Heap entries key * N + m of the neighbours m of `node`, ascending (built once per round)."""
        got = self._entries.get(node)
        if got is None:
            n, nbrs = self.n, self._neighbours(node)
            if self._key is not None:
                key = self._key
                got = sorted([key[m] * n + m for m in nbrs])
            else:
                keys = (self._counts[nbrs] * FAR_SCALE - self._far[nbrs]).tolist()
                got = sorted([k * n + m for k, m in zip(keys, nbrs, strict=True)])
            self._entries[node] = got
        return got

    def grow(self, occupied: list[int], n_spares: int, done: list[int] | None = None) -> list[int]:
        """Up to `n_spares` spare nodes for a round whose chain occupies `occupied`. `done`: the
        first picks, known already (kernels.grow_untied's up to a tie); after them the tree is
        the one grown from the chain plus them, so they are taken and searched from like it."""
        if done:
            return list(done) + self.grow(occupied + list(done), n_spares - len(done))
        if n_spares <= 0:
            return []
        n = self.n
        taken = set(occupied)
        taken.add(self.g.base)
        entries = self.entries
        lists = [entries(self.g.base)] + [entries(node) for node in occupied]
        if len(lists) + n_spares <= SCAN_MAX_LISTS:
            return self._grow_scan(lists, taken, n_spares)
        # The frontier is the merge of the sorted neighbour lists of the base, the chain and the
        # picks: a heap of one cursor per list, (its next entry, list), not of every entry. A
        # tie group's nodes that are not picked go back as entries of their own (list -1).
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

    def _grow_scan(self, lists: list[list[int]], taken: set[int], n_spares: int) -> list[int]:
        """`grow` for a handful of lists: the least entry is the least of the lists' heads (each
        list's first entry not taken); entries of key k are the integers [k * N, k * N + N)."""
        n = self.n
        at: list[int] = []
        heads: list[int] = []  # the entry at each list's cursor, END when it has run out

        def settle(i: int, j: int) -> None:  # move list i's cursor to its first entry not taken
            lst = lists[i]
            while j < len(lst) and lst[j] % n in taken:
                j += 1
            at[i] = j
            heads[i] = lst[j] if j < len(lst) else END

        for i in range(len(lists)):
            at.append(0)
            heads.append(END)
            settle(i, 0)
        picks: list[int] = []
        while len(picks) < n_spares:
            least = min(heads)
            if least == END:
                break  # nothing connected left to take
            lo = least - least % n  # key * N
            hi = lo + n
            group: set[int] = set()
            for i, h in enumerate(heads):
                if h < hi:  # this list has entries of the least key from its cursor on
                    lst, j = lists[i], at[i]
                    while j < len(lst) and lst[j] < hi:
                        if lst[j] - lo not in taken:
                            group.add(lst[j] - lo)
                        j += 1
            pick = draw(self.rng, sorted(group))
            picks.append(pick)
            taken.add(pick)
            for i, h in enumerate(heads):
                if h == lo + pick:
                    settle(i, at[i] + 1)
            lists.append(self.entries(pick))
            at.append(0)
            heads.append(END)
            settle(len(lists) - 1, 0)
        return picks
