"""`swarmctl report`, `export-geojson` on simulator logs: the files, what they hold, and the
page in a real browser (Debian's chromium, headless): it loads offline, its script draws the
map, nothing reaches the console, and its screenshot is a real picture."""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from swarmctl.cli import main
from swarmctl.runlog import read_log
from swarmctl.runlog.reader import load_run
from tests.report_tools import assert_not_blank, chromium, console_lines, needs_chromium, png_pixels

REPO = Path(__file__).resolve().parents[2]
POLY_MISSION = REPO / "tests" / "data" / "polygon_mission.yaml"


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory) -> Path:
    log = tmp_path_factory.mktemp("sim") / "demo.jsonl"
    assert main(["simulate", str(REPO / "missions" / "demo.yaml"), "--log", str(log)]) == 0
    return log


@pytest.fixture(scope="module")
def sim_report(sim_log, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("report")
    assert main(["report", str(sim_log), "--out", str(out)]) == 0
    return out


def test_the_report_is_one_self_contained_page_and_its_figures(sim_report, sim_log):
    for name in ("index.html", "map.png", "chain-cost.png", "coverage.png", "timeline.png", "idleness.png",
                 "idleness-map.png", "map.geojson"):
        assert (sim_report / name).stat().st_size > 0, name
    assert not (sim_report / "battery.png").exists()  # a simulator log has no battery
    page = (sim_report / "index.html").read_text()
    # nothing is fetched: no external script, style, image or link (the SVG namespace is a name, not a fetch)
    assert not re.search(r"""(src|href)\s*=\s*["'](?!data:)""", page)
    assert "<link" not in page and "@import" not in page
    assert re.findall(r"https?://[^\"' )]+", page) == ["http://www.w3.org/2000/svg"] * 2
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', page)
    assert len(images) == 6
    for data in images:
        assert base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads(re.search(r'<script id="run-data" type="application/json">(.*?)</script>', page).group(1))
    rounds = [r for r in read_log(sim_log) if r["type"] == "round"]
    assert [r["chain"] for r in data["rounds"]] == [r["chain"] for r in rounds]
    assert len(data["nodes"]) == len(next(read_log(sim_log))["nodes"]) and data["targets"] == [34]
    summary = list(read_log(sim_log))[-1]
    assert f"<td>rounds</td><td>{summary['rounds']}</td>" in page


def test_the_figures_are_pictures(sim_report):
    for name in ("map.png", "chain-cost.png", "coverage.png", "timeline.png", "idleness.png", "idleness-map.png"):
        assert_not_blank(sim_report / name)


def test_the_timeline_roles_follow_the_rounds(sim_log):
    run = load_run(sim_log)
    roles = run.roles()
    for i, r in enumerate(run.rounds):
        assert roles[r["master"]][i] == "master"
        for u, node in r["assignment"].items():
            if u != r["master"]:
                assert roles[u][i] == ("relay" if node in r["relays"] else "spare")
    cov = run.coverage()
    assert cov[-1] == 1.0 and np.all(np.diff(cov) >= 0)


@needs_chromium
def test_the_page_in_a_real_browser(sim_report, tmp_path):
    page = sim_report / "index.html"
    dom = chromium(page, "--dump-dom")
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert console_lines(dom.stderr) == []
    n_nodes = len(json.loads(re.search(r'type="application/json">(.*?)</script>', page.read_text()).group(1))["nodes"])
    svg = re.search(r'<svg id="map".*?</svg>', dom.stdout, re.S).group(0)
    assert svg.count("<rect") >= n_nodes  # the script drew every node (and the boxes)
    chain = re.search(r'<polyline[^>]*points="([^"]+)"', svg).group(1)
    assert len(chain.split()) >= 2  # and the last round's chain
    assert "<b>round: </b>6 of 6" in dom.stdout  # the info panel shows the last round
    shot = tmp_path / "report.png"
    taken = chromium(page, f"--screenshot={shot}", "--window-size=1280,1600")
    assert taken.returncode == 0 and console_lines(taken.stderr) == []
    assert_not_blank(shot, min_inked=0.1)
    assert png_pixels(shot).shape[:2] == (1600, 1280)
    if os.environ.get("SWARMCTL_REPORT_SCREENSHOT"):  # how docs/report.png was made
        shutil.copy(shot, os.environ["SWARMCTL_REPORT_SCREENSHOT"])


# --- GeoJSON ---------------------------------------------------------------------------------


def test_geojson_has_the_nodes_with_visits_the_obstacles_and_the_chains(tmp_path):
    log = tmp_path / "poly.jsonl"
    assert main(["simulate", str(POLY_MISSION), "--log", str(log)]) == 0
    out = tmp_path / "run.geojson"
    assert main(["export-geojson", str(log), "--out", str(out)]) == 0
    fc = json.loads(out.read_text())
    run = load_run(log)
    frame = run.frame
    assert fc["type"] == "FeatureCollection"
    by_kind: dict[str, list[dict]] = {}
    for f in fc["features"]:
        by_kind.setdefault(f["properties"]["kind"], []).append(f)
    assert len(by_kind["area"]) == 1 and len(by_kind["base"]) == 1
    assert len(by_kind["obstacle"]) == len(run.boxes) + len(run.polygons) == 3
    counts = run.summary["counts"]
    xy = run.xy_m
    for f in by_kind["node"]:
        i = f["properties"]["node"]
        assert f["properties"]["visits"] == counts[str(i)]
        lon, lat = f["geometry"]["coordinates"]
        x, y, _ = frame.to_local(lat, lon, frame.alt_amsl_m)
        assert abs(x - xy[i, 0]) < 2e-3 and abs(y - xy[i, 1]) < 2e-3  # 1e-8 degrees: about a millimetre
    assert len(by_kind["node"]) == len(xy)
    for f in by_kind["area"] + by_kind["obstacle"]:
        ring = np.array(f["geometry"]["coordinates"][0])
        assert (ring[0] == ring[-1]).all()
        signed = np.sum(ring[:-1, 0] * ring[1:, 1] - ring[1:, 0] * ring[:-1, 1])
        assert signed > 0  # counter-clockwise (RFC 7946's right-hand rule)
    poly = next(f for f in by_kind["obstacle"] if f["properties"]["shape"] == "polygon")
    local = [frame.to_local(lat, lon, frame.alt_amsl_m)[:2] for lon, lat in poly["geometry"]["coordinates"][0][:-1]]
    assert sorted((round(x, 2), round(y, 2)) for x, y in local) == sorted(map(tuple, run.polygons[0]))
    chains = by_kind["chain"]
    assert [c["properties"]["round"] for c in chains] == [r["round"] for r in run.rounds]
    for c, r in zip(chains, run.rounds, strict=True):
        if len(r["chain"]) >= 2:
            assert len(c["geometry"]["coordinates"]) == len(r["chain"])


def test_reports_of_logs_that_are_not_logs_exit_2(tmp_path, capsys):
    bad = tmp_path / "x.jsonl"
    bad.write_text('{"type": "round"}\n')
    assert main(["report", str(bad), "--out", str(tmp_path / "r")]) == 2
    assert "the first line is not a run log header" in capsys.readouterr().err
    assert main(["export-mcap", str(tmp_path / "missing.jsonl"), "--out", str(tmp_path / "x.mcap")]) == 2
    assert "cannot read" in capsys.readouterr().err


# --- the sweep report ------------------------------------------------------------------------


def test_simulate_report_is_a_page_of_every_run_and_the_medians(tmp_path, capsys):
    out = tmp_path / "sweep"
    args = ["simulate", str(REPO / "missions" / "demo.yaml"), "--beta", "0", "1", "--seeds", "0-2", "--json"]
    assert main([*args, "--report", str(out)]) == 0
    results = json.loads(capsys.readouterr().out)["results"]
    page = (out / "index.html").read_text()
    assert (out / "sweep-rounds.png").exists() and (out / "sweep-chain-cost.png").exists()
    medians, runs = re.findall(r"<table>(.*?)</table>", page)
    assert medians.count("<tr>") == 1 + 2 and runs.count("<tr>") == 1 + len(results) == 7
    for r in results:  # each run's row, in order
        assert f"<td>{r['beta']:.4g}</td><td>{r['seed']}</td><td>{r['policy']}</td>" in runs
    rounds_med = sorted(r["rounds"] for r in results if r["beta"] == 0)[1]
    assert f"<tr><td>0</td><td>3</td><td>{rounds_med}</td>" in medians
    assert len(re.findall(r'src="data:image/png;base64,', page)) == 2
    assert not re.search(r"""(src|href)\s*=\s*["'](?!data:)""", page)


@needs_chromium
def test_the_sweep_page_in_a_real_browser(tmp_path):
    out = tmp_path / "sweep"
    assert main(["simulate", str(REPO / "missions" / "demo.yaml"), "--beta", "0", "1", "--report", str(out)]) == 0
    shot = tmp_path / "sweep.png"
    run = chromium(out / "index.html", f"--screenshot={shot}", "--window-size=1200,1200")
    assert run.returncode == 0 and console_lines(run.stderr) == []
    assert_not_blank(shot, min_inked=0.05)


@needs_chromium
def test_a_log_cut_after_its_header_still_makes_a_page(sim_log, tmp_path):
    cut = tmp_path / "cut.jsonl"
    cut.write_text(sim_log.read_text().splitlines()[0] + "\n")  # a run killed before its first round
    out = tmp_path / "r"
    assert main(["report", str(cut), "--out", str(out)]) == 0
    assert "none: the log ends before the run did" in (out / "index.html").read_text()
    dom = chromium(out / "index.html", "--dump-dom")
    assert dom.returncode == 0 and console_lines(dom.stderr) == []
    assert "no rounds in this log" in dom.stdout
