"""Builders for the local-frame and estimator streams PX4 sends: LOCAL_POSITION_NED, ODOMETRY,
ATTITUDE_QUATERNION, ALTITUDE, HIGHRES_IMU, GPS_GLOBAL_ORIGIN, SYSTEM_TIME and MISSION_CURRENT.

The local NED frame's origin is the vehicle's spawn point on the ground (PX4's EKF origin, which
GPS_GLOBAL_ORIGIN reports): x north, y east, z down. The IMU reads the commanded acceleration
plus gravity, rotated into the body frame, and no rotation rates (the stub has no attitude
dynamics); pressure follows the ISA at the altitude.
"""

from __future__ import annotations

import math

from ..wire.messages import Outgoing
from ..wire.stream_messages import (
    Altitude,
    AttitudeQuaternion,
    GpsGlobalOrigin,
    HighresImu,
    LocalPositionNed,
    Odometry,
    SystemTime,
)
from .snapshot import Snapshot

GRAVITY_M_S2 = 9.80665


def quaternion(roll_rad: float, pitch_rad: float, yaw_rad: float) -> tuple[float, float, float, float]:
    """(w, x, y, z) for a ZYX (yaw, pitch, roll) rotation body -> NED."""
    cr, sr = math.cos(roll_rad / 2), math.sin(roll_rad / 2)
    cp, sp = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    cy, sy = math.cos(yaw_rad / 2), math.sin(yaw_rad / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


def local_ned(s: Snapshot) -> Outgoing:
    return LocalPositionNed(s.time_boot_ms, s.y_m, s.x_m, -s.z_m, s.vn_m_s, s.ve_m_s, s.vd_m_s)


def _body_velocity(s: Snapshot) -> tuple[float, float, float]:
    c, sn = math.cos(s.yaw_rad), math.sin(s.yaw_rad)
    return (c * s.vn_m_s + sn * s.ve_m_s, -sn * s.vn_m_s + c * s.ve_m_s, s.vd_m_s)


def odometry(s: Snapshot) -> Outgoing:
    return Odometry(s.time_boot_ms * 1000, (s.y_m, s.x_m, -s.z_m), quaternion(s.roll_rad, s.pitch_rad, s.yaw_rad),
                    _body_velocity(s))


def attitude_quaternion(s: Snapshot) -> Outgoing:
    return AttitudeQuaternion(s.time_boot_ms, quaternion(s.roll_rad, s.pitch_rad, s.yaw_rad))


def altitude(s: Snapshot) -> Outgoing:
    return Altitude(s.time_boot_ms * 1000, s.alt_amsl_m, s.z_m, s.relative_alt_m)


def _pressure_hpa(alt_amsl_m: float) -> float:
    ratio = max(0.0, 1.0 - 2.25577e-5 * alt_amsl_m)
    return float(1013.25 * ratio**5.25588)


def highres_imu(s: Snapshot) -> Outgoing:
    # Specific force in NED: the commanded horizontal acceleration, and -g vertically (hovering).
    fn, fe, fd = s.an_m_s2, s.ae_m_s2, -GRAVITY_M_S2
    c, sn = math.cos(s.yaw_rad), math.sin(s.yaw_rad)
    fwd, right = c * fn + sn * fe, -sn * fn + c * fe
    if not s.armed and s.landed_state == 1:
        fwd, right = 0.0, 0.0
    return HighresImu(s.time_boot_ms * 1000, (fwd, right, fd), (0.0, 0.0, 0.0), s.alt_amsl_m,
                      _pressure_hpa(s.alt_amsl_m))


def gps_global_origin(s: Snapshot) -> Outgoing:
    return GpsGlobalOrigin(s.origin_lat_deg, s.origin_lon_deg, s.origin_alt_amsl_m, s.time_boot_ms * 1000)


def system_time(s: Snapshot) -> Outgoing:
    return SystemTime(s.time_unix_usec, s.time_boot_ms)


def mission_current(s: Snapshot) -> Outgoing | None:
    return s.mission_current
