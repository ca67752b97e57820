"""The per-UAV runtime table: what the controller knows about each UAV beyond its planner role.

Theory of operation
-------------------
The planner's role (`core.roles.UavState`: active, busy, missing, left) says where a UAV stands
in the pool. Next to it, each row here holds the controller's own flags, and every change goes
through one of the transitions below; a transition whose precondition does not hold raises
`IllegalTransition` instead of being ignored (a silent no-op hid real bugs before).

    flag           set by                                  cleared by
    requested      post(kind)      needs: none in flight   applied(kind)  needs: kind in flight
    released       release()       needs: not released     add()          needs: released
    task_until_s   start_task(t)   needs: no task          end_task()     needs: a task
    rejoin_after_s cool_down(t)    any time (the later t wins)

`requested` is a supervisor's request on its way to the round loop: while it is in flight the
supervisor posts nothing else for that UAV. `released` keeps an operator-released UAV out of the
pool until `add()`. `task_until_s` is a target task's end on the mission clock. `rejoin_after_s`
keeps a UAV that refused commands or stopped moving out for a while, so it cannot flap in and
out of the pool every round.

The round loop writes the table (it applies every request in order); the one exception is
`post`, which the supervisor that posts a request calls at the moment it posts (both run in the
event loop's one thread, with no await in between, so nothing races).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace
from typing import Any

__all__ = ["UavRow", "UavTable", "IllegalTransition"]


class IllegalTransition(ValueError):
    pass


@dataclass(frozen=True)
class UavRow:
    uav: str
    sysid: int
    layer: int  # 0-based altitude layer (mission order)
    layer_alt_m: float  # flight height above the launch ground
    requested: str | None = None
    released: bool = False
    task_until_s: float | None = None
    rejoin_after_s: float = 0.0
    last_reason: str = ""


class UavTable:
    def __init__(self, rows: list[UavRow]):
        self._rows = {r.uav: r for r in rows}

    def __getitem__(self, uav: str) -> UavRow:
        return self._rows[uav]

    def __contains__(self, uav: object) -> bool:
        return uav in self._rows

    def __iter__(self) -> Iterator[str]:
        return iter(self._rows)

    def rows(self) -> list[UavRow]:
        return list(self._rows.values())

    def _set(self, row: UavRow, **changes: Any) -> UavRow:
        new = replace(row, **changes)
        self._rows[row.uav] = new
        return new

    def _fail(self, uav: str, what: str) -> IllegalTransition:
        return IllegalTransition(f"{uav}: {what}")

    # --- transitions ---------------------------------------------------------------------------
    def post(self, uav: str, kind: str) -> None:
        row = self[uav]
        if row.requested is not None:
            raise self._fail(uav, f"cannot post {kind!r}: {row.requested!r} is still in flight")
        self._set(row, requested=kind)

    def applied(self, uav: str, kind: str) -> None:
        row = self[uav]
        if row.requested != kind:
            raise self._fail(uav, f"{kind!r} applied but {row.requested!r} was in flight")
        self._set(row, requested=None)

    def release(self, uav: str) -> None:
        row = self[uav]
        if row.released:
            raise self._fail(uav, "already released")
        self._set(row, released=True)

    def add(self, uav: str) -> None:
        row = self[uav]
        if not row.released:
            raise self._fail(uav, "not released")
        self._set(row, released=False)

    def start_task(self, uav: str, until_s: float) -> None:
        row = self[uav]
        if row.task_until_s is not None:
            raise self._fail(uav, f"a task already runs until {row.task_until_s:.1f} s")
        self._set(row, task_until_s=float(until_s))

    def end_task(self, uav: str) -> None:
        row = self[uav]
        if row.task_until_s is None:
            raise self._fail(uav, "no task to end")
        self._set(row, task_until_s=None)

    def cool_down(self, uav: str, until_s: float, reason: str) -> None:
        row = self[uav]
        self._set(row, rejoin_after_s=max(row.rejoin_after_s, float(until_s)), last_reason=reason)

    def note_reason(self, uav: str, reason: str) -> None:
        self._set(self[uav], last_reason=reason)

    # --- questions -----------------------------------------------------------------------------
    def tasks_due(self, now_s: float) -> list[str]:
        return [r.uav for r in self._rows.values() if r.task_until_s is not None and now_s >= r.task_until_s]

    def snapshot(self) -> dict[str, object]:
        """The checkpoint's part of the table (same keys as checkpoints have always had)."""
        return {"tasks": {r.uav: r.task_until_s for r in self._rows.values() if r.task_until_s is not None},
                "released": [r.uav for r in self._rows.values() if r.released]}
