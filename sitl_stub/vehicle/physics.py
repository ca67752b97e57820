"""IRIS-like point-mass kinematics: a position controller with PX4's speed and acceleration limits.

Local frame: x east, y north, z up, metres, origin at the spawn point on the ground (flat world).
The commander sets a `Setpoint` (where to go and how fast); `Kinematics.advance` integrates at a
fixed internal rate of PHYSICS_RATE_HZ simulated steps per simulated second, whatever the
caller's tick rate or speed factor, so a flight is the same at speed factor 1 and 20.

Each axis group (horizontal, vertical) follows a braking-distance speed profile:
the commanded speed is min(limit, sqrt(2 * a_brake * distance)), and the velocity moves toward
it by at most accel * dt per step. So the vehicle accelerates, cruises and brakes to a stop on
its target without overshooting by more than millimetres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

PHYSICS_RATE_HZ = 50.0
PHYSICS_DT_S = 1.0 / PHYSICS_RATE_HZ
GRAVITY_M_S2 = 9.80665
# Brake a little softer than the acceleration limit allows, so the discrete profile stays feasible.
_BRAKE_MARGIN = 0.8
_SNAP_M = 1e-4
# PX4's multicopter rate limit for a commanded yaw rate: MC_YAWRATE_MAX, default 200 deg/s
# (src/modules/mc_att_control/mc_att_control_params.c). The stub has no MC_* parameters.
YAW_RATE_MAX_RAD_S = math.radians(200.0)
# Linear drag of the attitude model (1/s, every axis): the stub's choice, so a held tilt ends at a
# speed (30 degrees at hover thrust: about 11 m/s) and hover thrust stops a climb.
DRAG_1_S = 0.5


def thrust_acceleration(roll_rad: float, pitch_rad: float, yaw_rad: float, thrust: float,
                        hover_thrust: float) -> tuple[float, float, float]:
    """(east, north, up) acceleration of a multicopter at this attitude and collective thrust
    (0..1), the thrust scaled so that hover_thrust (MPC_THR_HOVER) holds 1 g: thrust along the
    body's up axis, gravity down."""
    g_per_thrust = GRAVITY_M_S2 * thrust / max(hover_thrust, 1e-3)
    cr, sr, cp, sp, cy, sy = (math.cos(roll_rad), math.sin(roll_rad), math.cos(pitch_rad), math.sin(pitch_rad),
                              math.cos(yaw_rad), math.sin(yaw_rad))
    north = -g_per_thrust * (cy * sp * cr + sy * sr)
    east = -g_per_thrust * (sy * sp * cr - cy * sr)
    up = g_per_thrust * cp * cr - GRAVITY_M_S2
    return east, north, up


@dataclass(frozen=True)
class Limits:
    """Speed and acceleration limits, filled from PX4 parameters by the commander."""

    xy_speed_m_s: float
    up_speed_m_s: float
    down_speed_m_s: float
    xy_accel_m_s2: float
    up_accel_m_s2: float
    down_accel_m_s2: float
    yaw_rate_rad_s: float
    # Landing descent: full down speed above land_alt1_m, land_speed_m_s below land_alt2_m.
    land_speed_m_s: float = 0.7
    land_alt1_m: float = 10.0
    land_alt2_m: float = 5.0


@dataclass(frozen=True)
class Setpoint:
    """Where the position controller steers. `land` descends until touchdown instead of to z_m.
    With `velocity_m_s` (east, north, up) the controller tracks that velocity instead of the
    position (offboard velocity setpoints)."""

    x_m: float
    y_m: float
    z_m: float
    yaw_rad: float | None
    limits: Limits
    land: bool = False
    velocity_m_s: tuple[float, float, float] | None = None
    # (east, north, up) m/s^2 from the thrust (offboard attitude): integrated with DRAG_1_S, no controller.
    acceleration_m_s2: tuple[float, float, float] | None = None
    # With yaw_rad None: turn at this rate (rad/s, clockwise from above), up to OFFBOARD_YAW_RATE_MAX.
    yaw_rate_rad_s: float | None = None


@dataclass
class KinematicState:
    x_m: float = 0.0
    y_m: float = 0.0
    z_m: float = 0.0
    vx_m_s: float = 0.0
    vy_m_s: float = 0.0
    vz_m_s: float = 0.0
    yaw_rad: float = 0.0
    ax_m_s2: float = 0.0
    ay_m_s2: float = 0.0
    on_ground: bool = True

    @property
    def ground_speed_m_s(self) -> float:
        return math.hypot(self.vx_m_s, self.vy_m_s)


def _profile_speed(distance_m: float, limit_m_s: float, brake_m_s2: float) -> float:
    return min(limit_m_s, math.sqrt(2.0 * brake_m_s2 * _BRAKE_MARGIN * distance_m), distance_m / PHYSICS_DT_S)


def landing_speed_m_s(alt_m: float, limits: Limits) -> float:
    """PX4's landing descent schedule (MPC_LAND_ALT1/ALT2, MPC_LAND_SPEED)."""
    fast, slow = limits.down_speed_m_s, min(limits.land_speed_m_s, limits.down_speed_m_s)
    if alt_m >= limits.land_alt1_m:
        return fast
    if alt_m <= limits.land_alt2_m or limits.land_alt1_m <= limits.land_alt2_m:
        return slow
    frac = (alt_m - limits.land_alt2_m) / (limits.land_alt1_m - limits.land_alt2_m)
    return slow + frac * (fast - slow)


class Kinematics:
    """The vehicle's true motion. `advance` runs whole internal steps and keeps the remainder."""

    def __init__(self, state: KinematicState | None = None) -> None:
        self.state = state or KinematicState()
        self._pending_s = 0.0

    def advance(self, dt_s: float, setpoint: Setpoint | None) -> None:
        """Integrate `dt_s` simulated seconds. No setpoint: motors off, the vehicle falls/stays."""
        if not dt_s > 0:
            return
        self._pending_s += dt_s
        if setpoint is None and self.state.on_ground:
            # Idle on the ground: nothing moves, skip the stepping (most of a big fleet, most of the time).
            self._pending_s = 0.0
            self._stop()
            return
        while self._pending_s >= PHYSICS_DT_S - 1e-9:  # tolerate float dust in the remainder
            self._pending_s -= PHYSICS_DT_S
            if setpoint is None:
                self._fall()
            else:
                self._step(setpoint)

    def _stop(self) -> None:
        s = self.state
        s.vx_m_s = s.vy_m_s = s.vz_m_s = s.ax_m_s2 = s.ay_m_s2 = 0.0

    def _fall(self) -> None:
        s = self.state
        s.vx_m_s = s.vy_m_s = s.ax_m_s2 = s.ay_m_s2 = 0.0
        s.vz_m_s -= GRAVITY_M_S2 * PHYSICS_DT_S
        self._integrate_z()

    def _step(self, sp: Setpoint) -> None:
        s, lim, dt = self.state, sp.limits, PHYSICS_DT_S
        # Horizontal.
        dx, dy = sp.x_m - s.x_m, sp.y_m - s.y_m
        dist = math.hypot(dx, dy)
        if s.on_ground and not sp.land and sp.z_m <= 0.0:
            dist = 0.0  # armed on the ground with nowhere to climb: stay put
        if sp.velocity_m_s is not None:
            self._step_velocity(sp)
            return
        if sp.acceleration_m_s2 is not None:
            self._step_acceleration(sp)
            return
        if dist > _SNAP_M:
            speed = _profile_speed(dist, lim.xy_speed_m_s, lim.xy_accel_m_s2)
            want_vx, want_vy = dx / dist * speed, dy / dist * speed
        else:
            want_vx = want_vy = 0.0
        _accelerate_xy(s, want_vx, want_vy, lim.xy_accel_m_s2, dt)
        if dist <= _SNAP_M and math.hypot(s.vx_m_s, s.vy_m_s) < 1e-3:
            s.x_m, s.y_m, s.vx_m_s, s.vy_m_s = sp.x_m, sp.y_m, 0.0, 0.0
        # Vertical.
        if sp.land:
            want_vz = -landing_speed_m_s(s.z_m, lim)
        else:
            dz = sp.z_m - s.z_m
            if dz >= 0:
                want_vz = _profile_speed(dz, lim.up_speed_m_s, lim.down_accel_m_s2)
            else:
                want_vz = -_profile_speed(-dz, lim.down_speed_m_s, lim.up_accel_m_s2)
        dvz = want_vz - s.vz_m_s
        max_dvz = (lim.up_accel_m_s2 if dvz > 0 else lim.down_accel_m_s2) * dt
        s.vz_m_s += max(-max_dvz, min(max_dvz, dvz))
        self._integrate_z()
        if not sp.land and abs(sp.z_m - s.z_m) <= _SNAP_M and abs(s.vz_m_s) < 1e-3:
            s.z_m, s.vz_m_s = sp.z_m, 0.0
        self._turn(sp)

    def _step_velocity(self, sp: Setpoint) -> None:
        """Track a velocity setpoint under the same speed and acceleration limits."""
        s, lim, dt = self.state, sp.limits, PHYSICS_DT_S
        assert sp.velocity_m_s is not None
        want_vx, want_vy, want_vz = sp.velocity_m_s
        speed = math.hypot(want_vx, want_vy)
        if speed > lim.xy_speed_m_s > 0:
            want_vx, want_vy = want_vx / speed * lim.xy_speed_m_s, want_vy / speed * lim.xy_speed_m_s
        want_vz = max(-lim.down_speed_m_s, min(lim.up_speed_m_s, want_vz))
        if s.on_ground and want_vz <= 0.0:
            want_vx = want_vy = want_vz = 0.0  # on the ground it cannot slide or sink
        _accelerate_xy(s, want_vx, want_vy, lim.xy_accel_m_s2, dt)
        dvz = want_vz - s.vz_m_s
        max_dvz = (lim.up_accel_m_s2 if dvz > 0 else lim.down_accel_m_s2) * dt
        s.vz_m_s += max(-max_dvz, min(max_dvz, dvz))
        self._integrate_z()
        self._turn(sp)

    def _step_acceleration(self, sp: Setpoint) -> None:
        s, dt = self.state, PHYSICS_DT_S
        assert sp.acceleration_m_s2 is not None
        ax, ay, az = sp.acceleration_m_s2
        if s.on_ground and az <= 0.0:
            self._stop()  # not enough thrust to lift off
            return
        s.ax_m_s2, s.ay_m_s2 = ax, ay  # the tilt's acceleration: attitude_rad() reports the tilt
        s.vx_m_s += (ax - DRAG_1_S * s.vx_m_s) * dt
        s.vy_m_s += (ay - DRAG_1_S * s.vy_m_s) * dt
        s.x_m += s.vx_m_s * dt
        s.y_m += s.vy_m_s * dt
        s.vz_m_s += (az - DRAG_1_S * s.vz_m_s) * dt
        self._integrate_z()
        self._turn(sp)

    def _turn(self, sp: Setpoint) -> None:
        s, step = self.state, sp.limits.yaw_rate_rad_s * PHYSICS_DT_S
        if sp.yaw_rad is not None and math.isfinite(sp.yaw_rad):
            err = (sp.yaw_rad - s.yaw_rad + math.pi) % (2.0 * math.pi) - math.pi
            s.yaw_rad = (s.yaw_rad + max(-step, min(step, err)) + math.pi) % (2.0 * math.pi) - math.pi
        elif sp.yaw_rate_rad_s is not None and math.isfinite(sp.yaw_rate_rad_s) and not s.on_ground:
            rate = max(-YAW_RATE_MAX_RAD_S, min(YAW_RATE_MAX_RAD_S, sp.yaw_rate_rad_s))
            s.yaw_rad = (s.yaw_rad + rate * PHYSICS_DT_S + math.pi) % (2.0 * math.pi) - math.pi

    def _integrate_z(self) -> None:
        s = self.state
        s.z_m += s.vz_m_s * PHYSICS_DT_S
        if s.z_m <= 0.0:
            s.z_m = 0.0
            if s.vz_m_s <= 0.0:
                s.vz_m_s = 0.0
                s.on_ground = True
                s.vx_m_s = s.vy_m_s = 0.0
        elif s.z_m > 0.05:
            s.on_ground = False

    def attitude_rad(self) -> tuple[float, float]:
        """(roll, pitch) a multicopter would need for the current horizontal acceleration."""
        s = self.state
        # Body frame: forward along yaw (yaw measured from north, clockwise, as in NED).
        fwd = s.ay_m_s2 * math.cos(s.yaw_rad) + s.ax_m_s2 * math.sin(s.yaw_rad)
        right = -s.ay_m_s2 * math.sin(s.yaw_rad) + s.ax_m_s2 * math.cos(s.yaw_rad)
        return math.atan2(right, GRAVITY_M_S2), -math.atan2(fwd, GRAVITY_M_S2)


def _accelerate_xy(s: KinematicState, want_vx: float, want_vy: float, accel_m_s2: float, dt: float) -> None:
    """Move the horizontal velocity towards (want_vx, want_vy) by at most accel_m_s2 * dt, then
    the position by the new velocity (the acceleration limit PX4's planner keeps)."""
    dvx, dvy = want_vx - s.vx_m_s, want_vy - s.vy_m_s
    dv = math.hypot(dvx, dvy)
    max_dv = accel_m_s2 * dt
    if dv > max_dv:
        dvx, dvy = dvx / dv * max_dv, dvy / dv * max_dv
    s.ax_m_s2, s.ay_m_s2 = dvx / dt, dvy / dt
    s.vx_m_s += dvx
    s.vy_m_s += dvy
    s.x_m += s.vx_m_s * dt
    s.y_m += s.vy_m_s * dt
