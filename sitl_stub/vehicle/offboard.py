"""PX4 OFFBOARD: the setpoint stream, when the mode may run, and the fallback when the stream stops.

Rules, from PX4's sources (src/modules/commander/HealthAndArmingChecks/checks/offboardCheck.cpp,
src/modules/commander/failsafe/failsafe.cpp, framework.cpp; PX4 main, 2026):

- The offboard signal is *available* while the last setpoint is younger than COM_OF_LOSS_T
  (default 1 s). PX4 checks nothing else about the rate: the docs' "stream at > 2 Hz" is the
  rate that keeps a 1 s window fed with margin. OFFBOARD can be entered (DO_SET_MODE 6/0),
  armed or not, in the air or on the ground, only while the signal is available.
- A position setpoint needs a valid local position, a velocity setpoint a valid velocity (the
  stub: GPS not lost).
- In OFFBOARD, when the signal is lost, PX4 applies the mode fallback COM_OBL_RC_ACT at once (no
  COM_FAIL_ACT_T hold: the fallback cannot be deferred): 0 Position, 1 Altitude, 2 Stabilized,
  3 Return, 4 Land, 5 Hold, 6 Terminate, 7 Disarm. Position / Altitude / Stabilized need manual
  control; without RC (the stub has none, like SITL without a joystick) PX4 takes NAV_RCL_ACT's
  action instead (Failsafe::manualControlLossFallbackAction): 1 Hold, 2 Return, 3 Land,
  5 Terminate, 6 Disarm, 7 none.
- The fallback clears when the condition clears: the user-intended mode stays OFFBOARD, so when
  setpoints resume the vehicle goes back to OFFBOARD, unless the user changed mode meanwhile.

SET_POSITION_TARGET_LOCAL_NED is read as PX4's MavlinkReceiver reads it
(src/modules/mavlink/mavlink_receiver.cpp, handle_message_set_position_target_local_ned):
each type_mask bit (MAVLink POSITION_TARGET_TYPEMASK: 1/2/4 x/y/z, 8/16/32 vx/vy/vz, 64/128/256
accelerations, 512 force, 1024 yaw, 2048 yaw rate) makes its field NaN ("not controlled"); in
MAV_FRAME_BODY_NED any velocity bit ignores the whole velocity, otherwise it is rotated into NED by
the attitude *when the message arrives* (MAVSDK resends its last setpoint at 20 Hz, so a forward
speed with a yaw rate flies a circle); yaw rate is used whenever its bit is clear. Other frames,
force setpoints and messages that control nothing are refused with PX4's critical texts. The stub
flies a position only when all three axes are given, a velocity likewise (PX4 mixes single axes).
Acceleration setpoints are not flown: a setpoint with nothing but accelerations is refused here
(the stub's text says so) rather than accepted and ignored. SET_ATTITUDE_TARGET (decode_attitude)
keeps the offboard signal alive like any setpoint; its attitude and thrust are flown by a simple
model (physics.thrust_acceleration: the commanded tilt at once, thrust scaled by MPC_THR_HOVER,
linear drag); body-rate setpoints are refused with a stub text.
Like COM_DL_LOSS_T, COM_OF_LOSS_T is measured in wall seconds (a client streams in wall time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..wire.stream_messages import SetAttitudeTarget, SetPositionTargetLocalNed
from .failsafe import Reaction

MAV_FRAME_LOCAL_NED = 1
MAV_FRAME_BODY_NED = 8
_IGNORE_POSITION = 0b111
_IGNORE_VELOCITY = 0b111000
_IGNORE_ACCELERATION = 0b111000000
_FORCE = 512
_IGNORE_YAW = 1024
_IGNORE_YAW_RATE = 2048
_REFUSAL_PERIOD_S = 1.0


@dataclass(frozen=True)
class OffboardTarget:
    """A decoded setpoint in the stub's local frame (x east, y north, z up, metres; yaw from north)."""

    position_m: tuple[float, float, float] | None
    velocity_m_s: tuple[float, float, float] | None
    yaw_rad: float | None
    yaw_rate_rad_s: float | None = None  # NED sense: positive turns clockwise seen from above
    # SET_ATTITUDE_TARGET: (roll, pitch, yaw) rad and thrust 0..1, flown by physics.thrust_acceleration.
    attitude: tuple[float, float, float, float] | None = None


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def decode_setpoint(msg: SetPositionTargetLocalNed, heading_rad: float) -> OffboardTarget | str:
    """The setpoint the message carries, or the critical text PX4 (or, where marked, the stub)
    answers a setpoint it will not fly with."""
    mask = msg.type_mask
    position = None
    velocity = None
    if msg.coordinate_frame == MAV_FRAME_LOCAL_NED:
        if not mask & _IGNORE_POSITION and _finite(msg.x_m, msg.y_m, msg.z_m):
            position = (msg.y_m, msg.x_m, -msg.z_m)
        if not mask & _IGNORE_VELOCITY and _finite(msg.vx_m_s, msg.vy_m_s, msg.vz_m_s):
            velocity = (msg.vy_m_s, msg.vx_m_s, -msg.vz_m_s)
    elif msg.coordinate_frame == MAV_FRAME_BODY_NED:
        if not mask & _IGNORE_VELOCITY and _finite(msg.vx_m_s, msg.vy_m_s, msg.vz_m_s):
            c, s = math.cos(heading_rad), math.sin(heading_rad)
            north = msg.vx_m_s * c - msg.vy_m_s * s
            east = msg.vx_m_s * s + msg.vy_m_s * c
            velocity = (east, north, -msg.vz_m_s)
    else:
        return f"SET_POSITION_TARGET_LOCAL_NED coordinate frame {msg.coordinate_frame} unsupported"
    acceleration = (mask & _IGNORE_ACCELERATION) != _IGNORE_ACCELERATION
    if acceleration and mask & _FORCE:
        return "SET_POSITION_TARGET_LOCAL_NED force not supported"
    if position is None and velocity is None:
        if acceleration:
            return "sitl_stub: acceleration setpoints not emulated"
        return "SET_POSITION_TARGET_LOCAL_NED invalid"
    yaw = msg.yaw_rad if not mask & _IGNORE_YAW and math.isfinite(msg.yaw_rad) else None
    rate = msg.yaw_rate_rad_s if not mask & _IGNORE_YAW_RATE and math.isfinite(msg.yaw_rate_rad_s) else None
    return OffboardTarget(position, velocity, yaw, rate)


_IGNORE_ROLL_RATE = 1
_IGNORE_PITCH_RATE = 2
_IGNORE_THROTTLE = 64
_IGNORE_ATTITUDE = 128


def decode_attitude(msg: SetAttitudeTarget) -> OffboardTarget | str:
    """SET_ATTITUDE_TARGET as MavlinkReceiver::handle_message_set_attitude_target reads it: the
    attitude unless its bit is set (thrust with it unless the throttle bit is set: then none),
    else body rates when roll and pitch rates are given. The stub flies the attitude only."""
    mask = msg.type_mask
    if not mask & _IGNORE_ATTITUDE:
        w, x, y, z = msg.q
        norm = math.sqrt(w * w + x * x + y * y + z * z)
        if not (_finite(w, x, y, z) and norm > 1e-6):
            return "sitl_stub: SET_ATTITUDE_TARGET quaternion not finite"
        w, x, y, z = w / norm, x / norm, y / norm, z / norm
        roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        thrust = 0.0 if mask & _IGNORE_THROTTLE or not math.isfinite(msg.thrust) else msg.thrust
        return OffboardTarget(None, None, None, None, (roll, pitch, yaw, max(0.0, min(1.0, thrust))))
    if not mask & _IGNORE_ROLL_RATE and not mask & _IGNORE_PITCH_RATE:
        return "sitl_stub: body-rate setpoints not emulated"
    return "sitl_stub: SET_ATTITUDE_TARGET sets nothing"


@dataclass
class OffboardSignal:
    """The last usable setpoint and when (wall seconds) it arrived."""

    target: OffboardTarget | None = None
    received_wall_s: float | None = None
    refused_wall_s: float = -math.inf  # when a refusal was last said

    def on_setpoint(self, msg: SetPositionTargetLocalNed | SetAttitudeTarget, heading_rad: float,
                    wall_s: float) -> str | None:
        """Take the setpoint; return the refusal text when it is not flown, at most once a second
        (PX4 logs every one; a client streams at 20 Hz and one line a second says the same)."""
        target = decode_attitude(msg) if isinstance(msg, SetAttitudeTarget) else decode_setpoint(msg, heading_rad)
        if isinstance(target, str):
            if wall_s - self.refused_wall_s < _REFUSAL_PERIOD_S:
                return None
            self.refused_wall_s = wall_s
            return target
        self.target = target
        self.received_wall_s = wall_s
        return None

    def available(self, wall_s: float, loss_timeout_s: float) -> bool:
        return self.received_wall_s is not None and wall_s - self.received_wall_s < loss_timeout_s


# NAV_RCL_ACT and NAV_DLL_ACT share PX4's gcs_connection_loss_failsafe_mode (failsafe.h).
LINK_LOSS_REACTIONS: dict[int, Reaction] = {
    1: Reaction.HOLD, 2: Reaction.RETURN, 3: Reaction.LAND, 5: Reaction.TERMINATE, 6: Reaction.DISARM,
}
_OFFBOARD_LOSS_REACTIONS: dict[int, Reaction] = {
    3: Reaction.RETURN, 4: Reaction.LAND, 5: Reaction.HOLD, 6: Reaction.TERMINATE, 7: Reaction.DISARM,
}


def offboard_loss_reaction(com_obl_rc_act: int, nav_rcl_act: int) -> Reaction:
    """What PX4 does when the offboard signal is lost in OFFBOARD and there is no RC."""
    if com_obl_rc_act in (0, 1, 2) or com_obl_rc_act not in _OFFBOARD_LOSS_REACTIONS:
        # Manual-control fallbacks (and unknown values, which PX4's switch maps to Position
        # mode) cannot run without RC: NAV_RCL_ACT decides.
        return LINK_LOSS_REACTIONS.get(nav_rcl_act, Reaction.NONE)
    return _OFFBOARD_LOSS_REACTIONS[com_obl_rc_act]
