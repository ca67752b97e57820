"""Dual ascent's two loops (chain.dual_ascent, the chapter's Algorithm 1): the MLMC tree and the
dual step, each as a Python / numpy twin and the same loops compiled with numba (issue 25).

- `mlmc_tree`: Dijkstra over labels (y, q) = (cost with every edge raised by alpha, hops), with
  the tolerant tie-break described there. `tree` runs it, compiled when kernels.ENABLED.
- `dual_step`: over the edges S = {(n, n'): q[n'] > q[n] + 1}, whether S is empty, the depth
  sum of the termination guard and alpha's step eps. The twin is numpy over every edge.

Why compiled: the tree is a heap Dijkstra over the whole map, one per alpha step, in plain
Python ~90 ms on the 1 km map (38,763 nodes, 752k links; 543 ms under cProfile), where the
exact solver's whole round takes ~17 ms. The loops are the twins' own: the same additions in
the same order (cand = y[u] + (w[e] + alpha)), the same tolerant comparisons, no fast-math.
The heap is a different binary heap of (y, q, node) tuples, but every pop takes the least
entry in that total order, and entries equal in all three are the same entry, so it pops the
same sequence as heapq and the labels, depths and predecessors are heapq's, bit for bit.

A faster formulation with the same answer: stop the tree once no label on the target's chain
can change (`target`). Nothing else of the tree is read when that chain has few enough hops,
which is how nearly every round ends (one tree per round on the maps we measured). Why it is
safe: pops come in nondecreasing (y, q) order (an edge adds w + alpha >= 0, and a zero adds a
hop), so every later candidate label is cand >= y_u, the last popped cost. A label y_v changes
only to cand < y_v or to a tie, cand - y_v <= TIE_REL_TOL * cand + TIE_ABS_TOL. Once
y_u * (1 - 3 rel) > Y + 3 abs, with Y the dearest label on the target's chain, neither can
happen to any node of that chain (the factor 3 covers the rounding of both tests), and a
node's predecessor changes only with its label, so the chain, its hops and its cost are
final. When the chain has too many hops, dual ascent needs the whole tree (S reads every edge):
it grows that tree once without the stop, and from then on grows whole trees only.
"""

from __future__ import annotations

import heapq
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import kernels

__all__ = ["TIE_ABS_TOL", "TIE_REL_TOL", "DualStep", "dual_step", "mlmc_tree", "tree", "tree_path"]

# Dual ascent makes progress only through ties (after alpha += eps, the new shorter chain costs
# exactly as much as the old one in real arithmetic), so label costs a, b are treated as equal
# when |a - b| <= TIE_REL_TOL * max(a, b) + TIE_ABS_TOL. Costs are sums of O(10) numbers of
# magnitude O(1..100); rounding errors are ~1e-14 relative, far below 1e-9, while genuinely
# different chain costs on our maps differ by far more than 1e-9 relative.
TIE_REL_TOL = 1e-9
TIE_ABS_TOL = 1e-12
# the stop's margin (module docstring): labels cheaper than this much above the chain's can change
STOP_REL = 1.0 - 3.0 * TIE_REL_TOL
STOP_ABS = 3.0 * TIE_ABS_TOL


def _chain_is_final(y: list[float], pred: list[int], source: int, target: int, n: int, yu: float) -> bool:
    dearest = y[target]
    if not yu * STOP_REL > dearest + STOP_ABS:
        return False  # cheap test first: the target's own label may still change
    node, steps = target, 0
    while node != source and steps <= n:
        node = pred[node]
        if node < 0:
            return False
        dearest = max(dearest, y[node])
        steps += 1
    return yu * STOP_REL > dearest + STOP_ABS


def mlmc_tree(indptr_l: list[int], indices_l: list[int], w_l: list[float], n: int, source: int,
              alpha: float, target: int = -1) -> tuple[list[float], list[int], list[int]]:
    """Dijkstra over labels (y, q) = (cost with every edge raised by alpha, hops), ordered cost
    first then hops, over the whole graph. Returns y, q (-1 if unreachable) and predecessors.

    Ties use the tolerance above. Because the heap orders labels exactly while comparisons are
    tolerant, a node may be improved (by a tie with fewer hops) after it was expanded; it is
    then simply pushed and expanded again (label correcting), which keeps the tree consistent.
    With a `target` (>= 0) it stops once the target's chain is final (module docstring): the
    chain is the whole tree's, the other labels may be unfinished.
    """
    inf = math.inf
    unreached = n + 1  # a depth larger than any real one, so "fewer hops" tests need no branch
    y = [inf] * n
    q = [unreached] * n
    pred = [-1] * n
    y[source] = 0.0
    q[source] = 0
    heap: list[tuple[float, int, int]] = [(0.0, 0, source)]
    pop, push = heapq.heappop, heapq.heappush
    rel, eps_abs = TIE_REL_TOL, TIE_ABS_TOL
    while heap:
        yu, qu, u = pop(heap)
        if yu != y[u] or qu != q[u]:
            continue  # stale entry
        if target >= 0 and q[target] != unreached and _chain_is_final(y, pred, source, target, n, yu):
            break
        q1 = qu + 1
        for e in range(indptr_l[u], indptr_l[u + 1]):
            v = indices_l[e]
            cand = yu + (w_l[e] + alpha)
            yv = y[v]
            if cand < yv:
                # Accept unless it is only a tie (within tolerance) without fewer hops. An
                # unreached v has q = n + 1, so it is always accepted (no inf arithmetic).
                if q1 >= q[v] and yv - cand <= rel * yv + eps_abs:
                    continue
            elif not (q1 < q[v] and cand - yv <= rel * cand + eps_abs):
                continue  # dearer, or a tie without fewer hops: keep the current label
            if v == source:
                continue
            y[v] = cand
            q[v] = q1
            pred[v] = u
            push(heap, (cand, q1, v))
    return y, [d if d != unreached else -1 for d in q], pred


def _mlmc_tree(indptr: Any, indices: Any, w: Any, source: int, alpha: float, target: int, y: Any, q: Any,
               pred: Any) -> None:  # pragma: no cover - compiled
    """mlmc_tree in loops, into y (all inf), q (all n + 1) and pred (all -1); q keeps n + 1
    for the unreached. The heap: three arrays, sifted as a binary heap, grown by doubling."""
    n = len(y)
    unreached = n + 1
    rel = 1e-9  # TIE_REL_TOL (module constants read as globals are frozen at compile time anyway)
    eps_abs = 1e-12  # TIE_ABS_TOL
    stop_rel = 1.0 - 3.0 * rel
    stop_abs = 3.0 * eps_abs
    cap = 1024
    hy = np.empty(cap, dtype=np.float64)
    hq = np.empty(cap, dtype=np.int64)
    hv = np.empty(cap, dtype=np.int64)
    y[source] = 0.0
    q[source] = 0
    hy[0] = 0.0
    hq[0] = 0
    hv[0] = source
    size = 1
    while size > 0:
        yu, qu, u = hy[0], hq[0], hv[0]
        size -= 1
        if size > 0:  # the last entry sifted down from the root
            ly, lq, lv = hy[size], hq[size], hv[size]
            i = 0
            while True:
                c = 2 * i + 1
                if c >= size:
                    break
                d = c + 1  # the lesser child, in (y, q, node) order
                if d < size and (hy[d] < hy[c] or (hy[d] == hy[c] and (hq[d] < hq[c] or (hq[d] == hq[c]
                                                                                      and hv[d] < hv[c])))):
                    c = d
                if not (hy[c] < ly or (hy[c] == ly and (hq[c] < lq or (hq[c] == lq and hv[c] < lv)))):
                    break
                hy[i], hq[i], hv[i] = hy[c], hq[c], hv[c]
                i = c
            hy[i], hq[i], hv[i] = ly, lq, lv
        if yu != y[u] or qu != q[u]:
            continue
        if target >= 0 and q[target] != unreached and yu * stop_rel > y[target] + stop_abs:
            dearest = y[target]
            node = target
            steps = 0
            broken = False
            while node != source and steps <= n:
                node = pred[node]
                if node < 0:
                    broken = True
                    break
                if y[node] > dearest:
                    dearest = y[node]
                steps += 1
            if not broken and yu * stop_rel > dearest + stop_abs:
                break
        q1 = qu + 1
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            cand = yu + (w[e] + alpha)
            yv = y[v]
            if cand < yv:
                if q1 >= q[v] and yv - cand <= rel * yv + eps_abs:
                    continue
            elif not (q1 < q[v] and cand - yv <= rel * cand + eps_abs):
                continue
            if v == source:
                continue
            y[v] = cand
            q[v] = q1
            pred[v] = u
            if size == cap:
                cap *= 2
                ny = np.empty(cap, dtype=np.float64)
                nq = np.empty(cap, dtype=np.int64)
                nv = np.empty(cap, dtype=np.int64)
                ny[:size] = hy[:size]
                nq[:size] = hq[:size]
                nv[:size] = hv[:size]
                hy, hq, hv = ny, nq, nv
            i = size  # sifted up from the new leaf
            size += 1
            while i > 0:
                p = (i - 1) // 2
                if not (cand < hy[p] or (cand == hy[p] and (q1 < hq[p] or (q1 == hq[p] and v < hv[p])))):
                    break
                hy[i], hq[i], hv[i] = hy[p], hq[p], hv[p]
                i = p
            hy[i], hq[i], hv[i] = cand, q1, v


def tree(indptr: NDArray[np.int64], indices: NDArray[np.int64], w: NDArray[np.float64], source: int, alpha: float,
         target: int = -1) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """mlmc_tree as arrays (y, q with -1 for unreached, pred): compiled when kernels.ENABLED."""
    n = len(indptr) - 1
    if not kernels.ENABLED:
        y_l, q_l, pred_l = mlmc_tree(indptr.tolist(), indices.tolist(), w.tolist(), n, source, alpha, target)
        return np.asarray(y_l, dtype=np.float64), np.asarray(q_l, dtype=np.int64), np.asarray(pred_l, dtype=np.int64)
    y = np.full(n, np.inf)
    q = np.full(n, n + 1, dtype=np.int64)
    pred = np.full(n, -1, dtype=np.int64)
    kernels.compiled(_mlmc_tree)(indptr, indices, w, source, float(alpha), target, y, q, pred)
    q[q == n + 1] = -1
    return y, q, pred


def tree_path(pred: NDArray[np.int64], source: int, target: int) -> tuple[int, ...] | None:
    """The tree's chain source ... target, or None when the predecessors do not lead there."""
    n = len(pred)
    path = [target]
    while path[-1] != source:
        u = int(pred[path[-1]])
        if u < 0 or len(path) > n:
            return None  # broken or cyclic predecessor chain (cannot happen; guarded anyway)
        path.append(u)
    return tuple(reversed(path))


DualStep = tuple[bool, int, float]  # (S is not empty, sum of the depths > 0, eps over S; inf if S is empty)


def _numpy_step(indptr: NDArray[np.int64], indices: NDArray[np.int64], w: NDArray[np.float64], y: NDArray[np.float64],
                q: NDArray[np.int64], alpha: float) -> DualStep:
    tails = np.repeat(np.arange(len(indptr) - 1, dtype=np.int64), np.diff(indptr))
    # S: edges that would shorten a tree chain, q[n'] > q[n] + 1 (tails reachable only).
    in_s = (q[tails] >= 0) & (q[indices] > q[tails] + 1)
    depth_sum = int(q[q > 0].sum())
    if not in_s.any():
        return False, depth_sum, math.inf
    u_s, v_s = tails[in_s], indices[in_s]
    slack = (y[u_s] + (w[in_s] + alpha)) - y[v_s]
    return True, depth_sum, float(np.min(slack / (q[v_s] - (q[u_s] + 1))))


def _dual_step(indptr: Any, indices: Any, w: Any, y: Any, q: Any, alpha: float) -> Any:  # pragma: no cover - compiled
    depth_sum = 0
    for d in q:
        if d > 0:
            depth_sum += d
    found = False
    eps = np.inf
    for u in range(len(indptr) - 1):
        qu = q[u]
        if qu < 0:
            continue
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            if q[v] > qu + 1:
                found = True
                step = ((y[u] + (w[e] + alpha)) - y[v]) / (q[v] - (qu + 1))
                if step < eps:
                    eps = step
    return found, depth_sum, eps


def dual_step(indptr: NDArray[np.int64], indices: NDArray[np.int64], w: NDArray[np.float64], y: NDArray[np.float64],
              q: NDArray[np.int64], alpha: float) -> DualStep:
    """S's emptiness, the depth sum and eps of one dual step over a whole tree (y, q from `tree`)."""
    if not kernels.ENABLED:
        return _numpy_step(indptr, indices, w, y, q, alpha)
    found, depth_sum, eps = kernels.compiled(_dual_step)(indptr, indices, w, y, q, float(alpha))
    return bool(found), int(depth_sum), float(eps)
