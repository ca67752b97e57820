"""Faults injected into vehicles: what they are, how a schedule is read, and a vehicle's active set.

Times here are simulated ("mission") seconds: a fault scheduled at_s=60 with duration_s=30 at
speed factor 10 starts 6 s of wall time after the fleet started and lasts 3 s of wall time.

Kinds (names as in a mission file's `sitl.faults`):
- link_loss        no traffic for duration_s; `direction` "both" (default), "uplink" (GCS->vehicle
                   lost: the vehicle hears nothing) or "downlink" (vehicle->GCS lost: the GCS hears nothing)
- crash            the vehicle falls silent for good (no duration)
- freeze           the vehicle stops where it is for duration_s (still talks, ACKs, but does not move)
- battery          the battery is set to `percent` (no duration)
- refuse_commands  flight commands are refused for duration_s; `mode` "nack" (COMMAND_ACK DENIED,
                   default) or "no_ack" (silently dropped, so MAVSDK times out)
- gps_loss         no GPS fix for duration_s (no position telemetry; in the air the vehicle lands)
A missing duration_s on a lasting kind means "until cleared".
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any


# Not StrEnum: that would change str() and format() of a member (public API) from "FaultKind.CRASH" to "crash".
class FaultKind(str, Enum):  # noqa: UP042
    LINK_LOSS = "link_loss"
    CRASH = "crash"
    FREEZE = "freeze"
    BATTERY = "battery"
    REFUSE_COMMANDS = "refuse_commands"
    GPS_LOSS = "gps_loss"


LINK_DIRECTIONS = ("both", "uplink", "downlink")
REFUSE_MODES = ("nack", "no_ack")


@dataclass(frozen=True)
class Fault:
    kind: FaultKind
    sysid: int
    at_s: float = 0.0
    duration_s: float | None = None
    percent: float | None = None
    direction: str = "both"
    mode: str = "nack"

    def __post_init__(self) -> None:
        if not math.isfinite(self.at_s) or self.at_s < 0:
            raise ValueError(f"fault at_s must be >= 0, got {self.at_s!r}")
        if self.duration_s is not None and not self.duration_s >= 0:
            raise ValueError(f"fault duration_s must be >= 0, got {self.duration_s!r}")
        if self.kind == FaultKind.BATTERY and (self.percent is None or not 0 <= self.percent <= 100):
            raise ValueError(f"battery fault needs percent in 0..100, got {self.percent!r}")
        if self.direction not in LINK_DIRECTIONS:
            raise ValueError(f"link_loss direction must be one of {LINK_DIRECTIONS}, got {self.direction!r}")
        if self.mode not in REFUSE_MODES:
            raise ValueError(f"refuse_commands mode must be one of {REFUSE_MODES}, got {self.mode!r}")


def parse_fault(raw: Mapping[str, Any], sysid_for_uav: Mapping[Any, int]) -> Fault:
    """A Fault from plain data: {sysid | uav, at_s, kind, duration_s, percent, direction, mode}."""
    known = {"sysid", "uav", "at_s", "kind", "duration_s", "percent", "direction", "mode"}
    unknown = set(raw) - known
    if unknown:
        raise ValueError(f"unknown fault field(s) {sorted(unknown)}; expected {sorted(known)}")
    try:
        kind = FaultKind(raw["kind"])
    except (KeyError, ValueError):
        raise ValueError(f"fault kind must be one of {[k.value for k in FaultKind]}, got {raw.get('kind')!r}") from None
    if "sysid" in raw:
        sysid = int(raw["sysid"])
    elif "uav" in raw:
        if raw["uav"] not in sysid_for_uav:
            fleet = sorted(map(str, sysid_for_uav))
            raise ValueError(f"fault names uav {raw['uav']!r}, which is not in the fleet {fleet}")
        sysid = sysid_for_uav[raw["uav"]]
    else:
        raise ValueError("fault needs a sysid or a uav")
    duration = raw.get("duration_s")
    percent = raw.get("percent")
    return Fault(
        kind=kind,
        sysid=sysid,
        at_s=float(raw.get("at_s", 0.0)),
        duration_s=None if duration is None else float(duration),
        percent=None if percent is None else float(percent),
        direction=str(raw.get("direction", "both")),
        mode=str(raw.get("mode", "nack")),
    )


@dataclass
class ActiveFaults:
    """One vehicle's faults in force. Each lasting fault is an end time in sim seconds."""

    crashed: bool = False
    uplink_lost_until_s: float = -math.inf
    downlink_lost_until_s: float = -math.inf
    freeze_until_s: float = -math.inf
    refuse_until_s: float = -math.inf
    refuse_mode: str = "nack"
    gps_lost_until_s: float = -math.inf
    history: list[tuple[float, Fault]] = field(default_factory=list)

    def start(self, fault: Fault, now_s: float) -> None:
        """Begin a lasting fault (crash and battery are handled by the vehicle)."""
        until_s = math.inf if fault.duration_s is None else now_s + fault.duration_s
        self.history.append((now_s, fault))
        if fault.kind == FaultKind.CRASH:
            self.crashed = True
        elif fault.kind == FaultKind.LINK_LOSS:
            if fault.direction in ("both", "uplink"):
                self.uplink_lost_until_s = until_s
            if fault.direction in ("both", "downlink"):
                self.downlink_lost_until_s = until_s
        elif fault.kind == FaultKind.FREEZE:
            self.freeze_until_s = until_s
        elif fault.kind == FaultKind.REFUSE_COMMANDS:
            self.refuse_until_s = until_s
            self.refuse_mode = fault.mode
        elif fault.kind == FaultKind.GPS_LOSS:
            self.gps_lost_until_s = until_s

    def clear(self, kind: FaultKind) -> None:
        """End a lasting fault early (a crash cannot be cleared)."""
        if kind == FaultKind.LINK_LOSS:
            self.uplink_lost_until_s = self.downlink_lost_until_s = -math.inf
        elif kind == FaultKind.FREEZE:
            self.freeze_until_s = -math.inf
        elif kind == FaultKind.REFUSE_COMMANDS:
            self.refuse_until_s = -math.inf
        elif kind == FaultKind.GPS_LOSS:
            self.gps_lost_until_s = -math.inf

    def uplink_lost(self, now_s: float) -> bool:
        return self.crashed or now_s < self.uplink_lost_until_s

    def downlink_lost(self, now_s: float) -> bool:
        return self.crashed or now_s < self.downlink_lost_until_s

    def frozen(self, now_s: float) -> bool:
        return now_s < self.freeze_until_s

    def refusing(self, now_s: float) -> str | None:
        return self.refuse_mode if now_s < self.refuse_until_s else None

    def gps_lost(self, now_s: float) -> bool:
        return now_s < self.gps_lost_until_s
