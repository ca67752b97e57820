"""TIMESYNC and PING, answered as PX4's MAVLink receiver answers them (sans-IO).

TIMESYNC with tc1 == 0 is a request: PX4 replies tc1 = its own clock in nanoseconds, ts1 copied
from the request (src/modules/mavlink/timesync.cpp), which is what MAVROS / MAVSDK time sync use.
A PING addressed to nobody (target 0/0) is a request: PX4 echoes time_usec and seq back,
targeted at the sender (MavlinkReceiver::handle_message_ping). Responses (tc1 != 0, targeted
PINGs) are not ours to answer.
LOG_REQUEST_LIST is answered as PX4's MavlinkLogHandler answers it with no logs on the SD card
(the stub writes none): one LOG_ENTRY with num_logs 0, which MAVSDK's log_files reads as an empty
list. LOG_REQUEST_DATA for a log that does not exist is ignored, as PX4 ignores it (id >= num_logs).
SERIAL_CONTROL goes to the MAVLink shell (shell.py).
"""

from __future__ import annotations

from ..wire.messages import Received
from ..wire.stream_messages import (
    LogEntry,
    LogRequestList,
    PingIn,
    PingOut,
    SerialControlIn,
    SerialControlOut,
    TimesyncIn,
    TimesyncOut,
)
from .shell import Shell


class TimeServices:
    def __init__(self, sysid: int, shell: Shell | None = None) -> None:
        self.sysid = sysid
        self.shell = shell  # SERIAL_CONTROL's nsh (shell.py)

    def on_message(
        self, received: Received, now_wall_s: float
    ) -> list[TimesyncOut | PingOut | LogEntry | SerialControlOut]:
        msg = received.msg
        if isinstance(msg, SerialControlIn):
            return [] if self.shell is None else list(self.shell.on_input(msg.device, msg.data))
        if isinstance(msg, LogRequestList):
            return [LogEntry(id=0, num_logs=0, last_log_num=0, time_utc=0, size=0)]
        if isinstance(msg, TimesyncIn):
            if msg.tc1 != 0:
                return []
            return [TimesyncOut(int(now_wall_s * 1e9), msg.ts1)]
        if isinstance(msg, PingIn):
            if msg.target_system != 0 or msg.target_component != 0:
                return []
            return [PingOut(msg.time_usec, msg.seq, received.src_system, received.src_component)]
        return []
