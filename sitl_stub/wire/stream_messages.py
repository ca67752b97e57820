"""Typed messages for the local-frame streams, time services and offboard setpoints.

NED here means what MAVLink means: x north, y east, z down, metres, in the vehicle's local frame
(origin at its EKF origin, which for the stub is its spawn point on the ground).
"""

from __future__ import annotations

from dataclasses import dataclass

# ----- received -----------------------------------------------------------------------------


@dataclass(frozen=True)
class TimesyncIn:
    tc1: int
    ts1: int


@dataclass(frozen=True)
class PingIn:
    time_usec: int
    seq: int
    target_system: int
    target_component: int


@dataclass(frozen=True)
class SetPositionTargetLocalNed:
    time_boot_ms: int
    target_system: int
    target_component: int
    coordinate_frame: int
    type_mask: int
    x_m: float
    y_m: float
    z_m: float
    vx_m_s: float
    vy_m_s: float
    vz_m_s: float
    yaw_rad: float
    yaw_rate_rad_s: float


@dataclass(frozen=True)
class SetAttitudeTarget:
    """SET_ATTITUDE_TARGET: q (w, x, y, z) body to NED, body rates rad/s, thrust 0..1."""

    target_system: int
    target_component: int
    type_mask: int
    q: tuple[float, float, float, float]
    body_rates_rad_s: tuple[float, float, float]
    thrust: float


@dataclass(frozen=True)
class SetupSigning:
    """SETUP_SIGNING: a 32-byte key (all zero with timestamp 0: signing off) and its initial timestamp."""

    target_system: int
    target_component: int
    secret_key: bytes
    initial_timestamp: int


@dataclass(frozen=True)
class ManualControlIn:
    """MANUAL_CONTROL as sent: axes in [-1000, 1000] (z: [0, 1000]), INT16_MAX = axis invalid."""

    target: int
    x: int
    y: int
    z: int
    r: int


@dataclass(frozen=True)
class LogRequestList:
    target_system: int
    target_component: int
    start: int
    end: int


@dataclass(frozen=True)
class FollowTargetIn:
    """FOLLOW_TARGET (144) from a target beacon: position (degrees, AMSL metres) and NED velocity."""

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    vel_n_m_s: float
    vel_e_m_s: float


@dataclass(frozen=True)
class SerialControlIn:
    device: int
    flags: int
    data: bytes  # the first `count` bytes only


LinkIncoming = (
    TimesyncIn | PingIn | SetPositionTargetLocalNed | SetupSigning | ManualControlIn | LogRequestList | SerialControlIn
    | SetAttitudeTarget | FollowTargetIn
)

# ----- sent ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class LocalPositionNed:
    time_boot_ms: int
    x_m: float
    y_m: float
    z_m: float
    vx_m_s: float
    vy_m_s: float
    vz_m_s: float


@dataclass(frozen=True)
class AttitudeQuaternion:
    time_boot_ms: int
    q: tuple[float, float, float, float]


@dataclass(frozen=True)
class Altitude:
    time_usec: int
    amsl_m: float
    local_m: float
    relative_m: float


@dataclass(frozen=True)
class HighresImu:
    time_usec: int
    acc_m_s2: tuple[float, float, float]
    gyro_rad_s: tuple[float, float, float]
    pressure_alt_m: float
    abs_pressure_hpa: float


@dataclass(frozen=True)
class Odometry:
    time_usec: int
    pos_m: tuple[float, float, float]
    q: tuple[float, float, float, float]
    vel_m_s: tuple[float, float, float]  # body frame (MAV_FRAME_BODY_FRD), as PX4 sends it


@dataclass(frozen=True)
class GpsGlobalOrigin:
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    time_usec: int


@dataclass(frozen=True)
class LogEntry:
    id: int
    num_logs: int
    last_log_num: int
    time_utc: int
    size: int


@dataclass(frozen=True)
class ProtocolVersion:
    """PROTOCOL_VERSION (300): MAVLink versions x 100. The stub has no spec / library hashes: zeros."""

    version: int
    min_version: int
    max_version: int


@dataclass(frozen=True)
class SerialControlOut:
    device: int
    flags: int
    data: bytes  # at most 70 bytes


@dataclass(frozen=True)
class AvailableMode:
    """AVAILABLE_MODES (435): one of the vehicle's modes (requests.py)."""

    number_modes: int
    mode_index: int  # 1-based
    standard_mode: int  # MAV_STANDARD_MODE, 0 non-standard
    custom_mode: int
    properties: int  # MAV_MODE_PROPERTY bits
    mode_name: str  # for non-standard modes


@dataclass(frozen=True)
class TimesyncOut:
    tc1: int
    ts1: int


@dataclass(frozen=True)
class SystemTime:
    time_unix_usec: int
    time_boot_ms: int


@dataclass(frozen=True)
class PingOut:
    time_usec: int
    seq: int
    target_system: int
    target_component: int


@dataclass(frozen=True)
class RadioStatus:
    """RADIO_STATUS as a SiK radio injects it: signal and noise in the radio's own units (0..254)."""

    rssi: int
    remrssi: int
    txbuf_percent: int  # free space in the radio's transmit buffer
    noise: int
    remnoise: int
    rxerrors: int
    fixed: int


@dataclass(frozen=True)
class ComponentMetadata:
    """COMPONENT_METADATA (397): where the general metadata file is, and its CRC32."""

    time_boot_ms: int
    file_crc: int
    uri: str


@dataclass(frozen=True)
class ComponentInformation:
    """COMPONENT_INFORMATION (395, deprecated in common.xml): the same, for older clients."""

    time_boot_ms: int
    general_metadata_file_crc: int
    general_metadata_uri: str


StreamOutgoing = (
    LocalPositionNed | AttitudeQuaternion | Altitude | HighresImu | Odometry | GpsGlobalOrigin | TimesyncOut
    | SystemTime | PingOut | RadioStatus | LogEntry | ProtocolVersion | SerialControlOut | AvailableMode
    | ComponentMetadata | ComponentInformation
)

