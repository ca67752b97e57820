"""Everything the flight writes down: the JSONL run log and the checkpoint.

The log's summary is its last line: once written, nothing else is (samples and events racing
the end of a run are dropped), so anyone reading the log knows where it ends.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..runlog import RunLog
from .checkpoint import save_checkpoint

__all__ = ["Recorder"]


class Recorder:
    def __init__(self, log_path: Path | None, checkpoint_path: Path | None):
        self.log_path, self.checkpoint_path = log_path, checkpoint_path
        self._log: RunLog | None = None
        self.summarised = False

    def open(self, *, append: bool) -> None:
        if self.log_path is not None:
            self._log = RunLog(self.log_path, append=append)

    @property
    def logging(self) -> bool:
        return self._log is not None and not self.summarised

    def write(self, record: dict[str, Any]) -> None:
        if self._log is not None and not self.summarised:
            self._log.write(record)

    def event(self, t_s: float, kind: str, **fields: Any) -> None:
        self.write({"type": "event", "t_s": round(t_s, 3), "kind": kind, **fields})

    def summary(self, record: dict[str, Any]) -> None:
        self.write(record)
        self.summarised = True

    def checkpoint(self, state: dict[str, Any]) -> None:
        if self.checkpoint_path is not None:
            save_checkpoint(self.checkpoint_path, state)

    def close(self) -> None:
        if self._log is not None:
            self._log.close()
