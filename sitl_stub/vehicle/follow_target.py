"""AUTO.FOLLOW_TARGET (custom mode 4 / 8) and the FOLLOW_TARGET (144) messages it follows, as
PX4's AutoFollowTarget flight task does, simplified.

PX4 (src/modules/flight_mode_manager/tasks/AutoFollowTarget, follow_target_params.yaml @02e5d22e):
the target's last FOLLOW_TARGET position (and velocity) gives a follow point FLW_TGT_DST metres
from it at FLW_TGT_FA degrees from the target's course (0 in front, clockwise; 180 behind),
FLW_TGT_HT above home with FLW_TGT_ALT_M 0 (2-D tracking) or above the target with 2 (3-D); the
vehicle flies there with its position controller and points its nose at the target. The stub:
the course is the direction of the target's velocity when it moves faster than 0.5 m/s and the
last course otherwise (north at first); no target estimator (FLW_TGT_RS), no orbit-angle
trajectory (FLW_TGT_MAX_VEL), no terrain mode (1 is taken as 0). The mode needs to be armed in
the air (DENIED otherwise); without a FOLLOW_TARGET younger than 2.5 s the vehicle holds where it is.
A follow point less than 1 m above home (a 3-D target below home) is raised to 1 m, where PX4's task
stops and climbs back (its emergency ascent): the vehicle never lands itself in FOLLOW_TARGET.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from ..wire.modes import FlightMode
from ..wire.stream_messages import FollowTargetIn
from .flight import FlightView, Target
from .geo import GeoOrigin
from .physics import Setpoint

TARGET_TIMEOUT_S = 2.5  # wall seconds without FOLLOW_TARGET before the vehicle stops following
# FlightTaskAutoFollowTarget.hpp: below this height above home the task stops moving horizontally
# and climbs (EMERGENCY_ASCENT_SPEED); the stub keeps the follow point at least this high instead
MINIMUM_SAFETY_ALTITUDE_M = 1.0
_MOVING_M_S = 0.5


@dataclass
class FollowTarget:
    """The target's last position (local east / north / up, metres), course and arrival time."""

    position_m: tuple[float, float, float] | None = None
    course_rad: float = 0.0
    received_wall_s: float | None = None

    def on_message(self, msg: FollowTargetIn, origin: GeoOrigin, wall_s: float) -> None:
        if not (math.isfinite(msg.lat_deg) and math.isfinite(msg.lon_deg)) or msg.lat_deg == msg.lon_deg == 0.0:
            return  # no position in the message
        alt_m = msg.alt_amsl_m if math.isfinite(msg.alt_amsl_m) else origin.alt_amsl_m
        self.position_m = origin.to_local(msg.lat_deg, msg.lon_deg, alt_m)
        vn, ve = msg.vel_n_m_s, msg.vel_e_m_s
        if math.isfinite(vn) and math.isfinite(ve) and math.hypot(vn, ve) > _MOVING_M_S:
            self.course_rad = math.atan2(ve, vn)
        self.received_wall_s = wall_s

    def fresh(self, wall_s: float) -> bool:
        return self.received_wall_s is not None and wall_s - self.received_wall_s < TARGET_TIMEOUT_S


def follow_point(target: FollowTarget, distance_m: float, angle_deg: float, height_m: float, home_z_m: float,
                 three_d: bool) -> tuple[float, float, float]:
    """Where the vehicle should be: distance_m from the target at angle_deg from its course."""
    assert target.position_m is not None
    tx, ty, tz = target.position_m
    bearing = target.course_rad + math.radians(angle_deg)
    return (tx + distance_m * math.sin(bearing), ty + distance_m * math.cos(bearing),
            (tz if three_d else home_z_m) + height_m)


class FollowFlight(FlightView, Protocol):
    """The flight state with the beacon it follows."""

    follow: FollowTarget


def follow_setpoint(c: FollowFlight) -> Setpoint | None:
    """The follow point to fly to in FOLLOW_TARGET (None in any other mode)."""
    if c.mode != FlightMode.FOLLOW_TARGET:
        return None
    t = c.follow
    s = c.kin.state
    if not t.fresh(c.wall_s) or t.position_m is None:
        return Setpoint(c.target.x_m, c.target.y_m, c.target.z_m, c.target.yaw_rad, c.limits())
    p = c.params
    x, y, z = follow_point(t, p["FLW_TGT_DST"], p["FLW_TGT_FA"], p["FLW_TGT_HT"], c.home.z_m,
                           int(p["FLW_TGT_ALT_M"]) == 2)
    z = max(z, c.home.z_m + MINIMUM_SAFETY_ALTITUDE_M)  # a target below home must not land it
    c.target = Target(s.x_m, s.y_m, s.z_m, s.yaw_rad)  # where it stops if the target goes quiet
    yaw = math.atan2(t.position_m[0] - s.x_m, t.position_m[1] - s.y_m)
    return Setpoint(x, y, z, yaw, c.limits())
