"""What the vehicle streams unasked, how often (wall-clock), and how each message is built.

Rates are in wall time: a ground station sees the same message rates at any speed factor,
like PX4 SITL's MAVLink module, which is paced by the host clock.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable

from ..wire.codec import CAPABILITIES, MSG_ID
from ..wire.messages import (
    Attitude,
    AutopilotVersion,
    BatteryStatus,
    ExtendedSysState,
    GlobalPositionInt,
    GpsRawInt,
    HeartbeatOut,
    HomePosition,
    Outgoing,
    SysStatus,
)
from ..wire.mission_messages import MissionCurrent
from ..wire.modes import (
    MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    MAV_MODE_FLAG_SAFETY_ARMED,
    MAV_STATE_ACTIVE,
    MAV_STATE_STANDBY,
)
from ..wire.stream_messages import (
    Altitude,
    AttitudeQuaternion,
    ComponentInformation,
    ComponentMetadata,
    GpsGlobalOrigin,
    HighresImu,
    LocalPositionNed,
    Odometry,
    ProtocolVersion,
    SystemTime,
)
from . import component_metadata, px4_version
from .snapshot import Snapshot
from .telemetry_local import (
    altitude,
    attitude_quaternion,
    gps_global_origin,
    highres_imu,
    local_ned,
    mission_current,
    odometry,
    system_time,
)

# MAV_SYS_STATUS_SENSOR bits: gyro, accel, mag, baro, GPS, motors, AHRS, battery, pre-arm checks.
SENSOR_GPS = 0x20
SENSOR_PREARM_CHECK = 0x10000000
SENSORS_PRESENT = 0x1 | 0x2 | 0x4 | 0x8 | SENSOR_GPS | 0x8000 | 0x200000 | 0x2000000 | SENSOR_PREARM_CHECK

# The "fleet" profile, Hz of wall time: not PX4's; trimmed for big fleets (about a third of the
# onboard profile's CPU), chosen with VehicleSpec(stream_profile="fleet") / --stream-profile fleet.
DEFAULT_RATES_HZ: dict[int, float] = {
    MSG_ID[HeartbeatOut]: 1.0,
    MSG_ID[GlobalPositionInt]: 10.0,
    MSG_ID[Attitude]: 10.0,
    MSG_ID[ExtendedSysState]: 1.0,
    MSG_ID[SysStatus]: 1.0,
    MSG_ID[BatteryStatus]: 1.0,
    MSG_ID[GpsRawInt]: 2.0,
    MSG_ID[HomePosition]: 0.5,
    # PX4 sends these too; the stub keeps them at 1 Hz so big fleets stay cheap (SET_MESSAGE_INTERVAL
    # raises them, up to MAX_RATE_HZ). GPS_GLOBAL_ORIGIN is sent on request only.
    MSG_ID[LocalPositionNed]: 1.0,
    MSG_ID[AttitudeQuaternion]: 1.0,
    MSG_ID[Altitude]: 1.0,
    MSG_ID[HighresImu]: 1.0,
    MSG_ID[Odometry]: 1.0,
    MSG_ID[SystemTime]: 1.0,
    MSG_ID[MissionCurrent]: 1.0,
}
# PX4 main's onboard link (daa89a91, mavlink_main.cpp configure_streams_to_default,
# MAVLINK_MODE_ONBOARD: `mavlink start ... -m onboard`, the mode px4-rc.mavlink starts on the link
# to 14540 that MAVSDK uses), for the messages the stub sends: the default. PX4's "unlimited"
# GPS_RAW_INT follows its topic; here it is the tick rate. No message goes out more than once per
# tick (TICK_HZ 25 in fleet.py), so the 30 / 50 / 100 Hz rates are delivered at 25 Hz.
PX4_ONBOARD_RATES_HZ: dict[int, float] = {
    MSG_ID[HeartbeatOut]: 1.0,
    MSG_ID[GlobalPositionInt]: 50.0,
    MSG_ID[Attitude]: 100.0,
    MSG_ID[ExtendedSysState]: 5.0,
    MSG_ID[SysStatus]: 5.0,
    MSG_ID[BatteryStatus]: 0.5,
    MSG_ID[GpsRawInt]: 25.0,
    MSG_ID[HomePosition]: 0.5,
    MSG_ID[LocalPositionNed]: 30.0,
    MSG_ID[AttitudeQuaternion]: 50.0,
    MSG_ID[Altitude]: 10.0,
    MSG_ID[HighresImu]: 50.0,
    MSG_ID[Odometry]: 30.0,
    MSG_ID[SystemTime]: 1.0,
    MSG_ID[GpsGlobalOrigin]: 1.0,
    MSG_ID[MissionCurrent]: 1.0,
}
# PX4 main's normal link (MAVLINK_MODE_NORMAL, the mode px4-rc.mavlink starts on the ground
# station's link to 14550), for the messages the stub sends. PX4 streams no HIGHRES_IMU, ODOMETRY
# or SYSTEM_TIME there; MISSION_CURRENT comes from the mission manager on every link.
PX4_NORMAL_RATES_HZ: dict[int, float] = {
    MSG_ID[HeartbeatOut]: 1.0,
    MSG_ID[GlobalPositionInt]: 5.0,
    MSG_ID[Attitude]: 15.0,
    MSG_ID[ExtendedSysState]: 1.0,
    MSG_ID[SysStatus]: 1.0,
    MSG_ID[BatteryStatus]: 0.5,
    MSG_ID[GpsRawInt]: 5.0,
    MSG_ID[HomePosition]: 0.5,
    MSG_ID[LocalPositionNed]: 1.0,
    MSG_ID[AttitudeQuaternion]: 10.0,
    MSG_ID[Altitude]: 1.0,
    MSG_ID[GpsGlobalOrigin]: 1.0,
    MSG_ID[MissionCurrent]: 1.0,
}
STREAM_PROFILES: dict[str, dict[int, float]] = {
    "onboard": PX4_ONBOARD_RATES_HZ, "normal": PX4_NORMAL_RATES_HZ, "fleet": DEFAULT_RATES_HZ}
DEFAULT_STREAM_PROFILE = "onboard"  # PX4 SITL's link to 14540, where the stub's vehicles send
MAX_RATE_HZ = 50.0


def _heartbeat(s: Snapshot) -> Outgoing:
    base_mode = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | s.mode_flags | (MAV_MODE_FLAG_SAFETY_ARMED if s.armed else 0)
    return HeartbeatOut(s.custom_mode, base_mode, MAV_STATE_ACTIVE if s.armed else MAV_STATE_STANDBY)


def _global_position(s: Snapshot) -> Outgoing | None:
    if not s.gps_ok:
        return None
    return GlobalPositionInt(
        s.time_boot_ms, s.lat_deg, s.lon_deg, s.alt_amsl_m, s.relative_alt_m,
        s.vn_m_s, s.ve_m_s, s.vd_m_s, math.degrees(s.yaw_rad),
    )


def _attitude(s: Snapshot) -> Outgoing:
    return Attitude(s.time_boot_ms, s.roll_rad, s.pitch_rad, s.yaw_rad)


def _ext_sys_state(s: Snapshot) -> Outgoing:
    return ExtendedSysState(s.landed_state)


def _sys_status(s: Snapshot) -> Outgoing:
    health = SENSORS_PRESENT
    if not s.gps_ok:
        health &= ~SENSOR_GPS
    if not s.armable:
        health &= ~SENSOR_PREARM_CHECK
    return SysStatus(
        SENSORS_PRESENT,
        SENSORS_PRESENT,
        health,
        int(s.battery_voltage_v * 1000),
        int(s.battery_current_a * 100),
        int(round(s.battery_remaining * 100)),
    )


def _battery(s: Snapshot) -> Outgoing:
    return BatteryStatus(
        int(s.battery_voltage_v * 1000),
        int(s.battery_current_a * 100),
        int(s.battery_consumed_mah),
        int(round(s.battery_remaining * 100)),
        s.battery_charge_state,
    )


def _gps_raw(s: Snapshot) -> Outgoing:
    if not s.gps_ok:
        return GpsRawInt(s.time_boot_ms * 1000, 0, 0.0, 0.0, 0.0, 0, math.inf, math.inf, 0.0)
    return GpsRawInt(
        s.time_boot_ms * 1000, 3, s.lat_deg, s.lon_deg, s.alt_amsl_m, 12, 0.8, 1.2, math.hypot(s.vn_m_s, s.ve_m_s)
    )


def _home(s: Snapshot) -> Outgoing | None:
    if not s.home_valid:
        return None
    return HomePosition(s.home_lat_deg, s.home_lon_deg, s.home_alt_amsl_m)


def _autopilot_version(s: Snapshot) -> Outgoing:
    # a PX4 SITL build of the release tag px4_version names (the module says where each number comes from)
    return AutopilotVersion(
        CAPABILITIES, px4_version.FLIGHT_SW_VERSION, 0x5354554200000000 | s.sysid,
        middleware_sw_version=px4_version.FLIGHT_SW_VERSION, os_sw_version=px4_version.OS_SW_VERSION,
        board_version=px4_version.BOARD_VERSION, flight_custom_version=px4_version.FLIGHT_CUSTOM_VERSION,
        middleware_custom_version=px4_version.FLIGHT_CUSTOM_VERSION,
    )


BUILDERS: dict[int, Callable[[Snapshot], Outgoing | None]] = {
    MSG_ID[HeartbeatOut]: _heartbeat,
    MSG_ID[GlobalPositionInt]: _global_position,
    MSG_ID[Attitude]: _attitude,
    MSG_ID[ExtendedSysState]: _ext_sys_state,
    MSG_ID[SysStatus]: _sys_status,
    MSG_ID[BatteryStatus]: _battery,
    MSG_ID[GpsRawInt]: _gps_raw,
    MSG_ID[HomePosition]: _home,
    MSG_ID[AutopilotVersion]: _autopilot_version,
    MSG_ID[LocalPositionNed]: local_ned,
    MSG_ID[AttitudeQuaternion]: attitude_quaternion,
    MSG_ID[Altitude]: altitude,
    MSG_ID[HighresImu]: highres_imu,
    MSG_ID[Odometry]: odometry,
    MSG_ID[GpsGlobalOrigin]: gps_global_origin,
    MSG_ID[SystemTime]: system_time,
    MSG_ID[MissionCurrent]: mission_current,
    # PX4 on a MAVLink 2 link (mavlink_main.cpp send_protocol_version): version 200, min 100, max
    # 200; its spec hash is zero, its library hash the c_library's git hash (the stub: zero).
    MSG_ID[ProtocolVersion]: lambda s: ProtocolVersion(200, 100, 200),
    # PX4's streams/COMPONENT_METADATA.hpp / COMPONENT_INFORMATION.hpp (component_metadata.py)
    MSG_ID[ComponentMetadata]: lambda s: ComponentMetadata(
        s.time_boot_ms, component_metadata.GENERAL_CRC, component_metadata.GENERAL_URI),
    MSG_ID[ComponentInformation]: lambda s: ComponentInformation(
        s.time_boot_ms, component_metadata.GENERAL_CRC, component_metadata.GENERAL_URI),
}


_ON_REQUEST_ONLY = (
    MSG_ID[AutopilotVersion], MSG_ID[ProtocolVersion], MSG_ID[ComponentMetadata], MSG_ID[ComponentInformation]
)


class StreamSchedule:
    """Per-message intervals and due times, in wall seconds."""

    def __init__(self, now_wall_s: float, phase_s: float = 0.0, rates_hz: dict[int, float] | None = None) -> None:
        self._defaults_hz = DEFAULT_RATES_HZ if rates_hz is None else rates_hz
        self._interval_s: dict[int, float | None] = {m: 1.0 / hz for m, hz in self._defaults_hz.items()}
        self._due_s: dict[int, float] = {
            m: now_wall_s + (phase_s % iv if iv else 0.0) for m, iv in self._interval_s.items() if iv
        }

    def set_interval(self, msg_id: int, interval_us: float, now_wall_s: float) -> bool:
        """SET_MESSAGE_INTERVAL semantics: -1 off, 0 default, >0 microseconds. False if unknown."""
        if msg_id not in BUILDERS or msg_id in _ON_REQUEST_ONLY or not math.isfinite(interval_us):
            return False
        if interval_us < 0:
            self._interval_s[msg_id] = None
            self._due_s.pop(msg_id, None)
            return True
        if interval_us == 0:
            hz = self._defaults_hz.get(msg_id)
            interval_s = 1.0 / hz if hz else None
        else:
            interval_s = max(interval_us * 1e-6, 1.0 / MAX_RATE_HZ)
        self._interval_s[msg_id] = interval_s
        if interval_s is None:
            self._due_s.pop(msg_id, None)
        else:
            self._due_s[msg_id] = min(self._due_s.get(msg_id, now_wall_s), now_wall_s + interval_s)
        return True

    def interval_s(self, msg_id: int) -> float | None:
        return self._interval_s.get(msg_id)

    def due(self, now_wall_s: float) -> list[int]:
        """Message ids due now; their next due time moves on by one interval (no bursts after a stall)."""
        ready: list[int] = []
        for msg_id, due_s in self._due_s.items():
            if now_wall_s >= due_s:
                ready.append(msg_id)
                interval_s = self._interval_s[msg_id] or 1.0
                next_s = due_s + interval_s
                self._due_s[msg_id] = next_s if next_s > now_wall_s else now_wall_s + interval_s
        return ready


class GpsNoise:
    """Seeded first-order Gauss-Markov error (metres east, north, up), as GNSS error wanders."""

    def __init__(self, sigma_m: float, seed: int, correlation_s: float = 10.0) -> None:
        self.sigma_m = sigma_m
        self._rng = random.Random(seed)
        self._tau_s = correlation_s
        self.offset_m = (0.0, 0.0, 0.0)
        if sigma_m > 0:
            gauss = self._rng.gauss
            self.offset_m = (gauss(0, sigma_m), gauss(0, sigma_m), gauss(0, 1.5 * sigma_m))

    def advance(self, dt_s: float) -> tuple[float, float, float]:
        if self.sigma_m <= 0 or dt_s <= 0:
            return self.offset_m
        decay = math.exp(-dt_s / self._tau_s)
        spread = math.sqrt(1.0 - decay * decay)
        (ox, oy, oz), gauss = self.offset_m, self._rng.gauss
        sx, sy, sz = self.sigma_m, self.sigma_m, 1.5 * self.sigma_m
        # x, y, z in this order: the draws must come off the seeded generator as before
        self.offset_m = (ox * decay + sx * spread * gauss(0, 1), oy * decay + sy * spread * gauss(0, 1),
                         oz * decay + sz * spread * gauss(0, 1))
        return self.offset_m
