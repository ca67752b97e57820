"""The link commands: SET_MESSAGE_INTERVAL, REQUEST_MESSAGE, REQUEST_AUTOPILOT_CAPABILITIES, and
the messages sent after an ACK (split from the Vehicle, autopilot.py).

REQUEST_MESSAGE answers every message the vehicle can build (telemetry.BUILDERS; DENIED, as PX4,
when it has nothing to build it from yet: HOME_POSITION before the first GPS fix) and
AVAILABLE_MODES (435) as PX4's streams/AVAILABLE_MODES.hpp does: param2 0 sends one message per
mode, param2 N (1-based) only the N-th; each carries number_modes, mode_index, PX4's custom mode,
the MAV_STANDARD_MODE of `mode_util::getStandardModeFromNavState` for a multicopter and, for the
others, PX4's `nav_state_names` name; the modes the stub refuses (MANUAL) are
NOT_USER_SELECTABLE. A mode index past the list is answered with nothing, after ACCEPTED.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from ..vehicle.extra_commands import DO_SET_HOME
from ..wire.codec import MSG_ID
from ..wire.messages import Address, Command, HomePosition, Send
from ..wire.modes import Cmd, FlightMode, MavResult
from ..wire.stream_messages import AvailableMode
from .snapshot import Snapshot
from .telemetry import BUILDERS, StreamSchedule

AVAILABLE_MODES_ID = 435
_NOT_USER_SELECTABLE = 2  # MAV_MODE_PROPERTY_NOT_USER_SELECTABLE
# (mode, MAV_STANDARD_MODE, PX4 name) in PX4's nav_state order.
_MODES: tuple[tuple[FlightMode, int, str], ...] = (
    (FlightMode.MANUAL, 0, "Manual"),
    (FlightMode.ALTCTL, 4, ""),  # ALTITUDE_HOLD
    (FlightMode.POSCTL, 1, ""),  # POSITION_HOLD
    (FlightMode.MISSION, 6, ""),
    (FlightMode.HOLD, 0, "Hold"),
    (FlightMode.RTL, 5, ""),  # SAFE_RECOVERY
    (FlightMode.OFFBOARD, 0, "Offboard"),
    (FlightMode.TAKEOFF, 8, ""),
    (FlightMode.LAND, 7, ""),
    (FlightMode.FOLLOW_TARGET, 0, "Follow Target"),
    (FlightMode.ORBIT, 2, ""),
)
_REFUSED = (FlightMode.MANUAL,)


def available_modes(index: int) -> list[AvailableMode]:
    picked = range(len(_MODES)) if index == 0 else [index - 1] if 1 <= index <= len(_MODES) else []
    return [AvailableMode(len(_MODES), i + 1, _MODES[i][1], _MODES[i][0].custom_mode,
                          _NOT_USER_SELECTABLE if _MODES[i][0] in _REFUSED else 0, _MODES[i][2]) for i in picked]


def link_command(streams: StreamSchedule, cmd: Command, now_wall_s: float,
                 snapshot: Callable[[], Snapshot] | None = None) -> MavResult:
    """`snapshot`: the vehicle's state now, for a REQUEST_MESSAGE of a message it may have
    nothing to build from (HOME_POSITION before the first fix): PX4 answers DENIED when its
    stream sent nothing (mavlink_receiver.cpp handle_request_message_command)."""
    if not math.isfinite(cmd.p1) or cmd.p1 < 0:
        return MavResult.DENIED
    msg_id = int(cmd.p1)
    if cmd.command == Cmd.SET_MESSAGE_INTERVAL:
        ok = streams.set_interval(msg_id, cmd.p2, now_wall_s)
        return MavResult.ACCEPTED if ok else MavResult.UNSUPPORTED
    if cmd.command == Cmd.REQUEST_AUTOPILOT_CAPABILITIES:
        return MavResult.ACCEPTED
    if msg_id in BUILDERS and snapshot is not None and cmd.command == Cmd.REQUEST_MESSAGE \
            and BUILDERS[msg_id](snapshot()) is None:
        return MavResult.DENIED
    return MavResult.ACCEPTED if msg_id in BUILDERS or msg_id == AVAILABLE_MODES_ID else MavResult.UNSUPPORTED


def followups(cmd: Command, sender: Address, snapshot: Callable[[], Snapshot]) -> list[Send]:
    """The message(s) a REQUEST_MESSAGE asked for, sent after its ACK (`snapshot`: the vehicle's
    state now, taken only when a message is built from it)."""
    if cmd.command == Cmd.REQUEST_AUTOPILOT_CAPABILITIES:
        msg_id = 148
    elif cmd.command == Cmd.REQUEST_MESSAGE:
        msg_id = int(cmd.p1)
        if msg_id == AVAILABLE_MODES_ID:
            index = round(cmd.p2) if math.isfinite(cmd.p2) else 0
            return [Send(m, sender) for m in available_modes(index)]
    elif cmd.command == DO_SET_HOME:
        msg_id = MSG_ID[HomePosition]  # PX4 publishes the new home at once
    else:
        return []
    built = BUILDERS[msg_id](snapshot())
    return [] if built is None else [Send(built, sender)]
