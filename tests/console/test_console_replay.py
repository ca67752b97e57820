"""The console's page, read-only, over a finished run log: `swarmctl report` writes it beside
its index.html, and in a real browser it draws the log's map (the report's drawing code) with
the final visits, the last round's UAVs and the log's events, with nothing to steer and nothing
fetched."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from swarmctl.cli import main

playwright_sync = pytest.importorskip("playwright.sync_api")

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run"]


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (Debian: apt-get install -y chromium)")
def test_report_writes_the_console_page_read_only_over_the_log(tmp_path: Path, capsys) -> None:
    log = tmp_path / "run.jsonl"
    assert main(["simulate", str(ROOT / "missions" / "demo.yaml"), "--log", str(log)]) == 0
    assert main(["report", str(log), "--out", str(tmp_path / "report")]) == 0
    assert "console.html" in capsys.readouterr().out
    page_file = tmp_path / "report" / "console.html"
    recs = [json.loads(line) for line in log.read_text().splitlines()]
    summary = recs[-1]
    counts = [summary["counts"].get(str(i), 0) for i in range(len(recs[0]["nodes"]))]
    last = [r for r in recs if r["type"] == "round"][-1]

    with playwright_sync.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        page = browser.new_page()
        problems: list[str] = []
        page.on("pageerror", lambda exc: problems.append(str(exc)))
        fetched: list[str] = []
        page.on("request", lambda r: fetched.append(r.url))
        page.goto(page_file.as_uri())
        page.wait_for_selector("body[data-ready='1']", timeout=30_000)
        labels = page.eval_on_selector_all("#map text", "ts => ts.map(t => t.textContent)")
        cells = page.locator("#map rect[data-node]").count()
        uav_marks = page.locator("#map circle[data-uav]").count()
        visible_buttons = [b for b in page.locator("button").all() if b.is_visible()]
        status = page.inner_text("#status")
        plan = page.inner_text("#plan")
        rows = page.locator("#uavs tbody tr").count()
        browser.close()
    assert problems == [] and fetched == [page_file.as_uri()]  # one file, nothing else
    assert cells == len(counts)
    assert [int(t) for t in labels[:len(counts)]] == counts  # the final visits, node by node
    assert uav_marks == len(last["assignment"]) and rows == len(recs[0]["uavs"])
    assert visible_buttons == []  # read-only: nothing to steer
    assert f"ended: {summary['reason']}" in status and f"master {last['master']}" in plan
