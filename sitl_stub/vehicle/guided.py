"""Guided commands the commander answers in the air: DO_REPOSITION and DO_CHANGE_SPEED.

Moved out of commander.py unchanged (functions of the commander); PX4's navigator handles both
(DO_REPOSITION: a new loiter point in HOLD, yaw in radians, optional ground speed; DO_CHANGE_SPEED:
the cruise speed, NaN / negative / above MPC_XY_VEL_MAX denied).
"""

from __future__ import annotations

import math
from typing import Protocol

from ..wire.messages import Command
from ..wire.modes import FlightMode, MavResult
from .flight import Flight, Target


class GuidedFlight(Flight, Protocol):
    """The flight state with the speeds these commands set."""

    speed_override_m_s: float | None
    xy_speed_m_s: float | None  # DO_REPOSITION's ground speed, for that leg only


def _finite(value: float) -> bool:
    return math.isfinite(value)


def _is(value: float, wanted: int) -> bool:
    return math.isfinite(value) and round(value) == wanted and abs(value - wanted) < 1e-3


def change_speed(c: GuidedFlight, cmd: Command) -> MavResult:
    if not _finite(cmd.p2) or not (_is(cmd.p1, 0) or _is(cmd.p1, 1)):
        return MavResult.DENIED
    if _is(cmd.p2, -1):
        return MavResult.ACCEPTED
    if _is(cmd.p2, -2):
        c.speed_override_m_s = None
        return MavResult.ACCEPTED
    if not 0 < cmd.p2 <= c.params["MPC_XY_VEL_MAX"]:
        return MavResult.DENIED
    c.speed_override_m_s = cmd.p2
    c.xy_speed_m_s = None
    return MavResult.ACCEPTED


def reposition(c: GuidedFlight, cmd: Command) -> MavResult:
    if not c.armed or not c.in_air:
        return MavResult.DENIED
    if not c.gps_ok:
        return MavResult.DENIED
    s = c.kin.state
    x_m, y_m, z_m = s.x_m, s.y_m, s.z_m
    if _finite(cmd.p5) and _finite(cmd.p6):
        if not (-90 <= cmd.p5 <= 90 and -180 <= cmd.p6 <= 180):
            return MavResult.DENIED
        x_m, y_m, _ = c.origin.to_local(cmd.p5, cmd.p6, 0.0)
    if _finite(cmd.p7):
        # MAV_FRAME_GLOBAL_RELATIVE_ALT(_INT) = 3 / 6: relative to home; otherwise AMSL.
        relative = cmd.frame in (3, 6)
        z_m = cmd.p7 + c.home.z_m if relative else cmd.p7 - c.origin.alt_amsl_m
        if z_m < 0:
            return MavResult.DENIED
    if _finite(cmd.p1) and cmd.p1 > 0:
        c.xy_speed_m_s = min(cmd.p1, c.params["MPC_XY_VEL_MAX"])
    else:
        c.xy_speed_m_s = None
    yaw = cmd.p4 if _finite(cmd.p4) else s.yaw_rad
    c.cancel_pending()
    c.mode = FlightMode.HOLD
    c.target = Target(x_m, y_m, z_m, yaw)
    return MavResult.ACCEPTED
