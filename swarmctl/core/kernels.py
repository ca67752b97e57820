"""Compiled (numba) loops for the two hot spots of a planning round, each doing exactly what its
numpy / Python twin does, so either can run (tests/core/test_kernels.py compares them):

- `layered_pass`: exact.layered_table's windowed layered pass (with its cut for wanted targets);
- `grow_untied`: spares.SpareGrower.grow for a whole batch of candidate chains at once, up to
  the first tie of each. A tie is where the plain code draws from the seeded generator; a
  candidate that reaches one is reported with its picks so far, and the caller grows it on in
  Python, in candidate order, so the generator sees the same draws in the same order. Ties are rare (about one spare
  in twenty on the reference map), so nearly every tree is grown here.

Why compiled: on the reference map a round is ~40 candidate trees of a few spares each and a
five-layer pass over 2,600 edges, and numpy's cost there is the call, not the arithmetic
(~1.3 ms a round in numpy and Python, ~0.5 ms with these; see BENCHMARKS.md).
Without numba (or with ENABLED set False, as the tests do) the twins run instead. Dual ascent's
loops (the MLMC tree and the dual step) are compiled the same way, in mlmc.py, with this switch.

The floating-point operations are the twins' own, in the same order: a candidate cost is
cur[tail] + (c_comm[edge] + term[head]), minima and comparisons are exact, and no fast-math.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["ENABLED", "compiled", "layered_pass", "grow_untied", "warm"]

# numba is imported, and the kernels compiled (or loaded from numba's cache on disk), when a
# kernel is first called: a process that never plans never pays for it. warm() does it now.
ENABLED = importlib.util.find_spec("numba") is not None
_COMPILED: dict[Any, Any] = {}


def _compiled(fn: Any) -> Any:
    """fn compiled (once a process; numba's disk cache across processes), for this module's
    kernels and those of modules with loops of their own (mlmc.py)."""
    got = _COMPILED.get(fn)
    if got is None:
        numba = importlib.import_module("numba")
        got = _COMPILED[fn] = numba.njit(cache=True, nogil=True)(fn)
    return got


compiled = _compiled


def _layered_pass(out_indptr: Any, out_indices: Any, in_indptr: Any, in_tails: Any, base_in: Any, term: Any,
                  has_term: bool, source: int, max_hops: int, has_goal: bool, goal: Any, cur: Any, pred: Any,
                  ch_nodes: Any, ch_values: Any, ch_ptr: Any) -> int:  # pragma: no cover - compiled
    """Fills cur (final costs), pred (per layer) and the changes (nodes and values per layer,
    ch_ptr[k - 1]:ch_ptr[k]); returns the number of layers that changed something."""
    n = len(cur)
    mark = np.zeros(n, dtype=np.bool_)
    changed = np.empty(n, dtype=np.int64)
    changed[0] = source
    n_changed = 1
    heads = np.empty(n, dtype=np.int64)
    new_nodes = np.empty(n, dtype=np.int64)
    new_vals = np.empty(n, dtype=np.float64)
    new_pred = np.empty(n, dtype=np.int64)
    total = 0
    layers = 0
    for k in range(1, max_hops + 1):
        n_heads = 0
        for c in range(n_changed):
            u = changed[c]
            for e in range(out_indptr[u], out_indptr[u + 1]):
                v = out_indices[e]
                if v != source and not mark[v]:
                    mark[v] = True
                    heads[n_heads] = v
                    n_heads += 1
        if n_heads == 0:
            break
        hs = np.sort(heads[:n_heads])
        n_new = 0
        for h in range(n_heads):
            v = hs[h]
            mark[v] = False
            best = np.inf
            first = -1
            for e in range(in_indptr[v], in_indptr[v + 1]):
                w = base_in[e] + term[v] if has_term else base_in[e]
                cand = cur[in_tails[e]] + w
                if cand < best:
                    best = cand
                    first = e
            if best < cur[v]:
                new_nodes[n_new] = v
                new_vals[n_new] = best
                new_pred[n_new] = in_tails[first]
                n_new += 1
        if n_new == 0:
            break
        dearest = -np.inf
        for i in range(n_new):
            v = new_nodes[i]
            cur[v] = new_vals[i]
            pred[k, v] = new_pred[i]
            ch_nodes[total + i] = v
            ch_values[total + i] = new_vals[i]
        total += n_new
        ch_ptr[k] = total
        layers = k
        n_changed = 0
        if has_goal:
            for t in goal:
                if cur[t] > dearest:
                    dearest = cur[t]
            for i in range(n_new):
                if new_vals[i] <= dearest:
                    changed[n_changed] = new_nodes[i]
                    n_changed += 1
        else:
            changed[:n_new] = new_nodes[:n_new]
            n_changed = n_new
    return layers


def layered_pass(out_indptr: NDArray[np.int64], out_indices: NDArray[np.int64], in_indptr: NDArray[np.int64],
                 in_tails: NDArray[np.int64], base_in: NDArray[np.float64], term: NDArray[np.float64] | None,
                 source: int, max_hops: int, goal: NDArray[np.int64] | None, pred: NDArray[np.int64],
                 ) -> tuple[NDArray[np.float64], list[tuple[NDArray[np.int64], NDArray[np.float64]]]]:
    """The pass into `pred` (all -1 on entry); returns the final costs and each layer's changes."""
    n = len(in_indptr) - 1
    cur = np.full(n, np.inf)
    cur[source] = 0.0
    ch_nodes = np.empty(n * max_hops, dtype=np.int64)  # each layer changes each node at most once
    ch_values = np.empty(len(ch_nodes), dtype=np.float64)
    ch_ptr = np.zeros(max_hops + 1, dtype=np.int64)
    layers = _compiled(_layered_pass)(out_indptr, out_indices, in_indptr, in_tails, base_in,
                           term if term is not None else np.zeros(0), term is not None, source, max_hops,
                           goal is not None, goal if goal is not None else np.zeros(0, dtype=np.int64), cur, pred,
                           ch_nodes, ch_values, ch_ptr)
    changes = [(ch_nodes[ch_ptr[k - 1]:ch_ptr[k]], ch_values[ch_ptr[k - 1]:ch_ptr[k]]) for k in range(1, layers + 1)]
    return cur, changes


def _grow_untied(indptr: Any, indices: Any, key: Any, base: int, occ_ptr: Any, occ: Any, n_spares: Any,
                 picks: Any, n_picks: Any, tied: Any) -> None:  # pragma: no cover - compiled
    n = len(key)
    taken = np.zeros(n, dtype=np.int64)  # == c + 1: taken in candidate c's tree
    seen = np.zeros(n, dtype=np.int64)  # == c + 1: on candidate c's frontier list
    front = np.empty(n, dtype=np.int64)
    for c in range(len(n_spares)):
        gen = c + 1
        n_front = 0
        taken[base] = gen
        for i in range(occ_ptr[c], occ_ptr[c + 1]):
            taken[occ[i]] = gen
        for i in range(-1, occ_ptr[c + 1] - occ_ptr[c]):  # -1: the base
            u = base if i < 0 else occ[occ_ptr[c] + i]
            for e in range(indptr[u], indptr[u + 1]):
                m = indices[e]
                if seen[m] != gen:
                    seen[m] = gen
                    front[n_front] = m
                    n_front += 1
        got = 0
        while got < n_spares[c]:
            least = 0
            found = False
            for i in range(n_front):
                m = front[i]
                if taken[m] != gen and (not found or key[m] < least):
                    least = key[m]
                    found = True
            if not found:
                break  # nothing connected left to take
            best = -1
            ties = 0
            for i in range(n_front):
                m = front[i]
                if taken[m] != gen and key[m] == least:
                    ties += 1
                    best = m
            if ties > 1:
                tied[c] = True  # the plain code draws here: the caller grows this one
                break
            picks[c, got] = best
            got += 1
            taken[best] = gen
            for e in range(indptr[best], indptr[best + 1]):
                m = indices[e]
                if seen[m] != gen:
                    seen[m] = gen
                    front[n_front] = m
                    n_front += 1
        n_picks[c] = got


def grow_untied(indptr: NDArray[np.int64], indices: NDArray[np.int64], key: NDArray[np.int64], base: int,
                occupied: list[list[int]], n_spares: list[int]) -> tuple[list[list[int]], list[bool]]:
    """Each candidate's spare tree (occupied[i] its chain nodes, n_spares[i] its spares), and
    whether it met a tie (True: its picks are those made before the tie, the rest is the
    caller's)."""
    count = len(occupied)
    occ_ptr = np.zeros(count + 1, dtype=np.int64)
    np.cumsum([len(o) for o in occupied], out=occ_ptr[1:])
    occ = np.fromiter((m for o in occupied for m in o), dtype=np.int64, count=int(occ_ptr[-1]))
    width = max(max(n_spares, default=0), 0)
    picks = np.zeros((count, width), dtype=np.int64)
    n_picks = np.zeros(count, dtype=np.int64)
    tied = np.zeros(count, dtype=np.bool_)
    spares = np.asarray(n_spares, dtype=np.int64)
    _compiled(_grow_untied)(indptr, indices, key, base, occ_ptr, occ, spares, picks, n_picks, tied)
    rows = picks.tolist()
    return [row[:k] for row, k in zip(rows, n_picks.tolist(), strict=True)], tied.tolist()


def warm() -> bool:
    """Compile (or load from numba's on-disk cache) both kernels now, on a three-node line, so
    that the first planning round does not pay for it; False when numba is not there. The first
    compile on a machine takes seconds (measured 1-9 s here, by load); later processes load the
    cache (swarmctl/core/__pycache__) in a fraction of a second."""
    if not ENABLED:
        return False
    indptr = np.array([0, 1, 3, 4], dtype=np.int64)
    indices = np.array([1, 0, 2, 1], dtype=np.int64)
    layered_pass(indptr, indices, indptr, indices, np.ones(4), np.zeros(3), 0, 2, np.array([2], dtype=np.int64),
                 np.full((3, 3), -1, dtype=np.int64))
    layered_pass(indptr, indices, indptr, indices, np.ones(4), None, 0, 2, None, np.full((3, 3), -1, dtype=np.int64))
    grow_untied(indptr, indices, np.zeros(3, dtype=np.int64), 0, [[1]], [1])
    return True
