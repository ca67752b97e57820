"""The run log: JSON Lines, append-only, one object per line, flushed as it is written.

Line types (docs/run-log.md documents every field):
  header   once, first: the settings and the whole map (nodes and edges with c_comm)
  round    one per round: master, chain, assignment, visits counted, costs, events
  sample   (flight only) a UAV's position at a moment
  event    (flight only) something that happened between rounds
  summary  once, last: the outcome and the final counts

Anyone can check a run from the log alone: every chain hop must be an edge of the header's
map, every visit a node of it, and the summary's counts the sum of the rounds' visits.
The records themselves are built in records.py.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["RunLog", "read_log"]


def _plain(value: Any) -> Any:
    # any Mapping, not only dicts: a planner event (core.plan_events) is written as its record
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    return value


class RunLog:
    """Append JSON objects to a file, one per line; `append=True` continues a resumed run."""

    def __init__(self, path: str | Path, *, append: bool = False, fsync: bool = False):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "a" if append else "w", encoding="utf-8")
        self._fsync = fsync

    def write(self, record: dict[str, Any]) -> None:
        self._file.write(json.dumps(_plain(record), separators=(",", ":")) + "\n")
        self._file.flush()
        if self._fsync:
            os.fsync(self._file.fileno())

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()

    def __enter__(self) -> RunLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_log(path: str | Path) -> Iterator[dict[str, Any]]:
    """Yield each record. A torn last line (a crash mid-write) is skipped; a corrupt line
    anywhere else is an error (ValueError naming the line), since the log must be complete."""
    with open(path, encoding="utf-8") as f:
        lines = [(i, line.strip()) for i, line in enumerate(f, start=1) if line.strip()]
    for pos, (lineno, line) in enumerate(lines):
        try:
            yield json.loads(line)
        except json.JSONDecodeError:
            if pos == len(lines) - 1:
                return
            raise ValueError(f"{path}:{lineno}: corrupt log line (not JSON)") from None
