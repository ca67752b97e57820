"""The live view: rich's table and progress bar on a terminal, the plain lines elsewhere.

A stand-in swarm gives the status rows and events (the shell under test only prints them);
terminals are stand-in streams that say they are one, as rich asks `isatty()`.
"""

from __future__ import annotations

import asyncio
import io
import re
from collections.abc import AsyncIterator
from pathlib import Path

from swarmctl.cli.run import _print_events, format_status
from swarmctl.control import events as ev
from swarmctl.control.swarm import UavStatus
from swarmctl.mission import load_mission
from swarmctl.report.live import status_table
from swarmctl.sim.sweep import SweepSpec, run_sweep

REPO = Path(__file__).resolve().parents[2]
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


class StandInSwarm:
    def __init__(self) -> None:
        self.rows = [UavStatus("uav1", "master", "ok", 87.0, 6, 2.5), UavStatus("uav2", "relay", "ok", 25.0, 3, None),
                     UavStatus("uav3", "missing", "link lost", None, None, None)]

    def status(self) -> list[UavStatus]:
        return self.rows

    async def events(self) -> AsyncIterator[ev.SwarmEvent]:
        for e in (ev.UavStateChanged(1.0, "uav3", "active", "missing", "link lost"),
                  ev.RoundCompleted(2.5, 0, (6, 3), ("uav1", "uav2"), False),
                  ev.MasterChanged(3.0, "uav1", "uav2", "handover"),
                  ev.TargetFound(3.5, 6, "uav1"), ev.CoverageReached(4.0, 1)):
            await asyncio.sleep(0)
            yield e


def test_plain_lines_when_not_a_terminal():
    out = io.StringIO()
    swarm = StandInSwarm()
    asyncio.run(_print_events(swarm, out))  # type: ignore[arg-type]
    assert out.getvalue() == (
        "[t=    1.0s] uav3: active -> missing (link lost)\n"
        f"[t=    2.5s] round 0: visited [6, 3]\n{format_status(swarm)}\n"  # type: ignore[arg-type]
        "[t=    3.0s] master uav1 -> uav2 (handover)\n"
        "[t=    3.5s] target found at node 6 by uav1\n"
        "[t=    4.0s] coverage reached after 1 rounds\n")
    assert "\x1b" not in out.getvalue()


def test_a_live_table_on_a_terminal():
    out = Terminal()
    asyncio.run(_print_events(StandInSwarm(), out))  # type: ignore[arg-type]
    text = ANSI.sub("", out.getvalue())
    assert "\x1b[" in out.getvalue()  # drawn in place, with the terminal's control codes
    for line in ("uav3: active -> missing (link lost)", "round 0: visited [6, 3]", "coverage reached after 1 rounds"):
        assert line in text
    assert "round 0, t=2.5 s" in text  # the table's title names the last round
    rows = [line for line in text.splitlines() if line.startswith("│ uav")]
    last = rows[-3:]
    assert [r.split("│")[1].strip() for r in last] == ["uav1", "uav2", "uav3"]
    assert [c.strip() for c in last[0].split("│")[1:-1]] == ["uav1", "master", "ok", "87%", "6", "2.5"]
    assert [c.strip() for c in last[2].split("│")[1:-1]] == ["uav3", "missing", "link lost", "-", "-", "-"]


def test_the_status_table_has_a_row_per_uav():
    from rich.console import Console

    console = Console(file=io.StringIO(), width=100, color_system=None)
    console.print(status_table(StandInSwarm().rows, "round 3"))
    text = console.file.getvalue()  # type: ignore[attr-defined]
    assert text.splitlines()[0].strip() == "round 3"
    assert sum(line.startswith("│ uav") for line in text.splitlines()) == 3


def test_the_sweep_shows_rich_progress_on_a_terminal_only():
    mission = load_mission(REPO / "missions" / "demo.yaml")
    spec = SweepSpec(str(REPO / "missions" / "demo.yaml"), (0.0, 1.0), (0,), "lookahead", "dual-ascent")
    tty, pipe = Terminal(), io.StringIO()
    a = run_sweep(mission, spec, progress=True, out=tty)
    b = run_sweep(mission, spec, progress=False, out=pipe)
    assert [r.row() for r in a] == [r.row() for r in b]
    assert pipe.getvalue() == ""
    text = ANSI.sub("", tty.getvalue())
    assert "sweep" in text and "2/2 runs" in text
