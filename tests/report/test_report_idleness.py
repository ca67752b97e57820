"""The report's idleness section (report/idleness.py) on a patrol simulated with batteries and
revisit periods: the stalest target after each round is the core's own figure from the log, and
every target's worst wait, mean idleness and time within its period match a dense sampling of
its idleness; the page shows the summary's steady-state figures and the UAV-minutes in the air."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from swarmctl.cli import main
from swarmctl.report.idleness import node_idleness
from swarmctl.runlog.reader import load_run

REPO = Path(__file__).resolve().parents[2]
STEP_S = 0.25


@pytest.fixture(scope="module")
def patrol_log(tmp_path_factory) -> Path:
    log = tmp_path_factory.mktemp("patrol") / "patrol.jsonl"
    code = main(["simulate", str(REPO / "missions" / "patrol_70x70.yaml"), "--duration", "1500", "--log", str(log)])
    assert code == 0
    return log


def test_the_stalest_target_after_each_round_is_the_cores_figure(patrol_log):
    run = load_run(patrol_log)
    idle = node_idleness(run)
    assert idle is not None and idle.unit == "s"
    logged = np.asarray([r["idleness_max_s"] for r in run.rounds])
    assert np.abs(idle.series - logged).max() <= 0.002  # the log rounds to the millisecond
    assert idle.worst.max() >= run.summary["idleness_max_s"]  # the whole run holds the steady state


def test_each_targets_figures_match_a_dense_sampling_of_its_idleness(patrol_log):
    run = load_run(patrol_log)
    idle = node_idleness(run)
    assert idle is not None and idle.period_s is not None
    end = float(idle.times[-1])
    grid = np.arange(0.0, end, STEP_S) + STEP_S / 2  # midpoints: the integral of a sawtooth, sampled
    ok = []
    for k, node in enumerate(idle.targets.tolist()):
        visits = np.asarray([t for r, t in zip(run.rounds, idle.times, strict=True) if node in r["visits"]])
        last = np.concatenate([[0.0], visits])[np.searchsorted(visits, grid, side="right")]
        idleness = grid - last
        assert idle.worst[k] == pytest.approx(max(np.diff(np.concatenate([[0.0], visits, [end]]))), abs=1e-6)
        assert idle.mean[k] == pytest.approx(idleness.mean(), abs=STEP_S)
        ok.append(idleness <= idle.period_s[k])
    assert idle.ok_fraction == pytest.approx(float(np.mean(ok)), abs=0.01)
    assert 0 < idle.ok_fraction < 1  # the hot spot's 180 s is missed at times, the rest's 600 s mostly kept


def test_the_page_shows_the_steady_state_figures_and_the_uav_minutes(patrol_log, tmp_path):
    assert main(["report", str(patrol_log), "--out", str(tmp_path)]) == 0
    page = (tmp_path / "index.html").read_text()
    summary = load_run(patrol_log).summary
    section = page[page.index("<h2>Idleness</h2>"):]
    assert f"<td>worst idleness, steady state (s)</td><td>{summary['idleness_max_s']:.4g}</td>" in section
    assert f"<td>UAV-minutes in the air</td><td>{round(summary['airborne_s'] / 60, 1):.4g}</td>" in section
    assert f"<td>leaves</td><td>{summary['leaves']}</td>" in section and summary["leaves"] > 0
    assert len(re.findall(r'alt="worst idleness (over time|per target)"', section)) == 2


def test_a_log_without_times_counts_in_rounds(patrol_log, tmp_path):
    lines = []
    for line in patrol_log.read_text().splitlines():
        rec = json.loads(line)
        if rec.get("type") == "round":
            rec.pop("t_s", None)
            rec.pop("arrived_t_s", None)
        lines.append(json.dumps(rec))
    bare = tmp_path / "bare.jsonl"
    bare.write_text("\n".join(lines) + "\n")
    run = load_run(bare)
    idle = node_idleness(run)
    assert idle is not None and idle.unit == "rounds" and idle.ok_fraction is None
    logged = np.asarray([r["idleness_max_rounds"] for r in run.rounds])
    assert np.array_equal(idle.series, logged)
