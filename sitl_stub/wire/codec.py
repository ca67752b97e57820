"""MAVLink 2 codec: datagram bytes <-> typed messages. The only module that imports pymavlink.

Every datagram is framed on its own: we find frames by their magic byte and length, and hand each
complete frame to pymavlink's `decode` (which checks the CRC). Nothing is carried from one
datagram to the next, so a truncated or garbage datagram cannot swallow the next valid one.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from .codec_extra import EXTRA_CAPABILITIES, EXTRA_DECODERS, EXTRA_ENCODERS, EXTRA_MSG_IDS
from .messages import (
    Attitude,
    AutopilotVersion,
    BatteryStatus,
    Command,
    CommandAck,
    ExtendedSysState,
    GlobalPositionInt,
    GpsRawInt,
    Heartbeat,
    HeartbeatOut,
    HomePosition,
    Incoming,
    Outgoing,
    ParamError,
    ParamRequestList,
    ParamRequestRead,
    ParamSet,
    ParamValue,
    Received,
    StatusText,
    SysStatus,
)
from .modes import MAV_AUTOPILOT_PX4, MAV_TYPE_QUADROTOR
from .signing import SIGNING_LINK_ID, UNSIGNED_ALLOWED_MSG_IDS, check_key, signing_ticks

_MAGIC_V2 = 0xFD
_MAGIC_V1 = 0xFE
_HEADER_V2 = 10
_HEADER_V1 = 6
_CRC_LEN = 2
_SIGNATURE_LEN = 13

# Message ids the vehicle can stream (SET_MESSAGE_INTERVAL / REQUEST_MESSAGE accept these).
MSG_ID: dict[type, int] = {
    HeartbeatOut: mavlink.MAVLINK_MSG_ID_HEARTBEAT,
    SysStatus: mavlink.MAVLINK_MSG_ID_SYS_STATUS,
    GpsRawInt: mavlink.MAVLINK_MSG_ID_GPS_RAW_INT,
    Attitude: mavlink.MAVLINK_MSG_ID_ATTITUDE,
    GlobalPositionInt: mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    BatteryStatus: mavlink.MAVLINK_MSG_ID_BATTERY_STATUS,
    HomePosition: mavlink.MAVLINK_MSG_ID_HOME_POSITION,
    ExtendedSysState: mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
    AutopilotVersion: mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
    **EXTRA_MSG_IDS,
}


def frame_length(datagram: bytes, index: int) -> int:
    """Length of the frame that would start at `index`, or 0 if none fits in the datagram."""
    size = len(datagram)
    magic = datagram[index]
    if magic == _MAGIC_V2 and index + _HEADER_V2 <= size:
        payload_len = datagram[index + 1]
        signed = datagram[index + 2] & mavlink.MAVLINK_IFLAG_SIGNED
        total = _HEADER_V2 + payload_len + _CRC_LEN + (_SIGNATURE_LEN if signed else 0)
    elif magic == _MAGIC_V1 and index + _HEADER_V1 <= size:
        total = _HEADER_V1 + datagram[index + 1] + _CRC_LEN
    else:
        return 0
    return total if index + total <= size else 0


def _text(raw: Any) -> str:
    if isinstance(raw, bytes):
        return raw.split(b"\x00", 1)[0].decode("ascii", errors="replace")
    return str(raw)


def _finite_or_nan(value: Any) -> float:
    value = float(value)
    return value if math.isfinite(value) else math.nan


def _heartbeat(m: Any) -> Heartbeat:
    return Heartbeat(m.type, m.autopilot, m.base_mode, m.custom_mode, m.system_status)


def _command_long(m: Any) -> Command:
    f = _finite_or_nan
    return Command(
        m.target_system, m.target_component, m.command,
        f(m.param1), f(m.param2), f(m.param3), f(m.param4), f(m.param5), f(m.param6), f(m.param7),
        confirmation=m.confirmation,
    )  # fmt: skip


def _command_int(m: Any) -> Command:
    f = _finite_or_nan
    return Command(
        m.target_system, m.target_component, m.command,
        f(m.param1), f(m.param2), f(m.param3), f(m.param4), m.x * 1e-7, m.y * 1e-7, f(m.z),
        frame=m.frame,
    )  # fmt: skip


def _param_request_read(m: Any) -> ParamRequestRead:
    return ParamRequestRead(m.target_system, m.target_component, _text(m.param_id), m.param_index)


def _param_request_list(m: Any) -> ParamRequestList:
    return ParamRequestList(m.target_system, m.target_component)


def _param_set(m: Any) -> ParamSet:
    return ParamSet(m.target_system, m.target_component, _text(m.param_id), float(m.param_value), m.param_type)


# Dispatch by message name: everything not listed here is dropped at the edge.
DECODERS: dict[str, Callable[[Any], Incoming]] = {
    "HEARTBEAT": _heartbeat,
    "COMMAND_LONG": _command_long,
    "COMMAND_INT": _command_int,
    "PARAM_REQUEST_READ": _param_request_read,
    "PARAM_REQUEST_LIST": _param_request_list,
    "PARAM_SET": _param_set,
    **EXTRA_DECODERS,
}


def _allow_unsigned(mav: Any, msg_id: int) -> bool:
    return msg_id in UNSIGNED_ALLOWED_MSG_IDS


class Codec:
    """One vehicle's MAVLink identity (sysid, compid 1, sequence number) and its codec, with
    MAVLink 2 signing (`signing.py`) when it has a key: pymavlink's own MAVLink.signing."""

    def __init__(self, sysid: int, compid: int = 1, signing_key: bytes | None = None, unix_s: float = 0.0) -> None:
        self._mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.set_signing_key(signing_key, unix_s)

    @property
    def signing(self) -> bool:
        return self._mav.signing.secret_key is not None

    def set_signing_key(self, key: bytes | None, unix_s: float, initial_timestamp: int = 0) -> None:
        """Turn signing on with `key` (32 bytes) or off (None / all zeros)."""
        sig = self._mav.signing
        key = check_key(key)
        sig.secret_key = key
        sig.sign_outgoing = key is not None
        sig.link_id = SIGNING_LINK_ID
        sig.allow_unsigned_callback = _allow_unsigned if key is not None else None
        sig.timestamp = max(sig.timestamp, initial_timestamp, signing_ticks(unix_s))

    def advance_signing_clock(self, unix_s: float) -> None:
        """Keep the outgoing signing timestamp at least at the current time."""
        sig = self._mav.signing
        if sig.secret_key is not None:
            sig.timestamp = max(sig.timestamp, signing_ticks(unix_s))

    def decode_datagram(self, datagram: bytes) -> list[Received]:
        """Every valid message in one datagram. A frame that fails its CRC is skipped one byte at
        a time, so a frame hidden behind junk (or behind a fake magic byte) is still found."""
        received: list[Received] = []
        index = 0
        while index < len(datagram):
            total = frame_length(datagram, index)
            if total == 0:
                index += 1
                continue
            message = self._decode_frame(datagram[index : index + total])
            if message is None:
                index += 1
                continue
            index += total
            if not isinstance(message, bool):
                received.append(message)
        return received

    def _decode_frame(self, frame: bytes) -> Received | bool | None:
        """The message, True for a valid frame we ignore, None for an invalid frame."""
        sig = self._mav.signing
        # pymavlink records a stream's timestamp before it checks the signature: keep a wrongly
        # signed frame from moving it (else one forged frame with a far-future timestamp would make
        # the real sender's frames look replayed). The MAVLink C library checks the signature first.
        streams = dict(sig.stream_timestamps) if sig.secret_key is not None else None
        try:
            raw = self._mav.decode(bytearray(frame))
        except Exception:  # noqa: BLE001 - pymavlink raises several types on hostile input
            if streams is not None:
                sig.stream_timestamps = streams
            return None
        if isinstance(raw, mavlink.MAVLink_unknown):
            # pymavlink cannot check the CRC of an id it does not know, so this "frame" may be
            # junk that starts with a magic byte; treating it as valid would swallow the real
            # frame behind it. Resync instead.
            return None
        decoder = DECODERS.get(raw.get_type())
        if decoder is None:
            return True
        try:
            return Received(raw.get_srcSystem(), raw.get_srcComponent(), decoder(raw))
        except Exception:  # noqa: BLE001 - e.g. a field that does not convert
            return True

    def encode(self, msg: Outgoing) -> bytes:
        raw = _ENCODERS[type(msg)](self._mav, msg)
        data: bytes = raw.pack(self._mav)
        self._mav.seq = (self._mav.seq + 1) % 256
        return data


# ----- encoders -----------------------------------------------------------------------------

_INT32_MAX = 2**31 - 1


def _int(value: float, low: int, high: int, default: int = 0) -> int:
    if not math.isfinite(value):
        return default
    return max(low, min(high, int(round(value))))


def _e7(deg: float) -> int:
    return _int(deg * 1e7, -_INT32_MAX, _INT32_MAX)


def _mm(m: float) -> int:
    return _int(m * 1000.0, -_INT32_MAX, _INT32_MAX)


def _cm_s16(v: float) -> int:
    return _int(v * 100.0, -32767, 32767)


def _enc_heartbeat(mav: Any, m: HeartbeatOut) -> Any:
    return mav.heartbeat_encode(MAV_TYPE_QUADROTOR, MAV_AUTOPILOT_PX4, m.base_mode, m.custom_mode, m.system_status, 3)


def _enc_ack(mav: Any, m: CommandAck) -> Any:
    return mav.command_ack_encode(m.command, m.result, 0, 0, m.target_system, m.target_component)


def _enc_param_value(mav: Any, m: ParamValue) -> Any:
    return mav.param_value_encode(m.param_id.encode("ascii"), m.wire_value, m.param_type, m.param_count, m.param_index)


def _enc_param_error(mav: Any, m: ParamError) -> Any:
    return mav.param_error_encode(m.target_system, m.target_component, m.param_id.encode("ascii"), m.param_index,
                                  m.error)


def _enc_statustext(mav: Any, m: StatusText) -> Any:
    return mav.statustext_encode(m.severity, m.text.encode("ascii", errors="replace")[:50])


def _enc_gpi(mav: Any, m: GlobalPositionInt) -> Any:
    hdg = 65535 if m.heading_deg is None else _int((m.heading_deg % 360.0) * 100.0, 0, 35999)
    return mav.global_position_int_encode(
        m.time_boot_ms & 0xFFFFFFFF,
        _e7(m.lat_deg),
        _e7(m.lon_deg),
        _mm(m.alt_amsl_m),
        _mm(m.relative_alt_m),
        _cm_s16(m.vn_m_s),
        _cm_s16(m.ve_m_s),
        _cm_s16(m.vd_m_s),
        hdg,
    )


def _enc_attitude(mav: Any, m: Attitude) -> Any:
    return mav.attitude_encode(m.time_boot_ms & 0xFFFFFFFF, m.roll_rad, m.pitch_rad, m.yaw_rad, 0.0, 0.0, 0.0)


def _enc_ext_sys_state(mav: Any, m: ExtendedSysState) -> Any:
    return mav.extended_sys_state_encode(0, m.landed_state)


def _enc_sys_status(mav: Any, m: SysStatus) -> Any:
    return mav.sys_status_encode(
        m.sensors_present, m.sensors_enabled, m.sensors_health, 100, m.voltage_mv, m.current_ca, m.remaining_pct,
        0, 0, 0, 0, 0, 0,
    )


def _enc_battery(mav: Any, m: BatteryStatus) -> Any:
    cells = [m.voltage_mv] + [65535] * 9
    return mav.battery_status_encode(
        0, 1, 3, 32767, cells, m.current_ca, m.consumed_mah, -1, m.remaining_pct, 0, m.charge_state
    )


def _enc_gps(mav: Any, m: GpsRawInt) -> Any:
    return mav.gps_raw_int_encode(
        m.time_usec,
        m.fix_type,
        _e7(m.lat_deg),
        _e7(m.lon_deg),
        _mm(m.alt_amsl_m),
        _int(m.eph_m * 100.0, 0, 65535, 65535),
        _int(m.epv_m * 100.0, 0, 65535, 65535),
        _int(m.ground_speed_m_s * 100.0, 0, 65534),
        65535,
        m.satellites,
    )


def _enc_home(mav: Any, m: HomePosition) -> Any:
    return mav.home_position_encode(
        _e7(m.lat_deg), _e7(m.lon_deg), _mm(m.alt_amsl_m), 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0
    )


def _enc_autopilot_version(mav: Any, m: AutopilotVersion) -> Any:
    return mav.autopilot_version_encode(
        m.capabilities, m.flight_sw_version, m.middleware_sw_version, m.os_sw_version, m.board_version,
        list(m.flight_custom_version), list(m.middleware_custom_version), list(m.os_custom_version), 0, 0, m.uid,
    )


_ENCODERS: dict[type, Callable[[Any, Any], Any]] = {
    HeartbeatOut: _enc_heartbeat,
    CommandAck: _enc_ack,
    ParamValue: _enc_param_value,
    ParamError: _enc_param_error,
    StatusText: _enc_statustext,
    GlobalPositionInt: _enc_gpi,
    Attitude: _enc_attitude,
    ExtendedSysState: _enc_ext_sys_state,
    SysStatus: _enc_sys_status,
    BatteryStatus: _enc_battery,
    GpsRawInt: _enc_gps,
    HomePosition: _enc_home,
    AutopilotVersion: _enc_autopilot_version,
    **EXTRA_ENCODERS,
}

# PX4's send_autopilot_capabilities() (mavlink_main.cpp) sets exactly these: no
# PARAM_ENCODE_BYTEWISE (PX4 encodes parameters bytewise without saying so), and bit 1024,
# SET_ACTUATOR_TARGET in PX4's MAVLink headers, RESERVED3 in today's common.xml (pymavlink's name),
# although PX4 main no longer handles SET_ACTUATOR_CONTROL_TARGET (nor does the stub).
CAPABILITIES = (
    mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | mavlink.MAV_PROTOCOL_CAPABILITY_RESERVED3
    | EXTRA_CAPABILITIES
)
