"""The searches of the transition rule between two configurations (`transition_check.Ends`):
one stage, two stages, then groups of movers one stage after the other. Indices in, lists of
mover indices per stage out; every stage returned is certified (`Ends.stage_ok`)."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

import numpy as np

from .transition_check import Ends, Mask
from .vocab import TransitionRule

__all__ = ["MAX_SUBSET_MOVERS", "search", "path_uavs"]

MAX_SUBSET_MOVERS = 10  # 2^10 subsets, two certificates each, checked in batches
BATCH_CELLS = 2_000_000  # (stages, n, n) cells per batch: tens of MB at most


def _mask(n: int, idx: Iterable[int]) -> Mask:
    m = np.zeros(n, dtype=bool)
    m[list(idx)] = True
    return m


def search(e: Ends, movers: Sequence[int], master: int, names: Sequence[str],
           duration_s: Callable[[Sequence[int]], float]) -> tuple[TransitionRule, list[list[int]]] | None:
    """("direct" | "staged" | "sequential", the movers of each stage) or None when none of the
    three is certified. `duration_s(movers)`: how long one stage of those movers takes."""
    n = len(e.a)
    none = np.zeros(n, dtype=bool)
    every = _mask(n, movers)
    if e.stage_ok(none, every, master):
        return "direct", [list(movers)]
    best: tuple[float, list[int]] | None = None
    for first in _certified_pairs(e, list(_candidate_subsets(e, movers, master, names)), every, master):
        f = _mask(n, first)
        total = duration_s(first) + duration_s([u for u in movers if not f[u]])
        if best is None or total < best[0] - 1e-9:
            best = (total, first)
    if best is not None:
        f = _mask(n, best[1])
        return "staged", [best[1], [u for u in movers if not f[u]]]
    groups = _grouped(e, movers, master)
    if groups is None and len(movers) <= MAX_SUBSET_MOVERS:
        # past a few movers this n^2-check fallback rescued none of the bench's stuck moves
        # (bench/transition_speed.py, 20-100 UAVs) and cost a third of a second each at 100
        groups = _one_by_one(e, movers, master)
    return None if groups is None else ("sequential", groups)


def _certified_pairs(e: Ends, firsts: list[list[int]], every: Mask, master: int) -> Iterable[list[int]]:
    """The subsets whose two stages (them first, then the other movers) are both certified,
    in order: a batch of stages at a time (stages_ok), sized to a few million table cells."""
    n = len(e.a)
    chunk = max(1, BATCH_CELLS // max(1, n * n))
    for k in range(0, len(firsts), chunk):
        part = firsts[k:k + chunk]
        f = np.zeros((len(part), n), dtype=bool)
        for i, first in enumerate(part):
            f[i, first] = True
        none = np.zeros_like(f)
        ok = e.stages_ok(none, f, master)
        rest = np.flatnonzero(ok)
        if rest.size:
            ok2 = e.stages_ok(f[rest], every[None, :] & ~f[rest], master)
            ok[rest] = ok2
        for i in np.flatnonzero(ok).tolist():
            yield part[i]


def _candidate_subsets(e: Ends, movers: Sequence[int], master: int, names: Sequence[str]) -> Iterable[list[int]]:
    """Non-empty proper subsets of the movers to fly first, in a fixed order: every one up to
    MAX_SUBSET_MOVERS movers (lowest mask first: mission order), else those off and those on
    one base -> master path of the start."""
    if len(movers) <= MAX_SUBSET_MOVERS:
        for mask in range(1, (1 << len(movers)) - 1):
            yield [u for i, u in enumerate(movers) if mask >> i & 1]
        return
    path = path_uavs(e, master, names)
    off = [u for u in movers if u not in path]
    on = [u for u in movers if u in path]
    for first in (off, on):
        if first and len(first) < len(movers):
            yield first


def path_uavs(e: Ends, master: int, names: Sequence[str]) -> set[int]:
    """The UAVs of a shortest base -> master path in the start's links (breadth first,
    neighbours in name order: a UAV's parent is the first UAV of the level before, in that
    level's order, that it is linked to, and a level is ordered by parent, then name)."""
    adj, base = e.links(np.zeros(len(e.a), dtype=bool))
    n = len(names)
    rank = np.empty(n, dtype=np.intp)
    rank[sorted(range(n), key=lambda i: names[i])] = np.arange(n)
    prev = np.full(n, -2, dtype=np.intp)  # -2: not reached, -1: linked to the base
    prev[base] = -1
    todo = np.flatnonzero(base)
    todo = todo[np.argsort(rank[todo])]
    while todo.size:
        step = adj[todo] & (prev == -2)
        new = np.flatnonzero(step.any(axis=0))
        first = step[:, new].argmax(axis=0)  # where in `todo` its parent stands
        prev[new] = todo[first]
        todo = new[np.lexsort((rank[new], first))]
    if not 0 <= master < n or prev[master] == -2:
        return set()
    out, u = set(), master
    while u != -1:
        out.add(u)
        u = int(prev[u])
    return out


def _grouped(e: Ends, movers: Sequence[int], master: int) -> list[list[int]] | None:
    """Stages of several movers: at each step the movers, in mission order, that join the
    stage while it stays certified (the first is the first mover certified alone)."""
    n = len(e.a)
    done, left, out = np.zeros(n, dtype=bool), list(movers), []
    while left:
        group = e.group(done, left, master)
        if not group:
            return None
        out.append(group)
        done[group] = True
        left = [u for u in left if not done[u]]
    return out


def _one_by_one(e: Ends, movers: Sequence[int], master: int) -> list[list[int]] | None:
    """Movers one at a time, each certified, the first certified one in mission order at each
    step (the rule before stages were grouped; tried when grouping gets stuck, for a few movers)."""
    n = len(e.a)
    done, left, out = np.zeros(n, dtype=bool), list(movers), []
    while left:
        u = next((u for u in left if e.stage_ok(done, _mask(n, [u]), master)), None)
        if u is None:
            return None
        out.append([u])
        done[u] = True
        left.remove(u)
    return out
