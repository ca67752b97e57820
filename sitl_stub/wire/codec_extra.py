"""Codec entries for the mission protocol, local-frame streams, time services and offboard
setpoints. Split from `codec.py` to keep modules small; like it, the only other pymavlink user."""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from .messages import FtpIn, FtpOut
from .mission_messages import (
    MissionAckIn,
    MissionAckOut,
    MissionClearAll,
    MissionCount,
    MissionCountOut,
    MissionCurrent,
    MissionItem,
    MissionItemIn,
    MissionItemOut,
    MissionItemReached,
    MissionRequest,
    MissionRequestList,
    MissionRequestOut,
    MissionSetCurrent,
)
from .stream_messages import (
    Altitude,
    AttitudeQuaternion,
    AvailableMode,
    ComponentInformation,
    ComponentMetadata,
    FollowTargetIn,
    GpsGlobalOrigin,
    HighresImu,
    LocalPositionNed,
    LogEntry,
    LogRequestList,
    ManualControlIn,
    Odometry,
    PingIn,
    PingOut,
    ProtocolVersion,
    RadioStatus,
    SerialControlIn,
    SerialControlOut,
    SetAttitudeTarget,
    SetPositionTargetLocalNed,
    SetupSigning,
    SystemTime,
    TimesyncIn,
    TimesyncOut,
)


class _PackedMessage(mavlink.MAVLink_message):  # type: ignore[misc]
    """A message pymavlink's common dialect lacks (PROTOCOL_VERSION, AVAILABLE_MODES), framed from its id, CRC
    extra and little-endian payload by pymavlink's own framing (sequence, signing, v2 trimming)."""

    def __init__(self, msg_id: int, name: str, crc_extra: int, payload: bytes) -> None:
        super().__init__(msg_id, name)
        self._crc_extra = crc_extra
        self._payload_bytes = payload

    def pack(self, mav: Any, force_mavlink1: bool = False) -> bytes:
        data: bytes = self._pack(mav, self._crc_extra, self._payload_bytes, force_mavlink1=force_mavlink1)
        return data


PROTOCOL_VERSION_ID = 300
_PROTOCOL_VERSION_CRC = 217  # MAVLINK_MSG_ID_PROTOCOL_VERSION_CRC (mavlink/c_library_v2)


def _protocol_version(mav: Any, m: ProtocolVersion) -> Any:
    payload = struct.pack("<HHH8s8s", m.version, m.min_version, m.max_version, bytes(8), bytes(8))
    return _PackedMessage(PROTOCOL_VERSION_ID, "PROTOCOL_VERSION", _PROTOCOL_VERSION_CRC, payload)


# pymavlink 2.4.50 has neither message; their CRC_EXTRA computed from the definitions as mavgen does
# (COMPONENT_METADATA in development.xml: 182; COMPONENT_INFORMATION in common.xml: 0)
COMPONENT_METADATA_ID, _COMPONENT_METADATA_CRC = 397, 182
COMPONENT_INFORMATION_ID, _COMPONENT_INFORMATION_CRC = 395, 0


def _uri(text: str) -> bytes:
    return text.encode()[:99]  # char[100], NUL-terminated as PX4's strncpy(..., size - 1) leaves it


def _component_metadata(mav: Any, m: ComponentMetadata) -> Any:
    payload = struct.pack("<II100s", m.time_boot_ms & 0xFFFFFFFF, m.file_crc, _uri(m.uri))
    return _PackedMessage(COMPONENT_METADATA_ID, "COMPONENT_METADATA", _COMPONENT_METADATA_CRC, payload)


def _component_information(mav: Any, m: ComponentInformation) -> Any:
    payload = struct.pack("<III100s100s", m.time_boot_ms & 0xFFFFFFFF, m.general_metadata_file_crc, 0,
                          _uri(m.general_metadata_uri), b"")
    return _PackedMessage(COMPONENT_INFORMATION_ID, "COMPONENT_INFORMATION", _COMPONENT_INFORMATION_CRC, payload)


_AVAILABLE_MODES_CRC = 134  # common.xml AVAILABLE_MODES, as pymavlink's 'all' dialect has it


def _available_mode(mav: Any, m: AvailableMode) -> Any:
    payload = struct.pack("<IIBBB35s", m.custom_mode, m.properties, m.number_modes, m.mode_index, m.standard_mode,
                          m.mode_name.encode("ascii")[:35])
    return _PackedMessage(435, "AVAILABLE_MODES", _AVAILABLE_MODES_CRC, payload)


# Frames whose x / y are latitude / longitude (MISSION_ITEM carries them as float degrees).
_GLOBAL_FRAMES = (0, 3, 5, 6, 10, 11)


def _f(value: Any) -> float:
    value = float(value)
    return value if math.isfinite(value) else math.nan


def _mission_type(m: Any) -> int:
    return int(getattr(m, "mission_type", 0))


def _item_int(m: Any) -> MissionItemIn:
    item = MissionItem(m.seq, m.frame, m.command, m.current, m.autocontinue, _f(m.param1), _f(m.param2),
                       _f(m.param3), _f(m.param4), int(m.x), int(m.y), _f(m.z), _mission_type(m))
    return MissionItemIn(m.target_system, m.target_component, item)


def _item_float(m: Any) -> MissionItemIn:
    scale = 1e7 if m.frame in _GLOBAL_FRAMES else 1.0
    x, y = _f(m.x), _f(m.y)
    xi = int(round(x * scale)) if math.isfinite(x) else 0
    yi = int(round(y * scale)) if math.isfinite(y) else 0
    item = MissionItem(m.seq, m.frame, m.command, m.current, m.autocontinue, _f(m.param1), _f(m.param2),
                       _f(m.param3), _f(m.param4), xi, yi, _f(m.z), _mission_type(m))
    return MissionItemIn(m.target_system, m.target_component, item, legacy=True)


def _set_position_target(m: Any) -> SetPositionTargetLocalNed:
    return SetPositionTargetLocalNed(
        m.time_boot_ms, m.target_system, m.target_component, m.coordinate_frame, m.type_mask,
        _f(m.x), _f(m.y), _f(m.z), _f(m.vx), _f(m.vy), _f(m.vz), _f(m.yaw), _f(m.yaw_rate),
    )  # fmt: skip


EXTRA_DECODERS: dict[str, Callable[[Any], Any]] = {
    "MISSION_COUNT": lambda m: MissionCount(m.target_system, m.target_component, m.count, _mission_type(m)),
    "MISSION_REQUEST_INT": lambda m: MissionRequest(m.target_system, m.target_component, m.seq, _mission_type(m)),
    "MISSION_REQUEST": lambda m: MissionRequest(m.target_system, m.target_component, m.seq, _mission_type(m), True),
    "MISSION_ITEM_INT": _item_int,
    "MISSION_ITEM": _item_float,
    "MISSION_ACK": lambda m: MissionAckIn(m.target_system, m.target_component, m.type, _mission_type(m)),
    "MISSION_REQUEST_LIST": lambda m: MissionRequestList(m.target_system, m.target_component, _mission_type(m)),
    "MISSION_CLEAR_ALL": lambda m: MissionClearAll(m.target_system, m.target_component, _mission_type(m)),
    "MISSION_SET_CURRENT": lambda m: MissionSetCurrent(m.target_system, m.target_component, m.seq),
    "TIMESYNC": lambda m: TimesyncIn(int(m.tc1), int(m.ts1)),
    "PING": lambda m: PingIn(int(m.time_usec), int(m.seq), m.target_system, m.target_component),
    "SET_POSITION_TARGET_LOCAL_NED": _set_position_target,
    "SETUP_SIGNING": lambda m: SetupSigning(m.target_system, m.target_component, bytes(m.secret_key),
                                            int(m.initial_timestamp)),
    "LOG_REQUEST_LIST": lambda m: LogRequestList(m.target_system, m.target_component, int(m.start), int(m.end)),
    "SET_ATTITUDE_TARGET": lambda m: SetAttitudeTarget(
        m.target_system, m.target_component, m.type_mask, tuple(_f(v) for v in m.q),  # type: ignore[arg-type]
        (_f(m.body_roll_rate), _f(m.body_pitch_rate), _f(m.body_yaw_rate)), _f(m.thrust)),
    "FOLLOW_TARGET": lambda m: FollowTargetIn(m.lat * 1e-7, m.lon * 1e-7, _f(m.alt), _f(m.vel[0]), _f(m.vel[1])),
    "SERIAL_CONTROL": lambda m: SerialControlIn(m.device, m.flags, bytes(m.data[: max(0, min(70, m.count))])),
    "MANUAL_CONTROL": lambda m: ManualControlIn(m.target, int(m.x), int(m.y), int(m.z), int(m.r)),
    "FILE_TRANSFER_PROTOCOL": lambda m: FtpIn(m.target_network, m.target_system, m.target_component,
                                              bytes(m.payload)),
}


def _enc_item(mav: Any, m: MissionItemOut) -> Any:
    it = m.item
    if m.legacy:
        scale = 1e-7 if it.frame in _GLOBAL_FRAMES else 1.0
        return mav.mission_item_encode(m.target_system, m.target_component, it.seq, it.frame, it.command,
                                       it.current, it.autocontinue, it.p1, it.p2, it.p3, it.p4,
                                       it.x * scale, it.y * scale, it.z, it.mission_type)
    return mav.mission_item_int_encode(m.target_system, m.target_component, it.seq, it.frame, it.command,
                                       it.current, it.autocontinue, it.p1, it.p2, it.p3, it.p4,
                                       it.x, it.y, it.z, it.mission_type)


def _enc_request(mav: Any, m: MissionRequestOut) -> Any:
    encode = mav.mission_request_encode if m.legacy else mav.mission_request_int_encode
    return encode(m.target_system, m.target_component, m.seq, m.mission_type)


def _u32(value: int) -> int:
    return value & 0xFFFFFFFF


def _quat_encode(mav: Any, m: AttitudeQuaternion) -> Any:
    return mav.attitude_quaternion_encode(_u32(m.time_boot_ms), *m.q, 0.0, 0.0, 0.0)


def _odometry_encode(mav: Any, m: Odometry) -> Any:
    nan21 = [math.nan] * 21
    # frame_id MAV_FRAME_LOCAL_NED (1), child_frame_id MAV_FRAME_BODY_FRD (12), estimator EKF (2? no: 0 naive)
    return mav.odometry_encode(m.time_usec, 1, 12, *m.pos_m, list(m.q), *m.vel_m_s, 0.0, 0.0, 0.0, nan21, nan21,
                               0, mavlink.MAV_ESTIMATOR_TYPE_NAIVE)


def _e7(deg: float) -> int:
    return int(round(deg * 1e7))


EXTRA_ENCODERS: dict[type, Callable[[Any, Any], Any]] = {
    MissionCountOut: lambda mav, m: mav.mission_count_encode(
        m.target_system, m.target_component, m.count, m.mission_type),
    MissionRequestOut: _enc_request,
    MissionItemOut: _enc_item,
    MissionAckOut: lambda mav, m: mav.mission_ack_encode(m.target_system, m.target_component, m.result, m.mission_type),
    MissionCurrent: lambda mav, m: mav.mission_current_encode(m.seq, m.total, m.mission_state, m.mission_mode),
    MissionItemReached: lambda mav, m: mav.mission_item_reached_encode(m.seq),
    LocalPositionNed: lambda mav, m: mav.local_position_ned_encode(
        _u32(m.time_boot_ms), m.x_m, m.y_m, m.z_m, m.vx_m_s, m.vy_m_s, m.vz_m_s),
    AttitudeQuaternion: _quat_encode,
    Altitude: lambda mav, m: mav.altitude_encode(
        m.time_usec, m.amsl_m, m.amsl_m, m.local_m, m.relative_m, math.nan, math.nan),
    HighresImu: lambda mav, m: mav.highres_imu_encode(
        m.time_usec, *m.acc_m_s2, *m.gyro_rad_s, 0.21, 0.0, 0.43, m.abs_pressure_hpa, 0.0, m.pressure_alt_m, 25.0,
        0x1FFF),
    Odometry: _odometry_encode,
    GpsGlobalOrigin: lambda mav, m: mav.gps_global_origin_encode(
        _e7(m.lat_deg), _e7(m.lon_deg), int(round(m.alt_amsl_m * 1000)), m.time_usec),
    TimesyncOut: lambda mav, m: mav.timesync_encode(m.tc1, m.ts1),
    SystemTime: lambda mav, m: mav.system_time_encode(m.time_unix_usec, _u32(m.time_boot_ms)),
    ProtocolVersion: _protocol_version,
    ComponentMetadata: _component_metadata,
    ComponentInformation: _component_information,
    AvailableMode: _available_mode,
    SerialControlOut: lambda mav, m: mav.serial_control_encode(
        m.device, m.flags, 0, 0, len(m.data), list(m.data) + [0] * (70 - len(m.data))),
    LogEntry: lambda mav, m: mav.log_entry_encode(m.id, m.num_logs, m.last_log_num, m.time_utc, m.size),
    PingOut: lambda mav, m: mav.ping_encode(m.time_usec, m.seq, m.target_system, m.target_component),
    RadioStatus: lambda mav, m: mav.radio_status_encode(
        m.rssi, m.remrssi, m.txbuf_percent, m.noise, m.remnoise, m.rxerrors, m.fixed),
    FtpOut: lambda mav, m: mav.file_transfer_protocol_encode(
        m.target_network, m.target_system, m.target_component, list(m.payload)),
}

EXTRA_MSG_IDS: dict[type, int] = {
    LocalPositionNed: mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    AttitudeQuaternion: mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
    Altitude: mavlink.MAVLINK_MSG_ID_ALTITUDE,
    HighresImu: mavlink.MAVLINK_MSG_ID_HIGHRES_IMU,
    Odometry: mavlink.MAVLINK_MSG_ID_ODOMETRY,
    GpsGlobalOrigin: mavlink.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN,
    SystemTime: mavlink.MAVLINK_MSG_ID_SYSTEM_TIME,
    MissionCurrent: mavlink.MAVLINK_MSG_ID_MISSION_CURRENT,
    ProtocolVersion: PROTOCOL_VERSION_ID,
    ComponentMetadata: COMPONENT_METADATA_ID,
    ComponentInformation: COMPONENT_INFORMATION_ID,
}

EXTRA_CAPABILITIES = (
    mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET  # offboard.decode_attitude, as PX4 claims it
    | mavlink.MAV_PROTOCOL_CAPABILITY_FTP  # PX4 sets it on links started with FTP (-x), as SITL's are
)
