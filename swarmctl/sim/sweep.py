"""Sweeps of offline runs over betas and seeds, their table of medians, logs and figures.

Runs go one after the other, or to an executor: a local process pool (`jobs`) or an existing
Dask distributed scheduler (`cluster`, through `Client.get_executor()`, which is a
concurrent.futures.Executor too, so both take the same path). On that path a worker, which may
be another machine, writes its run's log to a file of its own and sends the text back with the
result; the sweep writes it where a local run would have, byte for byte the same.
"""

from __future__ import annotations

import importlib
import statistics
import sys
import tempfile
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, TextIO

from ..core.vocab import Policy, Solver
from ..errors import SwarmctlError
from ..mission import Mission
from ..runlog import RunLog
from ..world import build_world
from .run import SimResult, simulate

__all__ = ["ClusterError", "SweepSpec", "run_sweep", "print_table", "print_patrol_table", "summarise"]

CLUSTER_TIMEOUT_S = 30.0  # connecting to the scheduler


class ClusterError(SwarmctlError, RuntimeError):
    """The Dask scheduler could not be used (not installed, unreachable, wrong address)."""

    def lines(self, command: str, source: str = "") -> list[str]:
        return [f"swarmctl {command}: --cluster: {self}"]


@dataclass(frozen=True)
class SweepSpec:
    mission_path: str
    betas: tuple[float, ...]
    seeds: tuple[int, ...]
    policy: Policy
    solver: Solver
    min_visits: int | None = None
    max_rounds: int | None = None
    log: Path | None = None
    plots: Path | None = None
    duration_s: float | None = None  # --duration: the mission time limit (a patrol's length)

    def log_path(self, beta: float, seed: int) -> Path | None:
        if self.log is None:
            return None
        if len(self.betas) * len(self.seeds) == 1:
            return self.log
        return self.log.with_name(f"{self.log.stem}-b{beta:g}-s{seed}{self.log.suffix or '.jsonl'}")


def _one(mission: Mission, spec: SweepSpec, beta: float, seed: int, path: Path | None = None) -> SimResult:
    world = build_world(mission, seed, beta=beta, policy=spec.policy, solver=spec.solver,
                        min_visits=spec.min_visits)
    if path is None:
        return simulate(world, max_rounds=spec.max_rounds, duration_s=spec.duration_s)
    with RunLog(path) as log:
        return simulate(world, max_rounds=spec.max_rounds, duration_s=spec.duration_s, log=log)


def _one_sent(mission: Mission, spec: SweepSpec, beta: float, seed: int) -> tuple[SimResult, str | None]:
    """A run on an executor's worker: the result and, when the sweep keeps logs, the log's text."""
    if spec.log_path(beta, seed) is None:
        return _one(mission, spec, beta, seed), None
    with tempfile.TemporaryDirectory(prefix="swarmctl-run-") as tmp:
        path = Path(tmp) / "run.jsonl"
        result = _one(mission, spec, beta, seed, path)
        return result, path.read_text(encoding="utf-8")


@contextmanager
def _executor(jobs: int, cluster: str | None) -> Iterator[Executor]:
    if cluster is None:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            yield pool
        return
    try:
        # untyped (no stubs); an optional extra, imported only when a cluster is asked for
        distributed: Any = importlib.import_module("distributed")
    except ImportError:
        raise ClusterError("needs Dask distributed: pip install 'swarmctl[cluster]'") from None
    try:
        client = distributed.Client(cluster, timeout=CLUSTER_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ClusterError(f"cannot reach the scheduler at {cluster}: {exc}") from None
    try:
        with client.get_executor(pure=False) as pool:  # each run is a task of its own
            yield pool
    finally:
        client.close()


def run_sweep(mission: Mission, spec: SweepSpec, *, jobs: int = 1, cluster: str | None = None,
              progress: bool = False, out: TextIO = sys.stderr) -> list[SimResult]:
    """Every (beta, seed) run, in that order. `cluster`: a Dask scheduler address
    (tcp://HOST:8786) to run them on instead of `jobs` local processes. `progress`: rich's bar
    on `out` (the CLI asks for it only when stderr is a terminal)."""
    from ..report.live import SweepProgress

    tasks = [(b, s) for b in spec.betas for s in spec.seeds]
    bar = SweepProgress(len(tasks), progress, out)
    results: list[SimResult] = []
    try:
        if cluster is None and (jobs <= 1 or len(tasks) == 1):
            for b, s in tasks:
                results.append(_one(mission, spec, b, s, spec.log_path(b, s)))
                bar.step()
        else:
            with _executor(jobs, cluster) as pool:
                futures = [pool.submit(_one_sent, mission, spec, b, s) for b, s in tasks]
                for (b, s), f in zip(tasks, futures, strict=True):
                    result, text = f.result()
                    path = spec.log_path(b, s)
                    if path is not None and text is not None:
                        path.parent.mkdir(parents=True, exist_ok=True)
                        with open(path, "w", encoding="utf-8") as log:  # the worker's bytes, as written
                            log.write(text)
                    results.append(result)
                    bar.step()
    finally:
        bar.close()
    if spec.plots is not None:
        write_plots(mission, spec, results)
    return results


def write_plots(mission: Mission, spec: SweepSpec, results: list[SimResult]) -> list[Path]:
    from ..report.plots import chain_cost_plot, visit_heatmap

    plots = spec.plots
    assert plots is not None  # run_sweep calls this only when plots are asked for
    plots.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    first_seed = spec.seeds[0]
    for r in results:
        if r.seed != first_seed:
            continue
        world = build_world(mission, r.seed, beta=r.beta, policy=spec.policy, solver=spec.solver)
        tag = f"b{r.beta:g}-s{r.seed}"
        goal = spec.min_visits or mission.coverage.min_visits
        state = "covered" if r.covered else "NOT covered"
        written.append(visit_heatmap(
            world.graph, r.counts, plots / f"visits-{tag}.png",
            f"{mission.name}: visits, beta={r.beta:g}, {spec.policy}, {r.rounds} rounds ({state}, goal {goal})"))
        written.append(chain_cost_plot(
            r.comm_costs, plots / f"chain-cost-{tag}.png",
            f"{mission.name}: chain cost per round, beta={r.beta:g}, {spec.policy}"))
    return written


def _median(rs: list[SimResult], key: str) -> float:
    m: float = statistics.median(getattr(r, key) for r in rs)
    return m


def summarise(results: list[SimResult]) -> list[dict[str, float]]:
    """One row per beta: medians over seeds (covered: the fraction of seeds that reached coverage)."""
    rows: list[dict[str, float]] = []
    for beta in dict.fromkeys(r.beta for r in results):
        rs = [r for r in results if r.beta == beta]
        med = partial(_median, rs)
        rows.append({
            "beta": beta, "runs": len(rs), "rounds": med("rounds"),
            "covered": sum(r.covered for r in rs) / len(rs),
            "max_visits": med("max_visits"), "avg_visits": med("avg_visits"),
            "comm_cost_mean": med("comm_cost_mean"), "comm_cost_max": med("comm_cost_max"),
            "bottleneck_max": med("bottleneck_max"), "lower_bound": med("lower_bound"),
        })
    return rows


CHAPTER_NOTE = ("policy chapter: the chapter's loop as written, for reproducing its tables; swarmctl's own "
                "covers in far fewer rounds (the default reach-cheap, or --policy lookahead)")


def _policy_line(results: list[SimResult], out: TextIO) -> None:
    """A sweep of the chapter's loop says so above its columns: its rounds are not the product's."""
    if any(r.policy == "chapter" for r in results):
        out.write(CHAPTER_NOTE + "\n")


def print_table(results: list[SimResult], out: TextIO) -> None:
    _policy_line(results, out)
    header = ("beta", "runs", "rounds", "covered", "max_vis", "avg_vis", "cost_mean", "cost_max",
              "worst_link", "lower_bnd")
    out.write("  ".join(f"{h:>9}" for h in header) + "\n")
    for row in summarise(results):
        cells = [f"{row['beta']:g}", str(row["runs"]), f"{row['rounds']:g}", f"{row['covered']:.0%}",
                 f"{row['max_visits']:g}", f"{row['avg_visits']:.2f}", f"{row['comm_cost_mean']:.2f}",
                 f"{row['comm_cost_max']:.2f}", f"{row['bottleneck_max']:.2f}", f"{row['lower_bound']:g}"]
        out.write("  ".join(f"{c:>9}" for c in cells) + "\n")


def print_patrol_table(results: list[SimResult], out: TextIO) -> None:
    """A patrol sweep: medians over seeds per beta of its time, idleness and battery figures."""
    _policy_line(results, out)
    header = ("beta", "runs", "rounds", "mission_s", "idle_mean", "idle_max", "idle_max_s", "revisit_ok",
              "leaves", "rejoins", "min_land%")
    out.write("  ".join(f"{h:>10}" for h in header) + "\n")
    for beta in dict.fromkeys(r.beta for r in results):
        rs = [r for r in results if r.beta == beta]
        med = partial(_median, rs)
        ok = [r.revisit_ok_fraction for r in rs if r.revisit_ok_fraction is not None]
        land = [r.min_landing_percent for r in rs if r.min_landing_percent is not None]
        cells = [f"{beta:g}", str(len(rs)), f"{med('rounds'):g}", f"{med('mission_s'):.0f}",
                 f"{med('idleness_mean_rounds'):.2f}", f"{med('idleness_max_rounds'):g}",
                 f"{med('idleness_max_s'):.0f}", f"{statistics.median(ok):.1%}" if ok else "-",
                 f"{med('leaves'):g}", f"{med('rejoins'):g}", f"{min(land):.1f}" if land else "-"]
        out.write("  ".join(f"{c:>10}" for c in cells) + "\n")
