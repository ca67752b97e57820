"""`swarmctl run --sitl --console` driven from its page in a real browser (Debian's chromium,
headless, through Playwright's driver; no browser is downloaded): a click on a node sends the
next round's master there, a UAV marked busy becomes the master, a pause holds every goto, an
abort lands everyone; each read back from the run log."""

from __future__ import annotations

import math
import os
import shutil
import time
from pathlib import Path
from typing import Any

import pytest

from .console_run import ConsoleRun, mission_file

httpx = pytest.importorskip("httpx")
playwright_sync = pytest.importorskip("playwright.sync_api")

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run"]
# where the manual's screenshot is refreshed from (docs/console.md): CONSOLE_SCREENSHOT=docs/console.png
SCREENSHOT = os.environ.get("CONSOLE_SCREENSHOT")
pytestmark = pytest.mark.flight  # a real server and real clients: sockets


def _until(what: str, check: Any, timeout_s: float = 60.0, every_s: float = 0.2) -> Any:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        got = check()
        if got:
            return got
        time.sleep(every_s)
    raise AssertionError(f"timed out waiting for {what}")


def _applied(page: Any, n_tickets: int) -> bool:
    rows = page.locator("#tickets tbody tr")
    return rows.count() >= n_tickets and page.locator("#tickets tbody tr[data-state=queued]").count() == 0


@pytest.mark.slow
@pytest.mark.timeout(420)
@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (Debian: apt-get install -y chromium)")
def test_the_page_steers_the_master_marks_busy_pauses_and_aborts(tmp_path: Path) -> None:
    run = ConsoleRun(tmp_path, mission_file(tmp_path, 3, coverage={"beta": 1.0, "min_visits": 50}))
    client = httpx.Client(base_url=run.base, headers=run.auth, timeout=10)
    try:
        with playwright_sync.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            problems: list[str] = []
            page.on("pageerror", lambda exc: problems.append(str(exc)))
            page.on("requestfailed", lambda r: problems.append(f"failed {r.url}"))
            offsite: list[str] = []
            page.on("request", lambda r: None if r.url.startswith(run.base) else offsite.append(r.url))
            page.goto(run.url)
            page.wait_for_selector("body[data-ready='1']", timeout=30_000)
            assert "token" not in page.url  # the address bar forgot it
            _until("a first round", lambda: client.get("/api/status").json()["plan"] is not None)

            # 1. a click on a node: the master's next goto goes there
            m = client.get("/api/map").json()
            node = min((i for i in range(len(m["nodes"])) if i != m["base"]),
                       key=lambda i: math.dist(m["nodes"][i], (12.5, 12.5)))
            page.click(f"#map rect[data-node='{node}']")
            _until("the target applied", lambda: _applied(page, 1))

            # 2. busy: a UAV that is not the master becomes it
            status = client.get("/api/status").json()
            busy = next(u["uav"] for u in client.get("/api/uavs").json()
                        if u["uav"] != status["master"] and u["state"] == "active")
            page.click(f"#uavs button[data-uav='{busy}'][data-call='busy']")
            _until("busy applied", lambda: _applied(page, 2))
            _until(f"{busy} as master", lambda: (s := client.get("/api/status").json())["plan"]
                   and s["plan"]["master"] == busy, timeout_s=90)
            page.click(f"#uavs button[data-uav='{busy}'][data-call='free']")
            _until("free applied", lambda: _applied(page, 3))

            # 3. pause: no goto while paused (several rounds' worth of mission time), then resume
            page.click("#pause")
            _until("pause applied", lambda: _applied(page, 4), timeout_s=90)
            time.sleep(4.0)  # 40 mission seconds at speed factor 10
            page.wait_for_selector("#status:has-text('PAUSED')")
            shot = tmp_path / "console.png"
            page.screenshot(path=str(shot), full_page=True)
            page.click("#resume")
            _until("resume applied", lambda: _applied(page, 5))
            _until("a round after the pause", lambda: sum(r["type"] == "event" and r["kind"] == "resumed"
                                                          for r in run.records()) and True, timeout_s=30)

            # 4. abort: everyone home (then the server goes, and the page's polls with it)
            failed_before_abort = [x for x in problems if x.startswith("failed ")]
            page.click("#abort")
            code, out = run.wait(180)
            events = page.locator("#events li").count()
            browser.close()
        assert failed_before_abort == [] and offsite == []
        assert [x for x in problems if not x.startswith("failed ")] == []  # no script error, ever
        assert shot.stat().st_size > 20_000  # a page, not a blank
        if SCREENSHOT:
            shutil.copy(shot, SCREENSHOT)
        assert events > 5  # the stream delivered the typed events
    finally:
        client.close()
        run.stop()

    assert code == 3, "".join(run.err_lines)[-3000:]  # aborted before coverage: uncovered
    recs = run.records()
    summary = recs[-1]
    assert summary["type"] == "summary" and summary["reason"] == "aborted"
    assert sorted(summary["landed"]) == ["uav1", "uav2", "uav3"] and summary["not_landed"] == []
    assert "landed: uav1, uav2, uav3" in out

    rounds = [r for r in recs if r["type"] == "round"]
    events = [r for r in recs if r["type"] == "event"]
    # the target: the first round after it was applied sends its master's goto to the node
    t_set = next(e["t_s"] for e in events if e["kind"] == "operator_target_set" and e["node"] == node)
    hit = next(r for r in rounds if r["t_s"] >= t_set)
    assert hit["master_node"] == node and any(e.get("kind") == "operator_target" for e in hit["events"])
    gotos = [c for c in recs if c["type"] == "command" and c["command"] == "goto" and c["t_s"] >= hit["t_s"]]
    first = next(c for c in gotos if c["uav"] == hit["master"] and c["node"] is not None)
    assert first["node"] == node
    assert math.dist((first["x_m"], first["y_m"]), m["nodes"][node]) < 0.01

    # busy: the round loop made it the master
    t_busy = next(e["t_s"] for e in events if e["kind"] == "uav_state" and e["uav"] == busy and e["new"] == "busy")
    assert any(r["master"] == busy for r in rounds if r["t_s"] >= t_busy)

    # pause: not one goto between the loop's pause and its resume
    t_paused = next(e["t_s"] for e in events if e["kind"] == "paused")
    t_resumed = next(e["t_s"] for e in events if e["kind"] == "resumed")
    assert t_resumed - t_paused > 30.0
    assert not [c for c in recs if c["type"] == "command" and c["command"] == "goto"
                and t_paused < c["t_s"] < t_resumed]
    assert not [r for r in rounds if t_paused < r["t_s"] < t_resumed]
    assert any(r["t_s"] > t_resumed for r in rounds) or summary["t_s"] > t_resumed
