"""The chapter's figures as PNG: visit heatmaps with obstacles, and chain cost per round."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon, Rectangle  # noqa: E402

from ..core.graph import MapGraph  # noqa: E402

__all__ = ["visit_heatmap", "chain_cost_plot"]


def visit_heatmap(graph: MapGraph, counts: Sequence[int], path: Path, title: str) -> Path:
    counts_a = np.asarray(counts)
    fig, ax = plt.subplots(figsize=(6, 5.4), dpi=110)
    for b in graph.boxes:
        ax.add_patch(Rectangle((b.x_m, b.y_m), b.width_m, b.height_m, color="#8b5a2b", alpha=0.85, zorder=1))
    for p in graph.polygons:
        ax.add_patch(Polygon(p.array, closed=True, color="#8b5a2b", alpha=0.85, zorder=1))
    s = graph.spacing_m
    sc = ax.scatter(graph.xy_m[:, 0], graph.xy_m[:, 1], c=counts_a, cmap="viridis", marker="s",
                    s=(s * 6.5) ** 2 / 25, zorder=2)
    bx, by = graph.xy_m[graph.base]
    ax.plot([bx], [by], marker="*", color="red", markersize=14, zorder=3, label="base")
    for (x, y), c in zip(graph.xy_m, counts_a, strict=True):
        ax.text(x, y, str(int(c)), ha="center", va="center", fontsize=6, color="white", zorder=4)
    ax.set_aspect("equal")
    ax.set_xlabel("x_m (east)")
    ax.set_ylabel("y_m (north)")
    ax.set_title(title, fontsize=8)
    fig.colorbar(sc, ax=ax, label="visits")
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.04), fontsize=7, frameon=False)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def chain_cost_plot(costs: Sequence[float], path: Path, title: str) -> Path:
    fig, ax = plt.subplots(figsize=(7, 3.2), dpi=110)
    ax.plot(np.arange(len(costs)), costs, lw=1)
    if len(costs):
        ax.axhline(float(np.mean(costs)), color="gray", ls="--", lw=0.8, label=f"mean {np.mean(costs):.2f}")
        ax.legend(fontsize=7)
    ax.set_xlabel("round")
    ax.set_ylabel("chain c_comm")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
