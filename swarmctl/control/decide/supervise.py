"""What a UAV's supervisor does, decided from one look at it.

A supervisor looks at its UAV every few hundred milliseconds. In the pool (active or busy) it
reports a bad link (missing) or a low battery (a planned leave). Out of the pool (missing or
left) with a good link, and not released, it brings the UAV back once it is fit: in the air it
first holds, on the ground it waits for charge and health and takes off again; then it asks the
round loop to put it back in the pool. The battery thresholds are `core.energy`'s rule, the one
the simulator applies too.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from ...core.energy import may_rejoin, must_leave
from ...core.roles import UavState
from .observations import Telemetry
from .table import UavRow

__all__ = ["Idle", "Post", "GoHome", "BringBack", "SupervisorAction", "supervise", "HOMING_MODES"]

HOMING_MODES = ("return_to_launch", "land")


@dataclass(frozen=True)
class Idle:
    why: str = ""


@dataclass(frozen=True)
class Post:
    kind: Literal["missing", "leave"]
    reason: str


@dataclass(frozen=True)
class GoHome:
    """A planned leaver (or released UAV) in the air and not returning: (re)send it home (the
    way home may lead round a tall box, one waypoint at a time)."""


@dataclass(frozen=True)
class BringBack:
    """Hold (in the air) or take off (on the ground), then post a rejoin with `reason`."""

    how: Literal["hold", "take_off"]
    reason: str


SupervisorAction = Idle | Post | GoHome | BringBack


def supervise(role: UavState, row: UavRow, tel: Telemetry, verdict: str | None, now_s: float, *,
              leave_percent: float, rejoin_percent: float, standing_down: bool,
              leaves_after_round: bool = False) -> SupervisorAction:
    """`leaves_after_round`: a leaver the round loop sends home itself once the round's move is
    flown (it relays meanwhile, and the move was certified with it holding still)."""
    if row.requested is not None:
        return Idle("a request is in flight")
    battery = tel.battery_percent
    if role in (UavState.ACTIVE, UavState.BUSY):
        if verdict is not None:
            return Post("missing", verdict)
        if must_leave(battery, leave_percent):
            return Post("leave", f"battery {battery:.0f}%")
        return Idle()
    if verdict is not None:
        return Idle("no usable link")
    if role is UavState.LEFT and tel.in_air and tel.flight_mode not in HOMING_MODES and not standing_down:
        return Idle("it leaves once the round's move is flown") if leaves_after_round else GoHome()
    if row.released:
        return Idle("released")
    if standing_down:
        return Idle("the run is ending")
    if now_s < row.rejoin_after_s:
        return Idle("cooling down")
    if tel.in_air:
        if role is UavState.LEFT:
            return Idle("a planned return is landing")  # let it land before it flies again
        if must_leave(battery, leave_percent):
            # back in reach but too low to go on: a planned leave sends it home
            if role is UavState.MISSING:
                return Post("leave", f"battery {battery:.0f}% after being missing")
            return Idle("battery low")
        return BringBack("hold", "link back, checked")
    if not may_rejoin(battery, rejoin_percent):
        return Idle("charging")
    if tel.landed_state not in ("on_ground", "unknown") or not tel.health_ok:
        return Idle("landing or not armable")
    return BringBack("take_off", "took off again")
