"""The live view on a terminal, with `rich`: the flight's status table redrawn in place (a
`Live` table on stderr, events scrolling above it) and the sweep's progress bar.

Only for terminals: when stderr is a pipe or a file (CI, `2> log`), the callers print the
plain lines they always have, one per event, so logs stay greppable.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, TextIO

from rich.console import Console
from rich.live import Live
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

__all__ = ["StatusRow", "status_table", "LiveStatus", "SweepProgress", "ROLE_STYLES"]

ROLE_STYLES = {"master": "bold red", "master(busy)": "bold red", "relay": "cyan", "spare": "green",
               "busy": "yellow", "missing": "bold magenta", "left": "dim", "idle": "dim", "holder": "dim"}


class StatusRow(Protocol):
    """What one table row shows (control.swarm.UavStatus has these fields)."""

    @property
    def uav(self) -> str: ...
    @property
    def role(self) -> str: ...
    @property
    def link(self) -> str: ...
    @property
    def battery_percent(self) -> float | None: ...
    @property
    def target_node(self) -> int | None: ...
    @property
    def distance_m(self) -> float | None: ...


def status_table(rows: Sequence[StatusRow], title: str = "") -> Table:
    table = Table(title=title or None, title_justify="left", expand=False, header_style="bold")
    for name, justify in (("uav", "left"), ("role", "left"), ("link", "left"), ("battery", "right"),
                          ("target", "right"), ("dist_m", "right")):
        table.add_column(name, justify=justify)  # type: ignore[arg-type]
    for s in rows:
        battery = "-" if s.battery_percent is None else f"{s.battery_percent:.0f}%"
        low = s.battery_percent is not None and s.battery_percent < 30
        table.add_row(s.uav, f"[{ROLE_STYLES.get(s.role, '')}]{s.role}[/]" if s.role in ROLE_STYLES else s.role,
                      s.link if s.link == "ok" else f"[bold red]{s.link}[/]",
                      f"[bold red]{battery}[/]" if low else battery,
                      "-" if s.target_node is None else str(s.target_node),
                      "-" if s.distance_m is None else f"{s.distance_m:.1f}")
    return table


class LiveStatus:
    """A status table that stays at the bottom of the terminal; `note` prints a line above it."""

    def __init__(self, out: TextIO, *, refresh_per_second: float = 4.0, console: Console | None = None):
        self.console = console or Console(file=out, stderr=True)
        self._live = Live(status_table([]), console=self.console, refresh_per_second=refresh_per_second,
                          transient=False, redirect_stdout=False, redirect_stderr=False)
        self.title = "waiting for the first round"

    def __enter__(self) -> LiveStatus:
        self._live.__enter__()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._live.__exit__(*exc)

    def update(self, rows: Sequence[StatusRow], title: str | None = None) -> None:
        if title is not None:
            self.title = title
        self._live.update(status_table(rows, self.title))

    def note(self, line: str) -> None:
        self.console.print(line, highlight=False, markup=False)


class SweepProgress:
    """rich's progress bar for a sweep's runs, on a terminal only (else silent)."""

    def __init__(self, total: int, enabled: bool, out: TextIO):
        self.enabled = enabled and total > 1
        self._progress: Progress | None = None
        if self.enabled:
            self._progress = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), TextColumn("runs"),
                                      TimeElapsedColumn(), TimeRemainingColumn(),
                                      console=Console(file=out, stderr=True), transient=False)
            self._task = self._progress.add_task("runs", total=total)
            self._progress.start()

    def step(self) -> None:
        if self._progress is not None:
            self._progress.advance(self._task)

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None
