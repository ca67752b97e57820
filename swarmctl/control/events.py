"""What a running swarm tells its embedder: frozen dataclasses, named as nouns.

`Swarm.events()` yields these in order. Each subscriber has its own bounded queue; a
subscriber that falls more than `EVENT_QUEUE_SIZE` events behind loses the oldest ones (and is
told how many through `EventsDropped`) rather than stalling the flight.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = [
    "SwarmEvent", "RoundPlanned", "RoundCompleted", "UavStateChanged", "MasterChanged",
    "TargetFound", "CoverageReached", "MissionEnded", "EventsDropped", "GoalUnreachable", "WaitingForUav",
    "RecordsLost", "RequestApplied",
    "EVENT_QUEUE_SIZE",
]

EVENT_QUEUE_SIZE = 1000


@dataclass(frozen=True)
class SwarmEvent:
    t_s: float  # mission seconds since the run started


@dataclass(frozen=True)
class RoundPlanned(SwarmEvent):
    round: int
    master: str | None
    chain: tuple[int, ...]
    assignment: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class RoundCompleted(SwarmEvent):
    round: int
    visits: tuple[int, ...]
    arrived: tuple[str, ...]
    interrupted: bool


@dataclass(frozen=True)
class UavStateChanged(SwarmEvent):
    uav: str
    old: str
    new: str
    reason: str


@dataclass(frozen=True)
class MasterChanged(SwarmEvent):
    old: str | None
    new: str
    reason: str


@dataclass(frozen=True)
class TargetFound(SwarmEvent):
    node: int
    uav: str | None


@dataclass(frozen=True)
class CoverageReached(SwarmEvent):
    round: int


@dataclass(frozen=True)
class MissionEnded(SwarmEvent):
    reason: str  # covered, round_limit, time_limit, unreachable, no_uav, aborted
    rounds: int


@dataclass(frozen=True)
class EventsDropped(SwarmEvent):
    count: int


@dataclass(frozen=True)
class GoalUnreachable(SwarmEvent):
    """Too few UAVs are left to reach these coverage targets (more hops out than UAVs)."""

    nodes: tuple[int, ...]
    pool: int


@dataclass(frozen=True)
class WaitingForUav(SwarmEvent):
    """Nobody can fly: the run waits for the UAV that will be ready first (None: nobody is on
    a known way back, and the run ends after NO_UAV_GIVE_UP_S of that)."""

    uav: str | None
    ready_in_s: float | None


@dataclass(frozen=True)
class RecordsLost(SwarmEvent):
    """The run log or the checkpoint can no longer be written."""

    what: str  # log or checkpoint
    reason: str


@dataclass(frozen=True)
class RequestApplied(SwarmEvent):
    """The round loop applied an operator's call at its safe point (requests are queued, so a
    caller learns here when, not at the call): a target, busy / free / release / add, pause or
    resume."""

    kind: str  # target, busy, free, release, add, pause, resume
    uav: str | None = None
    node: int | None = None
