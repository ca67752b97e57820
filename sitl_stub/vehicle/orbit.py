"""DO_ORBIT (34): PX4's ORBIT mode (navigation state ORBIT, custom mode POSCTL / sub mode ORBIT),
as its orbit flight task flies it (src/modules/flight_mode_manager/tasks/Orbit), simplified.

- param1 radius (m; NaN: the distance to the centre now, at least 1 m), param2 tangential speed
  (m/s; positive clockwise seen from above, negative counter-clockwise; NaN: 1 m/s), param3 yaw
  behaviour (0 nose to the centre, 1 hold the initial heading, 2 uncontrolled, 3 nose along the
  circle), param5 / param6 centre latitude / longitude (NaN: here), param7 altitude AMSL (NaN: the
  altitude now). The speed is limited by MPC_XY_VEL_MAX and by the centripetal limit
  sqrt(MPC_ACC_HOR * radius).
- Only armed and in the air (otherwise TEMPORARILY_REJECTED, as a refused mode switch); the
  vehicle first closes on the circle (radial error fed back at 1 /s) while it already turns.
- Any mode change ends it. ORBIT_EXECUTION_STATUS is not streamed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from ..wire.messages import Command
from ..wire.modes import FlightMode, MavResult
from .flight import Flight
from .physics import Setpoint

DO_ORBIT = 34
_RADIAL_GAIN_1_S = 1.0
_VERTICAL_GAIN_1_S = 1.0
_DEFAULT_SPEED_M_S = 1.0
_MIN_RADIUS_M = 1.0


@dataclass(frozen=True)
class Orbit:
    centre_x_m: float  # local east / north, metres
    centre_y_m: float
    z_m: float
    radius_m: float
    speed_m_s: float  # signed: positive clockwise
    yaw_behaviour: int
    initial_yaw_rad: float


class OrbitFlight(Flight, Protocol):
    """The flight state with the circle it flies in ORBIT."""

    orbit: Orbit | None


def start_orbit(c: OrbitFlight, cmd: Command) -> MavResult:
    if not (c.armed and c.in_air and c.gps_ok):
        return MavResult.TEMPORARILY_REJECTED
    s = c.kin.state
    x_m, y_m = s.x_m, s.y_m
    if math.isfinite(cmd.p5) and math.isfinite(cmd.p6):
        if not (-90 <= cmd.p5 <= 90 and -180 <= cmd.p6 <= 180):
            return MavResult.DENIED
        x_m, y_m, _ = c.origin.to_local(cmd.p5, cmd.p6, 0.0)
    radius_m = cmd.p1 if math.isfinite(cmd.p1) else math.hypot(s.x_m - x_m, s.y_m - y_m)
    if radius_m < _MIN_RADIUS_M and math.isfinite(cmd.p1):
        return MavResult.DENIED
    radius_m = max(radius_m, _MIN_RADIUS_M)
    speed_m_s = cmd.p2 if math.isfinite(cmd.p2) else _DEFAULT_SPEED_M_S
    limit_m_s = min(c.params["MPC_XY_VEL_MAX"], math.sqrt(c.params["MPC_ACC_HOR"] * radius_m))
    speed_m_s = max(-limit_m_s, min(limit_m_s, speed_m_s))
    z_m = cmd.p7 - c.origin.alt_amsl_m if math.isfinite(cmd.p7) else s.z_m
    behaviour = int(cmd.p3) if math.isfinite(cmd.p3) else 0
    c.cancel_pending()
    c.orbit = Orbit(x_m, y_m, max(z_m, 0.5), radius_m, speed_m_s, behaviour, s.yaw_rad)
    c.mode = FlightMode.ORBIT
    return MavResult.ACCEPTED


def orbit_velocity(o: Orbit, x_m: float, y_m: float, z_m: float, yaw_rad: float,
                   ) -> tuple[tuple[float, float, float], float | None]:
    """((east, north, up) m/s, yaw to hold or None) on the circle at this point."""
    rx, ry = x_m - o.centre_x_m, y_m - o.centre_y_m
    d = math.hypot(rx, ry)
    if d < 1e-6:
        rx, ry, d = 0.0, 1e-6, 1e-6  # at the centre: head out north
    ux, uy = rx / d, ry / d
    tx, ty = uy, -ux  # clockwise tangent (east / north), seen from above
    radial = -_RADIAL_GAIN_1_S * (d - o.radius_m)
    vx = o.speed_m_s * tx + radial * ux
    vy = o.speed_m_s * ty + radial * uy
    vz = _VERTICAL_GAIN_1_S * (o.z_m - z_m)
    yaw: float | None
    if o.yaw_behaviour == 0:
        yaw = math.atan2(-ux, -uy)  # nose to the centre (heading from north, clockwise)
    elif o.yaw_behaviour == 1:
        yaw = o.initial_yaw_rad
    elif o.yaw_behaviour == 3:
        sign = 1.0 if o.speed_m_s >= 0 else -1.0
        yaw = math.atan2(sign * tx, sign * ty)
    else:
        yaw = None
    return (vx, vy, vz), yaw


def orbit_setpoint(c: OrbitFlight) -> Setpoint | None:
    if c.mode != FlightMode.ORBIT or c.orbit is None:
        return None
    s = c.kin.state
    velocity, yaw = orbit_velocity(c.orbit, s.x_m, s.y_m, s.z_m, s.yaw_rad)
    return Setpoint(s.x_m, s.y_m, s.z_m, yaw, c.limits(), velocity_m_s=velocity)
