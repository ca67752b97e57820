"""Typed MAVLink mission-protocol messages (MISSION_*), both directions; plain data like messages.py.

Positions stay as the wire carries them in MISSION_ITEM_INT: x/y are int32 (degrees * 1e7 in the
global frames), z is float metres. A legacy float MISSION_ITEM is converted at the codec edge.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


class MissionType(IntEnum):
    """MAV_MISSION_TYPE."""

    MISSION = 0
    FENCE = 1
    RALLY = 2
    ALL = 255


class MissionResult(IntEnum):
    """MAV_MISSION_RESULT."""

    ACCEPTED = 0
    ERROR = 1
    UNSUPPORTED_FRAME = 2
    UNSUPPORTED = 3
    NO_SPACE = 4
    INVALID = 5
    INVALID_PARAM1 = 6
    INVALID_PARAM2 = 7
    INVALID_PARAM3 = 8
    INVALID_PARAM4 = 9
    INVALID_PARAM5_X = 10
    INVALID_PARAM6_Y = 11
    INVALID_PARAM7 = 12
    INVALID_SEQUENCE = 13
    DENIED = 14
    OPERATION_CANCELLED = 15


# MAV_FRAME: the global frames PX4 takes for position items, and MAV_FRAME_MISSION for the rest.
FRAME_GLOBAL = (0, 5)
FRAME_RELATIVE = (3, 6)
FRAME_MISSION = 2
# MAV_CMD of the fence and rally items.
FENCE_RETURN_POINT = 5000
FENCE_POLYGON_INCLUSION = 5001
FENCE_POLYGON_EXCLUSION = 5002
FENCE_CIRCLE_INCLUSION = 5003
FENCE_CIRCLE_EXCLUSION = 5004
RALLY_POINT = 5100


@dataclass(frozen=True)
class MissionItem:
    """One stored item, MISSION_ITEM_INT's fields (seq, mission_type and current come from context)."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    p1: float
    p2: float
    p3: float
    p4: float
    x: int
    y: int
    z: float
    mission_type: int


# ----- received -----------------------------------------------------------------------------


@dataclass(frozen=True)
class MissionCount:
    target_system: int
    target_component: int
    count: int
    mission_type: int
    opaque_id: int = 0


@dataclass(frozen=True)
class MissionRequest:
    """MISSION_REQUEST_INT, or the deprecated float MISSION_REQUEST when `legacy`."""

    target_system: int
    target_component: int
    seq: int
    mission_type: int
    legacy: bool = False


@dataclass(frozen=True)
class MissionItemIn:
    """MISSION_ITEM_INT, or the deprecated MISSION_ITEM (x/y converted to int) when `legacy`."""

    target_system: int
    target_component: int
    item: MissionItem
    legacy: bool = False


@dataclass(frozen=True)
class MissionAckIn:
    target_system: int
    target_component: int
    result: int
    mission_type: int


@dataclass(frozen=True)
class MissionRequestList:
    target_system: int
    target_component: int
    mission_type: int


@dataclass(frozen=True)
class MissionClearAll:
    target_system: int
    target_component: int
    mission_type: int


@dataclass(frozen=True)
class MissionSetCurrent:
    target_system: int
    target_component: int
    seq: int


# ----- sent ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class MissionCountOut:
    target_system: int
    target_component: int
    count: int
    mission_type: int
    opaque_id: int


@dataclass(frozen=True)
class MissionRequestOut:
    target_system: int
    target_component: int
    seq: int
    mission_type: int
    legacy: bool = False


@dataclass(frozen=True)
class MissionItemOut:
    target_system: int
    target_component: int
    item: MissionItem
    legacy: bool = False


@dataclass(frozen=True)
class MissionAckOut:
    target_system: int
    target_component: int
    result: int
    mission_type: int
    opaque_id: int = 0


@dataclass(frozen=True)
class MissionCurrent:
    """MISSION_CURRENT with the MAVLink 2 extensions (total items, MISSION_STATE, in-mission-mode)."""

    seq: int
    total: int
    mission_state: int
    mission_mode: int
    mission_id: int = 0
    fence_id: int = 0
    rally_points_id: int = 0


@dataclass(frozen=True)
class MissionItemReached:
    seq: int


MissionIncoming = (
    MissionCount | MissionRequest | MissionItemIn | MissionAckIn | MissionRequestList | MissionClearAll
    | MissionSetCurrent
)
MissionOutgoing = (
    MissionCountOut | MissionRequestOut | MissionItemOut | MissionAckOut | MissionCurrent | MissionItemReached
)
