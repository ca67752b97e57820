"""PX4 flight modes as they appear on the wire, and MAVLink enum values the stub uses.

PX4 packs its mode into HEARTBEAT.custom_mode as main_mode << 16 | sub_mode << 24.
"""

from __future__ import annotations

from enum import Enum, IntEnum


class FlightMode(Enum):
    """The PX4 modes this stub can be in, valued by (main_mode, sub_mode)."""

    MANUAL = (1, 0)
    ALTCTL = (2, 0)
    POSCTL = (3, 0)
    ORBIT = (3, 1)  # PX4_CUSTOM_SUB_MODE_POSCTL_ORBIT; entered by DO_ORBIT only (orbit.py)
    TAKEOFF = (4, 2)
    HOLD = (4, 3)  # AUTO.LOITER
    MISSION = (4, 4)
    RTL = (4, 5)
    LAND = (4, 6)
    FOLLOW_TARGET = (4, 8)  # AUTO.FOLLOW_TARGET (follow_target.py)
    OFFBOARD = (6, 0)

    @property
    def custom_mode(self) -> int:
        main_mode, sub_mode = self.value
        return main_mode << 16 | sub_mode << 24

    @property
    def base_mode_flags(self) -> int:
        """HEARTBEAT.base_mode bits the mode implies, as PX4's get_mavlink_navigation_mode() sets
        them (src/modules/mavlink/mavlink_messages.cpp): AUTO | GUIDED | STABILIZE for the AUTO
        modes and OFFBOARD, MANUAL_INPUT | STABILIZE | GUIDED for POSCTL, MANUAL_INPUT | STABILIZE
        for ALTCTL and (on a multicopter) MANUAL. CUSTOM_MODE_ENABLED and SAFETY_ARMED come on top."""
        return _BASE_MODE_FLAGS[self]

    @classmethod
    def from_main_sub(cls, main_mode: int, sub_mode: int) -> FlightMode | None:
        for mode in cls:
            if mode.value == (main_mode, sub_mode):
                return mode
        # PX4 treats AUTO with sub mode 0 as AUTO.LOITER too.
        if (main_mode, sub_mode) == (4, 0):
            return cls.HOLD
        return None


MAV_MODE_FLAG_MANUAL_INPUT_ENABLED = 64
MAV_MODE_FLAG_STABILIZE_ENABLED = 16
MAV_MODE_FLAG_GUIDED_ENABLED = 8
MAV_MODE_FLAG_AUTO_ENABLED = 4
_AUTO_FLAGS = MAV_MODE_FLAG_AUTO_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED | MAV_MODE_FLAG_GUIDED_ENABLED
_BASE_MODE_FLAGS: dict[FlightMode, int] = {
    FlightMode.MANUAL: MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED,
    FlightMode.ALTCTL: MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED,
    FlightMode.POSCTL: MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED
    | MAV_MODE_FLAG_GUIDED_ENABLED,
    FlightMode.ORBIT: _AUTO_FLAGS,
    FlightMode.TAKEOFF: _AUTO_FLAGS,
    FlightMode.HOLD: _AUTO_FLAGS,
    FlightMode.MISSION: _AUTO_FLAGS,
    FlightMode.RTL: _AUTO_FLAGS,
    FlightMode.LAND: _AUTO_FLAGS,
    FlightMode.FOLLOW_TARGET: _AUTO_FLAGS,
    FlightMode.OFFBOARD: _AUTO_FLAGS,
}


class LandedState(IntEnum):
    """MAV_LANDED_STATE."""

    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4


class MavResult(IntEnum):
    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4
    IN_PROGRESS = 5
    CANCELLED = 6


class Severity(IntEnum):
    """MAV_SEVERITY."""

    EMERGENCY = 0
    ALERT = 1
    CRITICAL = 2
    ERROR = 3
    WARNING = 4
    NOTICE = 5
    INFO = 6
    DEBUG = 7


class Cmd(IntEnum):
    """The MAV_CMD ids the stub understands."""

    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    DO_SET_MODE = 176
    DO_CHANGE_SPEED = 178
    DO_REPOSITION = 192
    COMPONENT_ARM_DISARM = 400
    SET_MESSAGE_INTERVAL = 511
    REQUEST_MESSAGE = 512
    REQUEST_AUTOPILOT_CAPABILITIES = 520


MAV_TYPE_QUADROTOR = 2
MAV_TYPE_GCS = 6
MAV_AUTOPILOT_PX4 = 12
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_SAFETY_ARMED = 128
MAV_STATE_STANDBY = 3
MAV_STATE_ACTIVE = 4
MAV_STATE_POWEROFF = 7
FORCE_DISARM_MAGIC = 21196
