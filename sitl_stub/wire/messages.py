"""Typed MAVLink messages, plain data on both sides of the wire codec (`codec.py`).

Only the fields the stub reads or writes are here; `codec.py` fills the rest with zeros.
Angles in radians, positions in degrees / metres, speeds in m/s, unlike the wire's scaled ints.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .mission_messages import MissionIncoming, MissionOutgoing
from .stream_messages import LinkIncoming, StreamOutgoing

Address = tuple[str, int]  # (host, UDP port)

# ----- received -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Heartbeat:
    mav_type: int
    autopilot: int
    base_mode: int
    custom_mode: int
    system_status: int


@dataclass(frozen=True)
class Command:
    """COMMAND_LONG or COMMAND_INT, unified.

    For COMMAND_INT, p5/p6 are x/y converted to degrees (x * 1e-7) and p7 is z; `frame` is set.
    """

    target_system: int
    target_component: int
    command: int
    p1: float
    p2: float
    p3: float
    p4: float
    p5: float
    p6: float
    p7: float
    confirmation: int = 0
    frame: int | None = None

    @property
    def params(self) -> tuple[float, ...]:
        return (self.p1, self.p2, self.p3, self.p4, self.p5, self.p6, self.p7)


@dataclass(frozen=True)
class ParamRequestRead:
    target_system: int
    target_component: int
    param_id: str
    param_index: int


@dataclass(frozen=True)
class ParamRequestList:
    target_system: int
    target_component: int


@dataclass(frozen=True)
class ParamSet:
    target_system: int
    target_component: int
    param_id: str
    param_value: float
    param_type: int


@dataclass(frozen=True)
class FtpIn:
    """FILE_TRANSFER_PROTOCOL from a client: its 251-byte payload as bytes (ftp.py reads it)."""

    target_network: int
    target_system: int
    target_component: int
    payload: bytes


Incoming = (
    Heartbeat | Command | ParamRequestRead | ParamRequestList | ParamSet | MissionIncoming | LinkIncoming | FtpIn
)


@dataclass(frozen=True)
class Received:
    """A decoded message with who sent it."""

    src_system: int
    src_component: int
    msg: Incoming


# ----- sent ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class HeartbeatOut:
    custom_mode: int
    base_mode: int
    system_status: int


@dataclass(frozen=True)
class CommandAck:
    command: int
    result: int
    target_system: int
    target_component: int


@dataclass(frozen=True)
class ParamValue:
    param_id: str
    wire_value: float
    param_type: int
    param_count: int
    param_index: int


@dataclass(frozen=True)
class ParamError:
    """PARAM_ERROR (345) to the client that asked: by name (param_index -1) or by index ("" name)."""

    target_system: int
    target_component: int
    param_id: str
    param_index: int
    error: int  # MAV_PARAM_ERROR


@dataclass(frozen=True)
class StatusText:
    severity: int
    text: str


@dataclass(frozen=True)
class GlobalPositionInt:
    time_boot_ms: int
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    relative_alt_m: float
    vn_m_s: float
    ve_m_s: float
    vd_m_s: float
    heading_deg: float | None


@dataclass(frozen=True)
class Attitude:
    time_boot_ms: int
    roll_rad: float
    pitch_rad: float
    yaw_rad: float


@dataclass(frozen=True)
class ExtendedSysState:
    landed_state: int


@dataclass(frozen=True)
class SysStatus:
    sensors_present: int
    sensors_enabled: int
    sensors_health: int
    voltage_mv: int
    current_ca: int
    remaining_pct: int


@dataclass(frozen=True)
class BatteryStatus:
    voltage_mv: int
    current_ca: int
    consumed_mah: int
    remaining_pct: int
    charge_state: int


@dataclass(frozen=True)
class GpsRawInt:
    time_usec: int
    fix_type: int
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    satellites: int
    eph_m: float
    epv_m: float
    ground_speed_m_s: float


@dataclass(frozen=True)
class HomePosition:
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float


@dataclass(frozen=True)
class AutopilotVersion:
    capabilities: int
    flight_sw_version: int
    uid: int
    middleware_sw_version: int = 0
    os_sw_version: int = 0
    board_version: int = 0
    flight_custom_version: bytes = bytes(8)
    middleware_custom_version: bytes = bytes(8)
    os_custom_version: bytes = bytes(8)


@dataclass(frozen=True)
class FtpOut:
    """FILE_TRANSFER_PROTOCOL to a client (an ACK, a NAK or a burst packet)."""

    target_network: int
    target_system: int
    target_component: int
    payload: bytes


Outgoing = (
    HeartbeatOut
    | FtpOut
    | CommandAck
    | ParamValue
    | ParamError
    | StatusText
    | GlobalPositionInt
    | Attitude
    | ExtendedSysState
    | SysStatus
    | BatteryStatus
    | GpsRawInt
    | HomePosition
    | AutopilotVersion
    | MissionOutgoing
    | StreamOutgoing
)


@dataclass(frozen=True)
class Send:
    """An outgoing message and where it goes: `reply_to` an address, or every peer when None."""

    msg: Outgoing
    reply_to: Address | None = field(default=None)
