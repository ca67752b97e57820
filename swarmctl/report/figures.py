"""The report's figures as PNG (matplotlib, no display): the map with its visit heatmap, chain
cost and worst link per round, coverage against the lower bound, the UAVs' roles and events,
and battery curves (flights). Each function writes one file and returns its path."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.artist import Artist  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch, Polygon, Rectangle  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from ..runlog.reader import ROLES, Run  # noqa: E402

__all__ = ["map_figure", "node_map", "cost_figure", "coverage_figure", "timeline_figure", "battery_figure",
           "ROLE_COLOURS"]

ROLE_COLOURS = {"master": "#d62728", "relay": "#1f77b4", "spare": "#2ca02c", "busy": "#ff7f0e", "out": "#dddddd"}
OBSTACLE = "#8b5a2b"
DPI = 110


def _save(fig: Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def map_figure(run: Run, path: Path) -> Path:
    """Area, obstacles, base, targets and the grid coloured by final visit counts."""
    counts = run.final_counts()
    return node_map(run, counts.astype(np.float64), path, label="visits",
                    title=f"{run.name}: visits per node after {len(run.rounds)} rounds",
                    text=[str(int(c)) for c in counts])


def node_map(run: Run, values: NDArray[np.float64], path: Path, *, label: str, title: str,
             text: list[str] | None = None) -> Path:
    """The map with every node a cell coloured by `values` (NaN: grey), `text` written in the
    cells on maps of up to 400 nodes."""
    xy = run.xy_m
    fig, ax = plt.subplots(figsize=(6.4, 5.6), dpi=DPI)
    ax.add_patch(Polygon(np.asarray(run.area), closed=True, fill=False, ec="#444", lw=1.2, ls="--", zorder=0))
    for x, y, w, h in run.boxes:
        ax.add_patch(Rectangle((x, y), w, h, color=OBSTACLE, alpha=0.85, zorder=1))
    for verts in run.polygons:
        ax.add_patch(Polygon(np.asarray(verts), closed=True, color=OBSTACLE, alpha=0.85, zorder=1))
    area = np.asarray(run.area)
    lo, hi = np.minimum(area.min(axis=0), xy.min(axis=0)), np.maximum(area.max(axis=0), xy.max(axis=0))
    pad = 0.03 * float(max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    fig.canvas.draw()  # so the axes know their size: a cell is drawn 80 % of the grid spacing wide
    bbox = ax.get_window_extent()
    pt_per_m = min(bbox.width / (hi[0] - lo[0] + 2 * pad), bbox.height / (hi[1] - lo[1] + 2 * pad)) * 72 / DPI
    side_pt = max(2.0, 0.8 * run.spacing_m * pt_per_m)
    known = np.isfinite(values)
    top = float(values[known].max()) if known.any() else 1.0
    ax.scatter(xy[~known, 0], xy[~known, 1], color="#cccccc", marker="s", s=side_pt ** 2, zorder=2)
    sc = ax.scatter(xy[known, 0], xy[known, 1], c=values[known], cmap="viridis", marker="s", s=side_pt ** 2,
                    zorder=2, vmin=0, vmax=max(1.0, top))
    if text is not None and len(xy) <= 400:
        for (x, y), s in zip(xy, text, strict=True):
            ax.text(x, y, s, ha="center", va="center", fontsize=min(7.0, side_pt * 0.45), color="white", zorder=3)
    bx, by = xy[run.base]
    ax.plot([bx], [by], marker="*", color="red", markersize=15, zorder=4, ls="none")
    if run.targets:
        t = xy[run.targets]
        ax.plot(t[:, 0], t[:, 1], marker="o", mfc="none", mec="#ff00ff", mew=2, markersize=side_pt * 1.2, ls="none",
                zorder=4)
    ax.set_aspect("equal")
    ax.set_xlabel("x_m (east)")
    ax.set_ylabel("y_m (north)")
    ax.set_title(title, fontsize=9)
    fig.colorbar(sc, ax=ax, label=label, shrink=0.85)
    handles: list[Artist] = [Line2D([], [], marker="*", color="red", markersize=10, ls="none", label="base"),
                             Patch(color=OBSTACLE, label="obstacle")]
    if run.targets:
        handles.insert(1, Line2D([], [], marker="o", mfc="none", mec="#ff00ff", mew=2, markersize=8, ls="none",
                                 label="targets"))
    ax.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.0, 1.05), ncol=3, fontsize=7, frameon=False)
    return _save(fig, path)


def cost_figure(run: Run, path: Path) -> Path:
    """The chain's c_comm and its costliest link, per round."""
    rounds = np.arange(len(run.rounds))
    cost = [float(r.get("comm_cost") or 0.0) for r in run.rounds]
    worst = [float(r.get("bottleneck_cost") or 0.0) for r in run.rounds]
    fig, ax = plt.subplots(figsize=(7, 3.0), dpi=DPI)
    ax.plot(rounds, cost, lw=1, label="chain cost (sum of c_comm)")
    ax.plot(rounds, worst, lw=1, color="#d62728", label="worst link (largest c_comm)")
    if cost:
        ax.axhline(float(np.mean(cost)), color="gray", ls="--", lw=0.8, label=f"mean chain cost {np.mean(cost):.2f}")
    ax.set_xlabel("round")
    ax.set_ylabel("c_comm")
    ax.legend(fontsize=7)
    ax.set_title("chain cost and worst link per round", fontsize=9)
    return _save(fig, path)


def coverage_figure(run: Run, path: Path) -> Path:
    """Fraction of coverage targets at the goal after each round (and over mission time for a
    flight), with the tether lower bound on the rounds."""
    cov = run.coverage()
    times = run.round_times_s()
    fig, axes = plt.subplots(1, 2 if times else 1, figsize=(7.5 if times else 6, 3.0), dpi=DPI, squeeze=False)
    ax = axes[0, 0]
    ax.step(np.arange(1, len(cov) + 1), cov, where="post", lw=1.2, label="covered")
    lb = run.header.get("lower_bound")
    if lb is not None:
        ax.axvline(float(lb), color="#d62728", ls="--", lw=1, label=f"lower bound {lb} rounds")
    ax.set_xlabel("rounds")
    ax.set_ylabel(f"targets with >= {run.header.get('min_visits', 1)} visits")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=7, loc="lower right")
    if times:
        ax2 = axes[0, 1]
        ax2.step(times, cov, where="post", lw=1.2, color="#2ca02c")
        ax2.set_xlabel("mission time (s)")
        ax2.set_ylim(0, 1.05)
    fig.suptitle("coverage", fontsize=9)
    return _save(fig, path)


def timeline_figure(run: Run, path: Path) -> Path:
    """One row per UAV, one cell per round coloured by its role; its state events marked."""
    roles = run.roles()
    uavs = run.uavs
    grid = np.array([[ROLES.index(r) for r in roles[u]] for u in uavs], dtype=float).reshape(len(uavs), -1)
    fig, ax = plt.subplots(figsize=(7.5, 0.45 * len(uavs) + 1.4), dpi=DPI)
    cmap = ListedColormap([ROLE_COLOURS[r] for r in ROLES])
    if grid.size:
        ax.imshow(grid, aspect="auto", cmap=cmap, vmin=-0.5, vmax=len(ROLES) - 0.5, interpolation="nearest",
                  extent=(-0.5, grid.shape[1] - 0.5, len(uavs) - 0.5, -0.5))
    marks = {"missing": "x", "rejoin": "^", "leave": "v", "busy": "s", "free": "o", "target_found": "*"}
    for i, r in enumerate(run.rounds):
        for e in r.get("events", []):
            uav = e.get("uav")
            if uav in uavs and e.get("kind") in marks:
                ax.plot([i], [uavs.index(uav)], marker=marks[e["kind"]], color="black", ms=6, ls="none")
    ax.set_yticks(range(len(uavs)), uavs)
    ax.set_xlabel("round")
    handles: list[Artist] = [Patch(color=ROLE_COLOURS[r], label=r) for r in ROLES]
    handles += [Line2D([], [], marker=m, color="black", ls="none", label=k) for k, m in marks.items()]
    ax.legend(handles=handles, loc="lower left", bbox_to_anchor=(0, 1.02), ncol=6, fontsize=6.5, frameon=False)
    return _save(fig, path)


def battery_figure(run: Run, path: Path) -> Path | None:
    """Battery per UAV over mission time, from a flight's samples (None: no battery data)."""
    series: dict[str, tuple[list[float], list[float]]] = {}
    for s in run.samples:
        if s.get("battery_percent") is not None:
            t, b = series.setdefault(str(s["uav"]), ([], []))
            t.append(float(s["t_s"]))
            b.append(float(s["battery_percent"]))
    if not series:
        return None
    fig, ax = plt.subplots(figsize=(7, 3.0), dpi=DPI)
    for uav in run.uavs:
        if uav in series:
            ax.plot(*series[uav], lw=1, label=uav)
    ax.set_xlabel("mission time (s)")
    ax.set_ylabel("battery (%)")
    ax.set_ylim(0, 105)
    ax.legend(fontsize=7, ncol=5)
    ax.set_title("battery", fontsize=9)
    return _save(fig, path)
