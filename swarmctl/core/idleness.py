"""Idleness: how long each coverage target has gone without a visit, in rounds and in seconds.

The patrolling measure (Machado et al. 2002; the ROS patrolling_sim benchmark): a node's
idleness at time t is t minus the time of its last visit (the run's start for a node not visited
yet). A visit is counted at the end of the round that reached the node, at that round's mission
time. Reported, over a window of the run:

  mean   the time average of the mean idleness over the targets;
  max    the worst idleness any target reached (the longest gap between two visits of a node,
         or from the window's start or the last visit to the end);
  revisit_ok_fraction  the fraction of node-time (targets with a revisit period) spent with an
         idleness within its period.

Two windows are kept: the whole run, and the steady state, from the first round after which
every target had been visited once (a patrol is judged there: before it, a far corner's
idleness is the time the swarm takes to get there at all). Every gap is integrated exactly
(idleness grows linearly between visits), so the figures do not depend on sampling.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Idleness", "IdlenessStats"]


@dataclass(frozen=True)
class IdlenessStats:
    mean_rounds: float
    max_rounds: int
    mean_s: float
    max_s: float
    revisit_ok_fraction: float | None  # None: no target has a revisit period
    from_round: int  # the window's start
    from_s: float
    steady: bool  # the window is the steady state (else the whole run: never all visited)


@dataclass
class _Window:
    """Sums over the gaps closed so far, each clipped to start at the window's start."""

    start_round: int
    start_s: float
    area_rounds: float = 0.0  # integral of idleness over node-rounds
    area_s: float = 0.0
    max_rounds: int = 0
    max_s: float = 0.0
    ok_s: float = 0.0
    timed_s: float = 0.0  # node-seconds of targets with a period

    def close(self, a_r: NDArray[np.int64], b_r: int, a_s: NDArray[np.float64], b_s: float,
              period_s: NDArray[np.float64]) -> None:
        """Gaps [a, b] of the given nodes (in rounds and in seconds) end now."""
        if a_r.size == 0:
            return
        lo_r = np.maximum(a_r, self.start_round)
        self.area_rounds += float((((b_r - a_r) ** 2 - (lo_r - a_r) ** 2) / 2).sum())
        self.max_rounds = max(self.max_rounds, int((b_r - a_r).max()))
        lo_s = np.maximum(a_s, self.start_s)
        self.area_s += float((((b_s - a_s) ** 2 - (lo_s - a_s) ** 2) / 2).sum())
        self.max_s = max(self.max_s, float((b_s - a_s).max()))
        timed = np.isfinite(period_s)
        if timed.any():
            ok = np.minimum(b_s, a_s[timed] + period_s[timed]) - lo_s[timed]
            self.ok_s += float(np.maximum(ok, 0.0).sum())
            self.timed_s += float((b_s - lo_s[timed]).sum())

    def snapshot(self) -> list[float]:
        return [self.start_round, self.start_s, self.area_rounds, self.area_s, self.max_rounds, self.max_s,
                self.ok_s, self.timed_s]

    @classmethod
    def restore(cls, v: list[float]) -> _Window:
        return cls(int(v[0]), float(v[1]), float(v[2]), float(v[3]), int(v[4]), float(v[5]), float(v[6]),
                   float(v[7]))


@dataclass
class Idleness:
    targets: NDArray[np.bool_]
    period_s: NDArray[np.float64]  # per node; inf: no revisit period
    last_round: NDArray[np.int64] = field(init=False)  # rounds done when last visited (0: never)
    last_s: NDArray[np.float64] = field(init=False)
    rounds: int = 0  # rounds done
    now_s: float = 0.0
    whole: _Window = field(init=False)
    steady: _Window | None = None

    def __post_init__(self) -> None:
        n = self.targets.size
        self.last_round = np.zeros(n, dtype=np.int64)
        self.last_s = np.zeros(n, dtype=np.float64)
        self.whole = _Window(0, 0.0)
        self._seen = np.zeros(n, dtype=bool)

    @property
    def has_periods(self) -> bool:
        return bool(np.isfinite(self.period_s[self.targets]).any())

    def visit(self, nodes: tuple[int, ...], t_s: float) -> None:
        """One round is done at mission time `t_s`; `nodes` were reached in it."""
        self.rounds += 1
        self.now_s = max(self.now_s, float(t_s))
        idx = np.asarray([n for n in nodes if self.targets[n]], dtype=np.int64)
        for w in (self.whole, self.steady):
            if w is not None:
                w.close(self.last_round[idx], self.rounds, self.last_s[idx], self.now_s, self.period_s[idx])
        self.last_round[idx] = self.rounds
        self.last_s[idx] = self.now_s
        self._seen[idx] = True
        if self.steady is None and bool(self._seen[self.targets].all()):
            self.steady = _Window(self.rounds, self.now_s)

    def current(self) -> tuple[int, float]:
        """(worst idleness now in rounds, in seconds) over the targets."""
        if not self.targets.any():
            return 0, 0.0
        return (int(self.rounds - self.last_round[self.targets].min()),
                float(self.now_s - self.last_s[self.targets].min()))

    def idle_s(self) -> NDArray[np.float64]:
        """Every node's idleness now, in seconds."""
        out: NDArray[np.float64] = self.now_s - self.last_s
        return out

    def stats(self, *, steady: bool) -> IdlenessStats:
        """The figures over the steady state (when asked and reached), else the whole run; the
        gaps still open count up to now."""
        w = self.steady if steady and self.steady is not None else self.whole
        tmp = _Window(**{k: getattr(w, k) for k in w.__dataclass_fields__})
        t = self.targets
        tmp.close(self.last_round[t], self.rounds, self.last_s[t], self.now_s, self.period_s[t])
        n = int(t.sum())
        span_r, span_s = self.rounds - w.start_round, self.now_s - w.start_s
        return IdlenessStats(
            mean_rounds=round(tmp.area_rounds / (n * span_r), 4) if n and span_r > 0 else 0.0,
            max_rounds=tmp.max_rounds,
            mean_s=round(tmp.area_s / (n * span_s), 3) if n and span_s > 0 else 0.0,
            max_s=round(tmp.max_s, 3),
            revisit_ok_fraction=(round(tmp.ok_s / tmp.timed_s, 4) if tmp.timed_s > 0 else 1.0)
            if self.has_periods else None,
            from_round=w.start_round,
            from_s=round(w.start_s, 3),
            steady=w is self.steady,
        )

    # --- checkpointing ---------------------------------------------------------------------------
    def snapshot(self) -> dict[str, Any]:
        return {"last_round": self.last_round.tolist(), "last_s": self.last_s.tolist(), "rounds": self.rounds,
                "now_s": self.now_s, "seen": self._seen.tolist(), "whole": self.whole.snapshot(),
                "steady": None if self.steady is None else self.steady.snapshot()}

    def restore(self, snap: dict[str, Any]) -> None:
        self.last_round = np.asarray(snap["last_round"], dtype=np.int64)
        self.last_s = np.asarray(snap["last_s"], dtype=np.float64)
        self.rounds = int(snap["rounds"])
        self.now_s = float(snap["now_s"])
        self._seen = np.asarray(snap["seen"], dtype=bool)
        self.whole = _Window.restore(snap["whole"])
        self.steady = None if snap["steady"] is None else _Window.restore(snap["steady"])

