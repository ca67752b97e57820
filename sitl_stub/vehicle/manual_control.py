"""MANUAL_CONTROL (a joystick over MAVLink) and the manual modes that read it, as PX4 reads sticks.

From PX4's sources (PX4 main as stored, 2026):

- mavlink_receiver.cpp turns MANUAL_CONTROL into manual_control_setpoint: pitch = x / 1000
  (forward), roll = y / 1000 (right), yaw = r / 1000 (clockwise seen from above), and throttle
  from z in [0, 1000] mapped to [-1, 1] (msg/versioned/ManualControlSetpoint.msg: "QGC sends
  throttle/z in range [0,1000] ... kept backwards compatible"). COM_RC_IN_MODE 0 (RC only) and
  4 (no manual control) ignore MAVLink sticks.
- The flight tasks' Sticks.cpp shapes each stick with math::expo_deadzone: MPC_HOLD_DZ deadzone,
  then expo MPC_XY_MAN_EXPO (pitch / roll), MPC_Z_MAN_EXPO (throttle), MPC_YAW_EXPO (yaw); all
  defaults below (the stub's table has no such parameters yet, so they are PX4's defaults here).
- POSCTL: the horizontal stick vector (norm at most 1) times MPC_VEL_MANUAL, in the body frame
  rotated by the heading, is the velocity the vehicle seeks under MPC_ACC_HOR (PX4's
  MPC_POS_MODE 4 shapes it through an acceleration stage: not modelled); centred sticks stop and
  hold. Throttle above centre climbs up to MPC_Z_VEL_MAX_UP, below descends up to
  MPC_Z_VEL_MAX_DN; yaw turns at up to MPC_MAN_Y_MAX deg/s.
- ALTCTL: vertical and yaw as POSCTL. PX4 maps the horizontal sticks to tilt (MPC_MAN_TILT_MAX)
  with no position hold, so the vehicle drifts; the stub flies them as POSCTL does (no drift).
- MANUAL (stabilized, throttle is thrust) is not emulated: refused as PX4 refuses a mode that
  cannot run (TEMPORARILY_REJECTED, "Switching to ... is currently not available").
- A manual mode needs manual control (mode requirement): armed, PX4 refuses the switch without
  it (Commander.cpp: TEMPORARILY_REJECTED, printRejectMode's text); disarmed the switch is
  allowed (UserModeIntention: always while disarmed) and arming is refused instead. Manual control
  is lost COM_RC_LOSS_T after the last MANUAL_CONTROL; in a manual mode, armed, that is
  NAV_RCL_ACT's failsafe (Hold at once; Return / Land after the COM_FAIL_ACT_T hold).
Like COM_OF_LOSS_T, COM_RC_LOSS_T is measured in wall seconds (a joystick sends in wall time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from ..wire.modes import FlightMode, MavResult, Severity
from ..wire.stream_messages import ManualControlIn
from .failsafe import Reaction
from .failsafe_actions import Failsafe, FailsafeFlight
from .offboard import LINK_LOSS_REACTIONS
from .params import ParamStore

MANUAL_MODES = (FlightMode.POSCTL, FlightMode.ALTCTL, FlightMode.MANUAL)
STICK_MODES = (FlightMode.POSCTL, FlightMode.ALTCTL)  # the manual modes the stub flies
# PX4 defaults of the stick-shaping parameters (flight_mode_manager's Sticks.cpp reads them).
MPC_HOLD_DZ = 0.1
MPC_XY_MAN_EXPO = 0.6
MPC_Z_MAN_EXPO = 0.6
MPC_YAW_EXPO = 0.6
_INVALID_AXIS = 32767  # INT16_MAX: the MAVLink spec's "this axis is invalid"
_MODE_NAMES = {FlightMode.POSCTL: "Position", FlightMode.ALTCTL: "Altitude", FlightMode.MANUAL: "Manual"}


@dataclass(frozen=True)
class Sticks:
    """manual_control_setpoint: each in [-1, 1]; throttle -1 is the bottom, 0 the centre."""

    pitch: float
    roll: float
    yaw: float
    throttle: float


def _axis(raw: int) -> float:
    return 0.0 if raw == _INVALID_AXIS else max(-1.0, min(1.0, raw / 1000.0))


def decode_sticks(msg: ManualControlIn) -> Sticks:
    throttle = 0.0 if msg.z == _INVALID_AXIS else max(-1.0, min(1.0, msg.z / 1000.0 * 2.0 - 1.0))
    return Sticks(pitch=_axis(msg.x), roll=_axis(msg.y), yaw=_axis(msg.r), throttle=throttle)


def expo_deadzone(value: float, expo: float, deadzone: float) -> float:
    """PX4's math::expo_deadzone: a deadzone rescaled to [-1, 1], then (1 - e) x + e x^3."""
    x = max(-1.0, min(1.0, value))
    if abs(x) <= deadzone:
        return 0.0
    x = (x - math.copysign(deadzone, x)) / (1.0 - deadzone)
    return (1.0 - expo) * x + expo * x**3


def stick_velocity(sticks: Sticks, heading_rad: float, p: ParamStore) -> tuple[tuple[float, float, float], float]:
    """((east, north, up) m/s, yaw rate rad/s) the sticks ask for in POSCTL / ALTCTL."""
    fwd = expo_deadzone(sticks.pitch, MPC_XY_MAN_EXPO, MPC_HOLD_DZ)
    right = expo_deadzone(sticks.roll, MPC_XY_MAN_EXPO, MPC_HOLD_DZ)
    norm = math.hypot(fwd, right)
    if norm > 1.0:
        fwd, right = fwd / norm, right / norm
    speed = p["MPC_VEL_MANUAL"]
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    north = (fwd * c - right * s) * speed
    east = (fwd * s + right * c) * speed
    climb = expo_deadzone(sticks.throttle, MPC_Z_MAN_EXPO, MPC_HOLD_DZ)
    up = climb * (p["MPC_Z_VEL_MAX_UP"] if climb > 0 else p["MPC_Z_VEL_MAX_DN"])
    yaw_rate = expo_deadzone(sticks.yaw, MPC_YAW_EXPO, MPC_HOLD_DZ) * math.radians(p["MPC_MAN_Y_MAX"])
    return (east, north, up), yaw_rate


@dataclass
class ManualSignal:
    """The last sticks and when (wall seconds) they arrived."""

    sticks: Sticks | None = None
    received_wall_s: float | None = None
    lost_reported: bool = False

    def on_message(self, msg: ManualControlIn, wall_s: float, rc_in_mode: int) -> None:
        if rc_in_mode in (0, 4):
            return  # RC only / manual control disabled: PX4 ignores MAVLink sticks
        self.sticks = decode_sticks(msg)
        self.received_wall_s = wall_s

    def available(self, wall_s: float, loss_timeout_s: float) -> bool:
        return self.received_wall_s is not None and wall_s - self.received_wall_s < loss_timeout_s


class ManualFlight(FailsafeFlight, Protocol):
    """The flight state with the sticks it flies, and the failsafes an RC loss reacts through."""

    manual: ManualSignal
    failsafe: Failsafe


def has_sticks(c: ManualFlight) -> bool:
    return c.manual.available(c.wall_s, c.params["COM_RC_LOSS_T"])


def refuse_manual_mode(c: ManualFlight, mode: FlightMode) -> MavResult | None:
    """The answer to a switch into a manual mode PX4 would not make now, or None to go ahead."""
    if mode == FlightMode.MANUAL or (c.armed and not has_sticks(c)):
        c.say(Severity.CRITICAL, f"Switching to {_MODE_NAMES[mode]} is currently not available")
        return MavResult.TEMPORARILY_REJECTED
    return None


def refuse_arming(c: ManualFlight) -> bool:
    """A manual mode without manual control cannot be armed in (its mode requirement fails)."""
    if c.mode in MANUAL_MODES and not has_sticks(c):
        c.say(Severity.CRITICAL, "Arming denied: No manual control input")
        return True
    return False


def link_blocks_arming(c: ManualFlight) -> bool:
    """rcAndDataLinkCheck.cpp: without a data link, arming needs manual control (MAVLink sticks
    younger than COM_RC_LOSS_T, or none needed with COM_RC_IN_MODE 4) and NAV_DLL_ACT disabled."""
    if not c.failsafe.datalink.lost:
        return False
    sticks = c.manual.available(c.wall_s, c.params["COM_RC_LOSS_T"])
    return (int(c.params["COM_RC_IN_MODE"]) != 4 and not sticks) or int(c.params["NAV_DLL_ACT"]) > 0


def stick_setpoint(c: ManualFlight) -> tuple[tuple[float, float, float], float] | None:
    """The velocity and yaw rate to fly now, when a stick mode is flown by live sticks."""
    if c.mode not in STICK_MODES or c.manual.sticks is None or not has_sticks(c):
        return None
    return stick_velocity(c.manual.sticks, c.kin.state.yaw_rad, c.params)


def update_manual(c: ManualFlight) -> None:
    """Manual control lost in a manual mode while armed: NAV_RCL_ACT (failsafe.cpp)."""
    if has_sticks(c):
        c.manual.lost_reported = False
        return
    if c.mode not in STICK_MODES or not c.armed or c.manual.lost_reported:
        return
    c.manual.lost_reported = True
    c.say(Severity.CRITICAL, "Manual control lost")
    reaction = LINK_LOSS_REACTIONS.get(int(c.params["NAV_RCL_ACT"]), Reaction.NONE)
    if reaction == Reaction.NONE:
        c.enter_hold()  # the mode cannot run without sticks: hold where it is
        return
    c.failsafe.react(c, reaction, on_ground=True)
