"""Patrolling: what the planner chases when the goal is a bounded idleness, not a visit count.

In `coverage.mode: patrol` with the idleness term (`PlannerConfig.patrol_term = "idleness"`) the
planner's policy and the chain's coverage term read *staleness levels* instead of visit counts.
A target's period-weighted idleness is its idleness over its revisit period (`revisit_s`; a
target without one takes the longest period given, and with no period at all every target
weighs the same); divided by the largest such value it lies in [0, 1], and

    level = round(LEVELS * (1 - weighted idleness / the largest))

is 0 for the stalest targets and LEVELS for the ones just visited. A level plays the part a
visit count plays in `visits` mode: the policy steers to the lowest level (the stalest nodes)
and the chain's term is c_cov = beta * level(destination). Levels never grow with the length of
the run, which is the chapter's concern about counts in long-term operation (it suggests
normalising the counts or a sliding window; `bench/patrol_terms.py` measures those against this
term, and this one won: docs/patrol.md).

Nodes that are no coverage target (the base, nodes beyond the mission's reach) sit at the top
level, as if just visited: nothing is gained there (a spare would otherwise park on them).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["LEVELS", "staleness_levels", "levels_of", "weighted_idleness", "node_periods_s"]

LEVELS = 32  # measured: bench/patrol_terms.py (2 .. 256 levels; 32 has the lowest worst case)


def node_periods_s(revisit_s: tuple[float, ...], n_nodes: int) -> NDArray[np.float64]:
    """Every node's revisit period (inf: none); `revisit_s` empty means no node has one."""
    if not revisit_s:
        return np.full(n_nodes, np.inf)
    out = np.asarray(revisit_s, dtype=np.float64)
    if out.size != n_nodes:
        raise ValueError(f"revisit_s has {out.size} periods for {n_nodes} nodes")
    return out


def weighted_idleness(idle_s: NDArray[np.float64], period_s: NDArray[np.float64],
                      targets: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Idleness over period per node (0 outside the targets)."""
    finite = np.isfinite(period_s) & targets
    fill = float(period_s[finite].max()) if finite.any() else 1.0
    periods = np.where(np.isfinite(period_s), period_s, fill)
    out: NDArray[np.float64] = np.where(targets, idle_s / periods, 0.0)
    return out


def staleness_levels(idle_s: NDArray[np.float64], period_s: NDArray[np.float64],
                     targets: NDArray[np.bool_], levels: int = LEVELS) -> NDArray[np.int64]:
    """The level of every node (see the module): 0 stalest ... `levels` just visited."""
    return levels_of(weighted_idleness(idle_s, period_s, targets), targets, levels)


def levels_of(w: NDArray[np.float64], targets: NDArray[np.bool_], levels: int = LEVELS) -> NDArray[np.int64]:
    """The levels of nodes whose weighted idleness (weighted_idleness) is `w`."""
    top = float(w[targets].max()) if targets.any() else 0.0
    if top <= 0.0:
        return np.where(targets, 0, levels).astype(np.int64)
    lv = np.rint(levels * (1.0 - w / top)).astype(np.int64)
    out: NDArray[np.int64] = np.where(targets, lv, levels)
    return out
