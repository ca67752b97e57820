"""`swarmctl simulate --report DIR`: one self-contained page for a sweep (every run, the
medians per beta, rounds per run against the lower bound, chain cost per round), with the
figures as PNG beside it."""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..report.html import page, png_tag  # noqa: E402
from .run import JSON_KEYS, SimResult  # noqa: E402

__all__ = ["write_sweep_report"]

RUN_KEYS = (*JSON_KEYS, "flight_distance_m", "detour_m")
MEDIAN_KEYS = ("beta", "runs", "rounds", "covered", "max_visits", "avg_visits", "comm_cost_mean", "comm_cost_max",
               "bottleneck_max", "lower_bound")


def _cell(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if isinstance(v, float):
        return f"{v:.4g}"
    return html.escape(str(v))


def _table(keys: Sequence[str], rows: Sequence[dict[str, Any]]) -> str:
    head = "".join(f"<th>{html.escape(k)}</th>" for k in keys)
    body = "".join("<tr>" + "".join(f"<td>{_cell(r[k])}</td>" for k in keys) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _rounds_figure(results: Sequence[SimResult], path: Path) -> Path:
    betas = list(dict.fromkeys(r.beta for r in results))
    fig, ax = plt.subplots(figsize=(6.5, 3.2), dpi=110)
    for i, b in enumerate(betas):
        rs = [r for r in results if r.beta == b]
        jitter = np.linspace(-0.15, 0.15, len(rs)) if len(rs) > 1 else np.zeros(1)
        ax.scatter(i + jitter, [r.rounds for r in rs], s=18, c=["#1f77b4" if r.covered else "#d62728" for r in rs],
                   zorder=2)
        ax.hlines(float(np.median([r.rounds for r in rs])), i - 0.3, i + 0.3, color="black", lw=2, zorder=3)
        ax.hlines(float(np.median([r.lower_bound for r in rs])), i - 0.3, i + 0.3, color="#d62728", lw=1, ls="--",
                  zorder=3)
    ax.set_xticks(range(len(betas)), [f"beta={b:g}" for b in betas])
    ax.set_ylabel("rounds")
    ax.set_title("rounds per run (black: median; dashed: median lower bound; red dots: not covered)", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _cost_figure(results: Sequence[SimResult], path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 3.2), dpi=110)
    shown: set[float] = set()
    for r in results:
        if r.beta in shown:
            continue  # the first seed of each beta
        shown.add(r.beta)
        ax.plot(np.arange(len(r.comm_costs)), r.comm_costs, lw=1, label=f"beta={r.beta:g}, seed {r.seed}")
    ax.set_xlabel("round")
    ax.set_ylabel("chain c_comm")
    ax.legend(fontsize=7)
    ax.set_title("chain cost per round", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def write_sweep_report(name: str, policy: str, solver: str, results: Sequence[SimResult],
                       medians: Sequence[dict[str, float]], out_dir: str | Path) -> Path:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = [{**r.row(), "flight_distance_m": r.flight_distance_m, "detour_m": r.detour_m} for r in results]
    rounds_png = _rounds_figure(results, out / "sweep-rounds.png")
    cost_png = _cost_figure(results, out / "sweep-chain-cost.png")
    sections = [
        ("Medians over the seeds, per beta", _table(MEDIAN_KEYS, medians)),
        ("Rounds per run", png_tag(rounds_png, "rounds per run")),
        ("Chain cost per round", png_tag(cost_png, "chain cost per round")),
        (f"Every run ({len(rows)})", _table(RUN_KEYS, rows)),
    ]
    covered = sum(r.covered for r in results)
    subtitle = f"{len(results)} runs, policy {policy}, solver {solver}: {covered} reached coverage"
    index = out / "index.html"
    index.write_text(page(f"swarmctl sweep: {name}", subtitle, sections), encoding="utf-8")
    return index
