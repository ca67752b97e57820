"""UAV states in the swarm and the rules that move them: one table, read top to bottom.

Theory of operation
-------------------
Every mission UAV is in exactly one state:

    ACTIVE   in the pool: the planner may put it anywhere in the chain or on a spare node
    BUSY     doing a secondary task at its node; it holds there and every round counts the node
    MISSING  link lost, stale, or not making progress: out of the pool until it rejoins
    LEFT     planned leave (battery low, operator release): out of the pool until it rejoins

Events move UAVs along TRANSITIONS; an event that a state does not list is ignored and
reported back (`apply` returns False), never an error: the operator and the links race.

Master rule (the chapter defines it for one busy UAV; we define it for several):
  busy UAVs queue in the order they became busy (FIFO). The head of the queue is the master
  and the chain ends at its node. The other busy UAVs hold their nodes outside the relay
  pool; they become master in turn as the head finishes. With nobody busy the master stays
  who it is while ACTIVE, unless the policy hands the role on (the lookahead policy gives it to
  the UAV nearest the node it chose; the role is only logical); a master that goes MISSING or
  LEFT is replaced by the ACTIVE UAV nearest its last node (ties: mission order).
"""

from __future__ import annotations

from enum import Enum

__all__ = ["UavState", "TRANSITIONS", "next_state"]


class UavState(str, Enum):  # noqa: UP042 - str() stays 'UavState.ACTIVE' for API users
    ACTIVE = "active"
    BUSY = "busy"
    MISSING = "missing"
    LEFT = "left"


A, B, M, L = UavState.ACTIVE, UavState.BUSY, UavState.MISSING, UavState.LEFT

# (state, event kind) -> new state
TRANSITIONS: dict[tuple[UavState, str], UavState] = {
    (A, "busy"): B,
    (A, "missing"): M,
    (A, "leave"): L,
    (B, "free"): A,
    (B, "missing"): M,
    (B, "leave"): L,
    (M, "rejoin"): A,
    (M, "leave"): L,  # released, or back in reach with too little battery: sent home
    (L, "rejoin"): A,
}

EVENT_KINDS = frozenset(kind for _, kind in TRANSITIONS)


def next_state(state: UavState, kind: str) -> UavState | None:
    """The state after event `kind`, or None when the event does not apply in `state`."""
    if kind not in EVENT_KINDS:
        raise ValueError(f"unknown event kind {kind!r} (one of {sorted(EVENT_KINDS)})")
    return TRANSITIONS.get((state, kind))
