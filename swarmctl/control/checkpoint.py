"""Atomic checkpoints of a flight: the planner's whole state, written every round.

Written to a temporary file in the same folder, flushed to disk, then renamed over the old
one: a crash at any instant leaves either the previous checkpoint or the new one, never half
of one. The run log is append-only beside it, so a resumed run continues both.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

__all__ = ["save_checkpoint", "load_checkpoint", "CheckpointError", "CHECKPOINT_VERSION"]

CHECKPOINT_VERSION = 1


class CheckpointError(Exception):
    pass


def save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump({"version": CHECKPOINT_VERSION, **state}, f, separators=(",", ":"))
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def load_checkpoint(path: Path, mission_name: str) -> dict[str, Any]:
    try:
        with open(path, encoding="utf-8") as f:
            state: Any = json.load(f)
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no checkpoint to resume from (run once with --checkpoint {path})") from None
    except (OSError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path}: unreadable checkpoint: {exc}") from None
    if not isinstance(state, dict):
        raise CheckpointError(f"{path}: not a checkpoint (a JSON object written by --checkpoint)")
    if state.get("version") != CHECKPOINT_VERSION:
        raise CheckpointError(f"{path}: checkpoint version {state.get('version')} "
                              f"(this swarmctl reads {CHECKPOINT_VERSION})")
    if state.get("mission") != mission_name:
        raise CheckpointError(f"{path}: checkpoint is of mission {state.get('mission')!r}, not {mission_name!r}")
    return state
