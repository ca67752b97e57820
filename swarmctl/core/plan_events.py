"""What the planner reports with a round: one frozen class per kind of event.

`record()` is the event as the run log writes it (inside a round line) and as a checkpoint
keeps a pending one; `PlanEvent.from_record` reads it back. The records are a file format:
their keys, key order and the keys left out are exactly those of the dicts the planner
produced before these classes existed, and must stay so.

Code reads the attributes and tells kinds apart with isinstance; only the log and the
checkpoint see records.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Self

from .roles import EVENT_KINDS

__all__ = [
    "PlanEvent",
    "UavEvent",
    "MasterChange",
    "MasterAssignment",
    "OperatorTarget",
    "UnreachableOperatorTarget",
    "NoChain",
    "EmptyPool",
    "TargetDiscovery",
    "ShortStep",
]


class PlanEvent:
    """Base of the planner's events; subclasses are frozen dataclasses."""

    __slots__ = ()

    def record(self) -> dict[str, Any]:
        """The event as the log and checkpoints write it."""
        raise NotImplementedError

    @classmethod
    def _from_fields(cls, d: Mapping[str, Any]) -> Self:
        raise NotImplementedError

    @classmethod
    def from_record(cls, d: Mapping[str, Any]) -> Self:
        """Rebuild an event from its record; called on the base, the record's kind picks the class.
        ValueError for a kind no class has (or another class's, when called on a subclass)."""
        kind = d.get("kind")
        target: type[PlanEvent] | None = UavEvent if kind in EVENT_KINDS else _BY_KIND.get(str(kind))
        if target is None or not issubclass(target, cls):
            raise ValueError(f"not a {cls.__name__} record: kind {kind!r}")
        return target._from_fields(d)


@dataclass(frozen=True)
class UavEvent(PlanEvent):
    """A UAV event (busy, free, missing, rejoin, leave) put to the state table; `applied` is
    False when the UAV's state does not take it (ignored and reported, not an error)."""

    uav: str
    kind: str
    applied: bool
    reason: str = ""  # left out of the record when empty
    node: int | None = None  # turning busy: the node it holds
    rounds: int | None = None  # turning busy for a number of rounds: how many

    def record(self) -> dict[str, Any]:
        d: dict[str, Any] = {"uav": self.uav, "kind": self.kind, "applied": self.applied}
        if self.reason:
            d["reason"] = self.reason
        if self.node is not None:
            d["node"] = self.node
        if self.rounds is not None:
            d["rounds"] = self.rounds
        return d

    @classmethod
    def _from_fields(cls, d: Mapping[str, Any]) -> Self:
        return cls(d["uav"], d["kind"], d["applied"], d.get("reason", ""), d.get("node"), d.get("rounds"))


@dataclass(frozen=True)
class MasterChange(PlanEvent):
    """The master role moved: the old master went missing or left, a busy UAV heads the
    queue, or the policy handed the role over. `from_uav` is None only after a restore
    from a checkpoint that had no master."""

    kind: ClassVar[str] = "master_changed"
    from_uav: str | None
    to_uav: str
    reason: str

    def record(self) -> dict[str, Any]:
        return {"kind": self.kind, "from": self.from_uav, "to": self.to_uav, "reason": self.reason}

    @classmethod
    def _from_fields(cls, d: Mapping[str, Any]) -> Self:
        return cls(d["from"], d["to"], d["reason"])


@dataclass(frozen=True)
class MasterAssignment(PlanEvent):
    """The operator made `uav` the master."""

    kind: ClassVar[str] = "master_set"
    uav: str

    def record(self) -> dict[str, Any]:
        return {"kind": self.kind, "uav": self.uav}

    @classmethod
    def _from_fields(cls, d: Mapping[str, Any]) -> Self:
        return cls(d["uav"])


@dataclass(frozen=True)
class _NodeEvent(PlanEvent):
    """An event about one node; its record is {"kind", "node"}."""

    kind: ClassVar[str] = ""
    node: int

    def record(self) -> dict[str, Any]:
        return {"kind": self.kind, "node": self.node}

    @classmethod
    def _from_fields(cls, d: Mapping[str, Any]) -> Self:
        return cls(d["node"])


@dataclass(frozen=True)
class OperatorTarget(_NodeEvent):
    """The operator's target is this round's master node."""

    kind: ClassVar[str] = "operator_target"


@dataclass(frozen=True)
class UnreachableOperatorTarget(_NodeEvent):
    """The operator's target lies more hops out than the pool can reach; it is dropped."""

    kind: ClassVar[str] = "operator_target_unreachable"


@dataclass(frozen=True)
class NoChain(_NodeEvent):
    """No chain reaches the master's node; everyone holds where they are this round."""

    kind: ClassVar[str] = "no_chain"


@dataclass(frozen=True)
class EmptyPool(PlanEvent):
    """Nobody can fly this round (every UAV is missing, left or busy elsewhere)."""

    kind: ClassVar[str] = "no_uav_available"

    def record(self) -> dict[str, Any]:
        return {"kind": self.kind}

    @classmethod
    def _from_fields(cls, d: Mapping[str, Any]) -> Self:
        return cls()


@dataclass(frozen=True)
class TargetDiscovery(PlanEvent):
    """A mission target's node was reached for the first time; `uav` got there (None when no
    UAV's report names the node). `task_s` is the target's task time, which a flight times
    on its clock; the log never had it, so the record leaves it out (from_record: 0.0)."""

    kind: ClassVar[str] = "target_found"
    node: int
    uav: str | None
    task_s: float = 0.0

    def record(self) -> dict[str, Any]:
        return {"kind": self.kind, "node": self.node, "uav": self.uav}

    @classmethod
    def _from_fields(cls, d: Mapping[str, Any]) -> Self:
        return cls(d["node"], d["uav"])


@dataclass(frozen=True)
class ShortStep(PlanEvent):
    """The flight could not fly the round the policy planned with every UAV heard, and flew a
    one-node step of the master instead (RoundPlanner.short_steps): from the policy's node
    `planned_node` to `node`."""

    kind: ClassVar[str] = "short_step"
    uav: str
    planned_node: int
    node: int

    def record(self) -> dict[str, Any]:
        return {"kind": self.kind, "uav": self.uav, "planned_node": self.planned_node, "node": self.node}

    @classmethod
    def _from_fields(cls, d: Mapping[str, Any]) -> Self:
        return cls(d["uav"], d["planned_node"], d["node"])


_BY_KIND: dict[str, type[PlanEvent]] = {
    MasterChange.kind: MasterChange,
    MasterAssignment.kind: MasterAssignment,
    OperatorTarget.kind: OperatorTarget,
    UnreachableOperatorTarget.kind: UnreachableOperatorTarget,
    NoChain.kind: NoChain,
    EmptyPool.kind: EmptyPool,
    TargetDiscovery.kind: TargetDiscovery,
    ShortStep.kind: ShortStep,
}
