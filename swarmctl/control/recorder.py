"""Everything the flight writes down: the JSONL run log and the checkpoint.

The log's summary is its last line: once written, nothing else is (samples and events racing
the end of a run are dropped), so anyone reading the log knows where it ends.

Writing must never take flight supervision down: a write that fails (a full disk, a removed
USB stick, a value JSON cannot hold) marks that record stream lost, says so once on stderr, and
tells the swarm (`on_loss`), which goes on flying or brings everyone home as the mission says
(`flight.on_record_loss`); the run's summary and exit status report the loss.
"""

from __future__ import annotations

import json
import logging
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import ExitCode, SwarmctlError
from ..runlog import RunLog
from .checkpoint import save_checkpoint

__all__ = ["Recorder", "OutputPathError", "output_path_problem", "has_header"]

_log = logging.getLogger(__name__)


def has_header(path: Path | None) -> bool:
    """Whether `path` is a run log we can continue: it starts with a header line."""
    if path is None:
        return False
    try:
        with open(path, encoding="utf-8") as f:
            first = f.readline()
        return isinstance(rec := json.loads(first), dict) and rec.get("type") == "header"
    except (OSError, ValueError):
        return False


class OutputPathError(SwarmctlError):
    """An output file that could not be written: found before anything connects (exit 2)."""

    exit_code = ExitCode.INPUT


def output_path_problem(path: Path, what: str) -> str | None:
    """Why `path` cannot be written as a file (created with its folders if need be), or None."""
    p = Path(path)
    if p.is_dir():
        example = p / ("run.jsonl" if what == "--log" else "run.ckpt")
        return f"{what} {p}: is a folder (give a file path, e.g. {example})"
    if p.exists() and not os.access(p, os.W_OK):
        return f"{what} {p}: not writable (check its permissions)"
    ancestor = p.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        return f"{what} {p}: {ancestor} is a file, not a folder (a path in a folder)"
    if not os.access(ancestor, os.W_OK | os.X_OK):
        return f"{what} {p}: cannot create files in {ancestor} (check its permissions)"
    return None


class Recorder:
    def __init__(self, log_path: Path | None, checkpoint_path: Path | None,
                 on_loss: Callable[[str], None] | None = None, tap: Callable[[dict[str, Any]], None] | None = None):
        self.log_path, self.checkpoint_path = log_path, checkpoint_path
        self.tap = tap  # a live copy of every record (run --foxglove); it must never block nor raise
        self._log: RunLog | None = None
        self.summarised = False
        self.lost: dict[str, str] = {}  # "log" / "checkpoint" -> why it stopped
        self.on_loss = on_loss

    def check_paths(self) -> None:
        """Refuse unwritable output paths before anything connects or flies."""
        problems = [msg for path, what in ((self.log_path, "--log"), (self.checkpoint_path, "--checkpoint"))
                    if path is not None and (msg := output_path_problem(path, what)) is not None]
        if problems:
            raise OutputPathError("\n".join(problems))

    def open(self, *, append: bool) -> None:
        if self.log_path is not None:
            self._log = RunLog(self.log_path, append=append)

    @property
    def logging(self) -> bool:
        return self._log is not None and not self.summarised and "log" not in self.lost

    def _lose(self, what: str, exc: BaseException) -> None:
        if what in self.lost:
            return
        self.lost[what] = f"{type(exc).__name__}: {exc}"
        path = self.log_path if what == "log" else self.checkpoint_path
        print(f"swarmctl: the {what} ({path}) can no longer be written: {exc}; the flight goes on without it",
              file=sys.stderr)
        _log.error("%s lost: %s", what, exc)
        if what == "log" and self._log is not None:
            try:
                self._log.close()
            except Exception:  # noqa: BLE001 - already lost; closing is best effort
                pass
        if self.on_loss is not None:
            self.on_loss(what)

    def write(self, record: dict[str, Any]) -> None:
        if self.tap is not None and not self.summarised:
            self.tap(record)
        if not self.logging:
            return
        assert self._log is not None
        try:
            self._log.write(record)
        except Exception as exc:  # noqa: BLE001 - any failure here is a lost log, never a crash
            self._lose("log", exc)

    def event(self, t_s: float, kind: str, **fields: Any) -> None:
        self.write({"type": "event", "t_s": round(t_s, 3), "kind": kind, **fields})

    def summary(self, record: dict[str, Any]) -> None:
        self.write(record)
        self.summarised = True

    def checkpoint(self, state: dict[str, Any]) -> None:
        if self.checkpoint_path is None or "checkpoint" in self.lost:
            return
        try:
            save_checkpoint(self.checkpoint_path, state)
        except Exception as exc:  # noqa: BLE001 - as for the log
            self._lose("checkpoint", exc)

    def close(self) -> None:
        if self._log is not None:
            try:
                self._log.close()
            except Exception as exc:  # noqa: BLE001 - a close that flushes onto a full disk
                self._lose("log", exc)
