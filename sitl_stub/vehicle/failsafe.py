"""PX4's data-link-loss and battery failsafe conditions, as monitors that report transitions.

The monitors only detect and word the STATUSTEXT; the commander decides the reaction
(hold for COM_FAIL_ACT_T, then NAV_DLL_ACT / COM_LOW_BAT_ACT).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum, IntEnum

from ..wire.messages import StatusText
from ..wire.modes import Severity


class Reaction(Enum):
    NONE = "none"
    HOLD = "hold"
    RETURN = "return"
    LAND = "land"
    TERMINATE = "terminate"  # flight termination: motors off, it falls
    DISARM = "disarm"  # lockdown: motors off at once


# NAV_DLL_ACT: 0 disabled, 1 hold, 2 return, 3 land (4-6 are terminate/lockdown: treated as land).
DLL_REACTIONS: dict[int, Reaction] = {0: Reaction.NONE, 1: Reaction.HOLD, 2: Reaction.RETURN, 3: Reaction.LAND}


class BatteryLevel(IntEnum):
    OK = 0
    LOW = 1
    CRITICAL = 2
    EMERGENCY = 3


BATTERY_TEXTS: dict[BatteryLevel, StatusText] = {
    BatteryLevel.LOW: StatusText(Severity.WARNING, "Low battery level! Return advised"),
    BatteryLevel.CRITICAL: StatusText(Severity.CRITICAL, "Critical battery level! Return now"),
    BatteryLevel.EMERGENCY: StatusText(Severity.EMERGENCY, "Emergency battery level! Landing immediately"),
}


def battery_reaction(level: BatteryLevel, com_low_bat_act: int) -> Reaction:
    """COM_LOW_BAT_ACT: 0 warning only, 2 land at critical, 3 return at critical and land at
    emergency (1, an old 'return' value, is read as 3)."""
    if com_low_bat_act == 2 and level >= BatteryLevel.CRITICAL:
        return Reaction.LAND
    if com_low_bat_act in (1, 3):
        if level == BatteryLevel.EMERGENCY:
            return Reaction.LAND
        if level == BatteryLevel.CRITICAL:
            return Reaction.RETURN
    return Reaction.NONE


def battery_level(remaining: float, low: float, critical: float, emergency: float) -> BatteryLevel:
    if remaining <= emergency:
        return BatteryLevel.EMERGENCY
    if remaining <= critical:
        return BatteryLevel.CRITICAL
    if remaining <= low:
        return BatteryLevel.LOW
    return BatteryLevel.OK


LINK_LOST_TEXT = StatusText(Severity.CRITICAL, "Connection to ground station lost")
LINK_REGAINED_TEXT = StatusText(Severity.INFO, "Data link regained")


@dataclass
class DataLinkMonitor:
    """GCS heartbeat watchdog, in wall seconds (a GCS beats at 1 Hz of wall time whatever the
    speed factor). Only a link that was once up can be lost, as in PX4."""

    last_heartbeat_wall_s: float | None = None
    lost: bool = False

    def on_heartbeat(self, wall_s: float) -> StatusText | None:
        self.last_heartbeat_wall_s = wall_s
        if self.lost:
            self.lost = False
            return LINK_REGAINED_TEXT
        return None

    def check(self, wall_s: float, timeout_s: float) -> StatusText | None:
        if self.lost or self.last_heartbeat_wall_s is None:
            return None
        if wall_s - self.last_heartbeat_wall_s > timeout_s:
            self.lost = True
            return LINK_LOST_TEXT
        return None
