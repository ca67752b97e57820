"""Visit counts and the coverage term of the edge cost, c_cov = beta * count(destination).

Two counts are kept: `total` (every visit since the start, which decides coverage) and the
count the cost term reads, which is either the total, the total less its minimum
(`normalise`: the term stays bounded in long runs, as the chapter suggests), or the visits of
the last `window_rounds` rounds only (a sliding window).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import TypedDict

import numpy as np
from numpy.typing import NDArray

__all__ = ["VisitCounts"]


class CountsSnapshot(TypedDict):
    total: list[int]
    recent: list[list[int]]


@dataclass
class VisitCounts:
    n_nodes: int
    base: int
    normalise: bool = False
    window_rounds: int | None = None
    # coverage targets; default every node but the base. Nodes no chain can reach are left out
    # by the planner: they can never be visited, and the chapter leaves them at 0 too.
    target_mask: NDArray[np.bool_] | None = None
    total: NDArray[np.int64] = field(init=False)
    _recent: deque[tuple[int, ...]] = field(init=False)
    _windowed: NDArray[np.int64] = field(init=False)

    def __post_init__(self) -> None:
        self.total = np.zeros(self.n_nodes, dtype=np.int64)
        self._windowed = np.zeros(self.n_nodes, dtype=np.int64)
        self._recent = deque()
        mask = np.ones(self.n_nodes, dtype=bool) if self.target_mask is None else self.target_mask.copy()
        mask[self.base] = False
        self.target_mask = mask

    def add_round(self, nodes: list[int] | tuple[int, ...]) -> tuple[int, ...]:
        """Count one visit for each distinct non-base node; returns the nodes counted (sorted)."""
        counted = tuple(sorted({int(n) for n in nodes if int(n) != self.base}))
        idx = np.asarray(counted, dtype=np.int64)
        self.total[idx] += 1
        if self.window_rounds is not None:
            self._windowed[idx] += 1
            self._recent.append(counted)
            if len(self._recent) > self.window_rounds:
                old = np.asarray(self._recent.popleft(), dtype=np.int64)
                self._windowed[old] -= 1
        return counted

    def cost_counts(self) -> NDArray[np.float64]:
        """The counts c_cov reads, as float64 (base excluded from the minimum)."""
        counts = self._windowed if self.window_rounds is not None else self.total
        out = counts.astype(np.float64)
        targets = self.targets()
        if self.normalise and targets.any():
            out -= out[targets].min()
            # nodes outside the targets (beyond K hops) stay at 0 visits and would go negative,
            # which the chain solvers reject; no count term is below "least visited"
            np.maximum(out, 0.0, out=out)
            out[self.base] = 0.0
        return out

    def edge_weights(self, c_comm: NDArray[np.float64], dest: NDArray[np.int64], beta: float) -> NDArray[np.float64]:
        """c_tot per edge = c_comm + beta * count(destination)."""
        term = self.node_term(beta)
        if term is None:
            return c_comm.astype(np.float64, copy=True)
        return c_comm + term[dest]

    def node_term(self, beta: float) -> NDArray[np.float64] | None:
        """c_cov per destination node, beta * count (None when beta is 0: c_tot = c_comm).

        c_tot of an edge is c_comm + node_term[head], the same float as in `edge_weights`; a
        solver that reads only the edges it visits takes it from here instead of from a
        whole-map edge array built every round."""
        if beta == 0.0:
            return None
        term: NDArray[np.float64] = beta * self.cost_counts()
        return term

    def targets(self) -> NDArray[np.bool_]:
        """Boolean mask of coverage targets."""
        assert self.target_mask is not None  # only None before __post_init__ fills it in
        return self.target_mask

    def covered(self, min_visits: int) -> bool:
        return bool((self.total[self.targets()] >= min_visits).all())

    # --- checkpointing: small, JSON-friendly -------------------------------------------------
    def snapshot(self) -> CountsSnapshot:
        return {"total": self.total.tolist(), "recent": [list(r) for r in self._recent]}

    def restore(self, snap: CountsSnapshot) -> None:
        self.total = np.asarray(snap["total"], dtype=np.int64)
        self._recent = deque(tuple(r) for r in snap["recent"])
        self._windowed = np.zeros(self.n_nodes, dtype=np.int64)
        for r in self._recent:
            self._windowed[np.asarray(r, dtype=np.int64)] += 1
