"""PX4's multicopter position-control limits as a flight mode uses them (the MPC_* parameters)."""

from __future__ import annotations

import math

from ..wire.modes import FlightMode
from .params import ParamStore
from .physics import Limits

__all__ = ["mode_limits"]


def mode_limits(p: ParamStore, mode: FlightMode, cruise_m_s: float) -> Limits:
    """The speeds and accelerations `mode` flies with at the horizontal cruise speed asked."""
    if mode in (FlightMode.OFFBOARD, FlightMode.ORBIT):
        cruise_m_s = p["MPC_XY_VEL_MAX"]  # offboard setpoints go to the controller unsmoothed
    elif mode in (FlightMode.POSCTL, FlightMode.ALTCTL):
        cruise_m_s = p["MPC_VEL_MANUAL"]  # full stick (manual_control.py), under MPC_XY_VEL_MAX
    # PX4: MPC_Z_V_AUTO_UP/DN in the autonomous modes, MPC_Z_VEL_MAX_UP/DN in offboard.
    auto = mode not in (FlightMode.OFFBOARD, FlightMode.POSCTL, FlightMode.ALTCTL)
    up_m_s = p["MPC_Z_V_AUTO_UP"] if auto else p["MPC_Z_VEL_MAX_UP"]
    if mode == FlightMode.TAKEOFF:
        up_m_s = p["MPC_TKO_SPEED"]
    return Limits(
        xy_speed_m_s=min(cruise_m_s, p["MPC_XY_VEL_MAX"]),
        up_speed_m_s=up_m_s,
        down_speed_m_s=p["MPC_Z_V_AUTO_DN"] if auto else p["MPC_Z_VEL_MAX_DN"],
        xy_accel_m_s2=p["MPC_ACC_HOR"],
        up_accel_m_s2=p["MPC_ACC_UP_MAX"],
        down_accel_m_s2=p["MPC_ACC_DOWN_MAX"],
        yaw_rate_rad_s=math.radians(p["MPC_YAWRAUTO_MAX"]),
        land_speed_m_s=p["MPC_LAND_SPEED"],
        land_alt1_m=p["MPC_LAND_ALT1"],
        land_alt2_m=p["MPC_LAND_ALT2"],
    )
