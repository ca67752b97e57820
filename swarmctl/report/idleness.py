"""The report's idleness section: how stale every target got, from the log's rounds.

The summary line carries the run's figures over its steady state (core/idleness.py). The page
adds what a summary cannot: the worst idleness over mission time (so a user sees when a battery
rotation or a lost UAV let a part of the map go stale) and every target's own worst and mean
idleness over the whole run on the map. Both are replayed from the rounds' visits with the
core's rule: a visit counts when its round is done (`arrived_t_s`, else `t_s`; a log without
times counts in rounds), and idleness grows linearly between visits.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from ..runlog.reader import Run  # noqa: E402
from .figures import DPI, _save, node_map  # noqa: E402

__all__ = ["NodeIdleness", "node_idleness", "series_figure", "map_figure", "rows"]


@dataclass(frozen=True)
class NodeIdleness:
    targets: NDArray[np.int64]  # the coverage targets (node ids)
    worst: NDArray[np.float64]  # per target: its longest gap, whole run (unit below)
    mean: NDArray[np.float64]  # per target: its time-averaged idleness
    period_s: NDArray[np.float64] | None  # per target: its revisit period (inf: none); None: no periods
    ok_fraction: float | None  # node-time within the period, whole run
    times: NDArray[np.float64]  # each round's visit time
    series: NDArray[np.float64]  # worst idleness over the targets after each round
    unit: str  # "s" or "rounds"


def _visit_times(run: Run) -> tuple[NDArray[np.float64], str]:
    if run.rounds and all(r.get("arrived_t_s") is not None or r.get("t_s") is not None for r in run.rounds):
        t = [float(r["arrived_t_s"] if r.get("arrived_t_s") is not None else r["t_s"]) for r in run.rounds]
        return np.maximum.accumulate(np.asarray(t, dtype=np.float64)), "s"  # the core's clock never goes back
    return np.arange(1, len(run.rounds) + 1, dtype=np.float64), "rounds"


def node_idleness(run: Run) -> NodeIdleness | None:
    """None for a log without rounds or targets."""
    targets = np.flatnonzero(run.coverage_targets).astype(np.int64)
    if not run.rounds or targets.size == 0:
        return None
    times, unit = _visit_times(run)
    n = len(run.xy_m)
    is_target = np.zeros(n, dtype=bool)
    is_target[targets] = True
    last = np.zeros(n, dtype=np.float64)
    worst = np.zeros(n, dtype=np.float64)
    area = np.zeros(n, dtype=np.float64)  # integral of idleness over time
    raw = run.header.get("revisit_s")
    # periods are seconds: a log without times has none to hold them against
    period = np.asarray([np.inf if p is None else float(p) for p in raw], dtype=np.float64) \
        if isinstance(raw, list) and len(raw) == n and unit == "s" else None
    ok = np.zeros(n, dtype=np.float64)
    series = np.zeros(len(times), dtype=np.float64)
    for i, (r, t) in enumerate(zip(run.rounds, times.tolist(), strict=True)):
        idx = np.asarray([v for v in r.get("visits", []) if 0 <= int(v) < n and is_target[int(v)]], dtype=np.int64)
        gap = t - last[idx]
        worst[idx] = np.maximum(worst[idx], gap)
        area[idx] += gap * gap / 2
        if period is not None:
            ok[idx] += np.minimum(gap, period[idx])
        last[idx] = t
        series[i] = t - float(last[targets].min())
    end = float(times[-1])
    gap = end - last  # the gaps still open at the end count up to it
    worst = np.maximum(worst, gap)
    area += gap * gap / 2
    ok_fraction = None
    if period is not None:
        ok += np.minimum(gap, period)
        timed = targets[np.isfinite(period[targets])]
        if timed.size and end > 0:
            ok_fraction = float(ok[timed].sum() / (end * timed.size))
    mean = area / end if end > 0 else np.zeros(n)
    return NodeIdleness(targets, worst[targets], mean[targets],
                        None if period is None else period[targets], ok_fraction, times, series, unit)


def series_figure(run: Run, idle: NodeIdleness, path: Path) -> Path:
    """Worst idleness over the targets after each round, with the revisit periods."""
    fig, ax = plt.subplots(figsize=(7.5, 3.0), dpi=DPI)
    ax.step(idle.times, idle.series, where="post", lw=1.2, label="worst idleness")
    if idle.period_s is not None:
        for p in sorted({float(p) for p in idle.period_s if np.isfinite(p)})[:4]:
            ax.axhline(p, color="#d62728", ls="--", lw=1, label=f"revisit period {p:g} s")
    steady = (run.summary or {}).get("steady_from_s" if idle.unit == "s" else "steady_from_round")
    if isinstance(steady, (int, float)):
        ax.axvline(float(steady), color="#555", ls=":", lw=1, label="steady state from")
    ax.set_xlabel("mission time (s)" if idle.unit == "s" else "rounds")
    ax.set_ylabel(f"idleness ({idle.unit})")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("the stalest target after each round", fontsize=9)
    return _save(fig, path)


def map_figure(run: Run, idle: NodeIdleness, path: Path) -> Path:
    values = np.full(len(run.xy_m), np.nan)
    values[idle.targets] = idle.worst
    text = ["" for _ in range(len(run.xy_m))]
    for v, w in zip(idle.targets.tolist(), idle.worst.tolist(), strict=True):
        text[v] = f"{w:.0f}"
    return node_map(run, values, path, label=f"worst idleness ({idle.unit})",
                            title=f"{run.name}: each target's longest wait for a visit, whole run ({idle.unit})",
                            text=text)


def rows(run: Run, idle: NodeIdleness) -> list[tuple[str, Any]]:
    """The section's table: the summary's steady-state figures, then the whole run's per node."""
    s = run.summary or {}
    out: list[tuple[str, Any]] = []
    for key, name in (("mode", "coverage mode"), ("mission_s", "mission time (s)"),
                      ("steady_from_s", "steady state from (s)"),
                      ("idleness_mean_rounds", "mean idleness, steady state (rounds)"),
                      ("idleness_mean_s", "mean idleness, steady state (s)"),
                      ("idleness_max_rounds", "worst idleness, steady state (rounds)"),
                      ("idleness_max_s", "worst idleness, steady state (s)"),
                      ("revisit_ok_fraction", "node-time within its revisit period, steady state"),
                      ("leaves", "leaves"), ("rejoins", "rejoins"), ("battery_swaps", "battery swaps"),
                      ("min_landing_percent", "lowest battery at a landing (%)")):
        if s.get(key) is not None:
            out.append((name, s[key]))
    if isinstance(s.get("airborne_s"), (int, float)):
        out.append(("UAV-minutes in the air", round(float(s["airborne_s"]) / 60, 1)))
    i = int(np.argmax(idle.worst))
    out.append((f"stalest target, whole run ({idle.unit})", f"node {int(idle.targets[i])}: {idle.worst[i]:.4g}"))
    out.append((f"median target's worst idleness, whole run ({idle.unit})", float(np.median(idle.worst))))
    out.append((f"mean idleness over targets, whole run ({idle.unit})", float(idle.mean.mean())))
    if idle.ok_fraction is not None:
        out.append(("node-time within its revisit period, whole run", round(idle.ok_fraction, 4)))
    return out
