"""Requests to the round loop, and what applying one does.

Supervisors (a UAV is lost, low, back), the operator (busy, free, release, add, a target) and
task timers post `Request`s; the round loop applies them in order at safe points, so the planner
and the runtime table have exactly one writer. `apply_request` is that application, as a pure
function: it changes the planner and the table and returns what the shell must then do (report
a state change, send a UAV home, log a note).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from ...core.roles import UavState
from ...core.rounds import RoundPlanner
from ...core.vocab import REQUEST_KINDS, RequestKind
from .table import UavTable
from .verdicts import LINK_REASONS

__all__ = ["Request", "TargetRequest", "StateChanged", "SendHome", "Note", "Effect", "apply_request", "timer_requests",
           "REJOIN_COOLDOWN_S", "REQUEST_KINDS"]

# a UAV taken out for refusing commands or not moving is not trusted again at once: without a
# pause it would rejoin, fail the same way and flap in and out of the pool every round
REJOIN_COOLDOWN_S = 30.0  # mission seconds
Origin = Literal["supervisor", "operator", "timer", "controller"]


@dataclass(frozen=True)
class Request:
    uav: str
    kind: RequestKind
    reason: str
    origin: Origin = "operator"

    def __post_init__(self) -> None:
        if self.kind not in REQUEST_KINDS:
            raise ValueError(f"unknown request kind {self.kind!r} (one of {sorted(REQUEST_KINDS)})")


@dataclass(frozen=True)
class TargetRequest:
    """The operator's choice of the master's next node."""

    node: int


@dataclass(frozen=True)
class StateChanged:
    uav: str
    old: str
    new: str
    reason: str


@dataclass(frozen=True)
class SendHome:
    uav: str


@dataclass(frozen=True)
class Note:
    """A log event line (`kind` plus fields) with no state change behind it."""

    kind: str
    fields: dict[str, Any] = field(default_factory=dict)


Effect = StateChanged | SendHome | Note


def take_out(planner: RoundPlanner, table: UavTable, uav: str, reason: str, now_s: float) -> list[Effect]:
    """The UAV goes missing (lost, refused, stuck). A task ends with BUSY, however it ends; a
    UAV that misbehaved (rather than went quiet) is not brought back for a while."""
    old = planner.states[uav].value
    if not planner.apply_event(uav, "missing", reason=reason):
        return []
    table.note_reason(uav, reason)
    if table[uav].task_until_s is not None:
        table.end_task(uav)
    if reason not in LINK_REASONS:
        table.cool_down(uav, now_s + REJOIN_COOLDOWN_S, reason)
    return [StateChanged(uav, old, UavState.MISSING.value, reason)]


def apply_request(planner: RoundPlanner, table: UavTable, req: Request | TargetRequest, now_s: float) -> list[Effect]:
    if isinstance(req, TargetRequest):
        planner.set_master_target(req.node)
        return [Note("operator_target_set", {"node": req.node})]
    uav = req.uav
    if req.origin == "supervisor":
        table.applied(uav, req.kind)
    if req.kind == "release":
        if table[uav].released:
            return [Note("release_ignored", {"uav": uav, "reason": "already released"})]
        table.release(uav)
        return [Note("released", {"uav": uav}), *_role_event(planner, table, uav, "leave", req.reason)]
    if req.kind == "add":
        if not table[uav].released:
            return [Note("add_ignored", {"uav": uav, "reason": "not released"})]
        table.add(uav)
        return [Note("added", {"uav": uav})]
    if req.kind == "missing":
        return take_out(planner, table, uav, req.reason, now_s)
    if req.kind == "rejoin" and table[uav].released:
        return [Note("rejoin_refused", {"uav": uav, "reason": "released by the operator"})]
    return _role_event(planner, table, uav, req.kind, req.reason)


def _role_event(planner: RoundPlanner, table: UavTable, uav: str, kind: str, reason: str) -> list[Effect]:
    old = planner.states[uav]
    if not planner.apply_event(uav, kind, reason=reason):
        if kind == "free" and table[uav].task_until_s is not None:
            table.end_task(uav)
        return []
    new = planner.states[uav]
    effects: list[Effect] = []
    if old is UavState.BUSY and table[uav].task_until_s is not None:
        table.end_task(uav)
    effects.append(StateChanged(uav, old.value, new.value, reason))
    if kind == "leave":
        effects.append(SendHome(uav))
    return effects


def timer_requests(table: UavTable, now_s: float) -> list[Request]:
    """Target tasks whose time is up: their UAVs are freed."""
    return [Request(u, "free", "target task done", "timer") for u in table.tasks_due(now_s)]
