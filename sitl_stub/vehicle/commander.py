"""The vehicle's brain: PX4-like arming, modes, command handling and failsafe reactions.

Theory of operation
-------------------
State is (armed, mode, landed state) plus the mode's target. Commands arrive as `Command`
values and return a MAV_RESULT; the commander never sees a socket. `update(dt)` advances
phase changes (takeoff reached -> HOLD, RTL climb -> return -> land, touchdown -> disarm) and
the failsafes; `setpoint()` tells the physics where to steer.

Mode requests (DO_SET_MODE and the NAV_* commands), the rules PX4 applies:

  mode       needs                     does
  HOLD       -                         hold here (on the ground: just the mode)
  POSCTL     sticks (armed)            fly MANUAL_CONTROL's sticks (manual_control.py); centred: hold
  ALTCTL     sticks (armed)            likewise
  TAKEOFF    armed, on the ground      climb to MIS_TAKEOFF_ALT (or NAV_TAKEOFF p7, AMSL), then HOLD
  RTL        armed, in the air         climb to RTL_RETURN_ALT, fly home, land, disarm
  LAND       armed                     descend (PX4 landing speeds) and disarm on touchdown
  MISSION    a mission uploaded        fly it (mission_exec.py); on the ground it starts once armed
  OFFBOARD   setpoints streaming       fly SET_POSITION_TARGET_LOCAL_NED / SET_ATTITUDE_TARGET; loss -> COM_OBL_RC_ACT
  FOLLOW_TGT armed, in the air         follow FOLLOW_TARGET beacons (follow_target.py)
  ORBIT      DO_ORBIT only             circle its centre (orbit.py)
  MANUAL     -                         refused: not emulated (manual_control.py)

Arming: denied in the air, without GPS, at critical battery, or while the GCS link is lost
(unless forced with 21196).
Disarming in the air is denied unless forced. Auto-disarm COM_DISARM_LAND s after touchdown,
and COM_DISARM_PRFLT s after arming when the vehicle never took off.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from enum import Enum

from ..wire.messages import Command, StatusText
from ..wire.modes import FORCE_DISARM_MAGIC, Cmd, FlightMode, LandedState, MavResult, Severity
from ..wire.stream_messages import SetAttitudeTarget, SetPositionTargetLocalNed
from .actuator_set import DO_SET_ACTUATOR, set_actuator, unset_actuators
from .battery import Battery
from .calibration import PREFLIGHT_CALIBRATION, Calibration, start_calibration, update_calibration
from .extra_commands import DO_SET_HOME, set_home
from .failsafe import BatteryLevel, DataLinkMonitor
from .failsafe_actions import Failsafe, update_offboard
from .flight import Target
from .follow_target import FollowTarget, follow_setpoint
from .geo import GeoOrigin
from .guided import change_speed, reposition
from .manual_control import (
    MANUAL_MODES,
    ManualSignal,
    link_blocks_arming,
    refuse_arming,
    refuse_manual_mode,
    stick_setpoint,
    update_manual,
)
from .mission_exec import MissionState
from .mpc_limits import mode_limits
from .navigator import Navigator, fence_refs, update_geofence, update_mission
from .offboard import OffboardSignal
from .orbit import DO_ORBIT, Orbit, orbit_setpoint, start_orbit
from .params import ParamStore
from .physics import Kinematics, Limits, Setpoint, thrust_acceleration

_TAKEOFF_REACHED_M = 0.2
_HOME_REACHED_M = 0.5
_HOLD_MODES = (FlightMode.HOLD, FlightMode.POSCTL, FlightMode.ALTCTL)


class RtlPhase(Enum):
    CLIMB = "climb"
    RETURN = "return"
    LAND = "land"


def _finite(value: float) -> bool:
    return math.isfinite(value)


def _is(value: float, wanted: int) -> bool:
    return math.isfinite(value) and round(value) == wanted and abs(value - wanted) < 1e-3


class Commander:
    def __init__(
        self,
        params: ParamStore,
        kinematics: Kinematics,
        battery: Battery,
        origin: GeoOrigin,
    ) -> None:
        self.params = params
        self.kin = kinematics
        self.battery = battery
        self.gps_ok = True  # set by the vehicle from its faults
        self.origin = origin
        self.armed = False
        self.mode = FlightMode.HOLD
        self.home = Target(0.0, 0.0, 0.0)
        # PX4 has no home until its first valid global position (commander HomePosition::update);
        # until then its HOME_POSITION stream sends nothing (streams/HOME_POSITION.hpp: valid_hpos).
        # The vehicle sets it on the first fix it sees (autopilot.Vehicle._see_fix)
        self.home_valid = False
        self.target = Target(0.0, 0.0, 0.0)
        self.rtl_phase = RtlPhase.CLIMB
        self.rtl_alt_m = 0.0
        self.speed_override_m_s: float | None = None
        self.xy_speed_m_s: float | None = None  # DO_REPOSITION ground speed, for that leg only
        self.flew_since_arm = False
        self.armed_for_s = 0.0
        self.on_ground_for_s = 0.0
        self.failsafe = Failsafe()
        self._texts: list[StatusText] = []
        self.nav = Navigator(origin)
        self.mission_land = False  # the current mission item is a NAV_LAND descent
        self.sim_s = 0.0
        self.wall_s = 0.0
        self.offboard = OffboardSignal()
        self.manual = ManualSignal()
        self.orbit: Orbit | None = None  # DO_ORBIT's circle while in ORBIT (orbit.py)
        self.follow = FollowTarget()  # the FOLLOW_TARGET beacon's last position (follow_target.py)
        self.calibration: Calibration | None = None  # PREFLIGHT_CALIBRATION under way (calibration.py)
        self.actuator_set = unset_actuators()  # DO_SET_ACTUATOR's Offboard Actuator Set 1..6 (actuator_set.py)
        self.motors_failed = False  # INJECT_FAILURE motor OFF (failure_injection.py): no thrust
        # While set, OFFBOARD is the user's mode and this mode its loss fallback (offboard.py).
        self.offboard_fallback_mode: FlightMode | None = None
        self._limits: tuple[tuple[object, ...], Limits] | None = None

    # ----- state ----------------------------------------------------------------------------

    @property
    def in_air(self) -> bool:
        return not self.kin.state.on_ground

    @property
    def landed_state(self) -> LandedState:
        if not self.in_air:
            if self.armed and self.mode == FlightMode.TAKEOFF:
                return LandedState.TAKEOFF
            return LandedState.ON_GROUND
        if self.mode == FlightMode.TAKEOFF:
            return LandedState.TAKEOFF
        if self._landing:
            return LandedState.LANDING
        return LandedState.IN_AIR

    @property
    def _landing(self) -> bool:
        return (self.mode == FlightMode.LAND or (self.mode == FlightMode.RTL and self.rtl_phase == RtlPhase.LAND)
                or (self.mode == FlightMode.MISSION and self.mission_land))

    def take_texts(self) -> list[StatusText]:
        texts, self._texts = self._texts, []
        return texts

    def say(self, severity: Severity, text: str) -> None:
        self._texts.append(StatusText(severity, text))

    def tell(self, text: StatusText) -> None:
        self._texts.append(text)

    # ----- commands -------------------------------------------------------------------------

    def handle(self, cmd: Command) -> MavResult:
        handler = _COMMAND_HANDLERS.get(cmd.command)
        if handler is None:
            return MavResult.UNSUPPORTED
        return handler(self, cmd)

    def _cmd_arm_disarm(self, cmd: Command) -> MavResult:
        forced = _is(cmd.p2, FORCE_DISARM_MAGIC)
        if _is(cmd.p1, 1):
            return self.arm(forced)
        if _is(cmd.p1, 0):
            return self.disarm(forced)
        return MavResult.DENIED

    def arm(self, forced: bool = False) -> MavResult:
        if self.armed:
            return MavResult.ACCEPTED
        if self.in_air:
            return MavResult.DENIED
        if not forced:
            if not self.gps_ok:
                self.say(Severity.CRITICAL, "Arming denied: no valid global position")
                return MavResult.DENIED
            if self.battery_level >= BatteryLevel.CRITICAL:
                self.say(Severity.CRITICAL, "Arming denied: battery level too low")
                return MavResult.DENIED
            if refuse_arming(self):
                return MavResult.DENIED
            if link_blocks_arming(self):
                self.say(Severity.WARNING, "Preflight Fail: No connection to the ground control station")
                self.say(Severity.CRITICAL, "Arming denied: Resolve system health failures first")
                return MavResult.DENIED
        self.armed = True
        self.flew_since_arm = False
        self.armed_for_s = 0.0
        # COM_DISARM_PRFLT counts from the moment of arming (PX4 commander: the landed timer
        # restarts at arming), not from whenever the vehicle last touched down.
        self.on_ground_for_s = 0.0
        s = self.kin.state
        self.home, self.home_valid = Target(s.x_m, s.y_m, s.z_m), True
        self.say(Severity.INFO, "Armed by external command")
        if self.mode == FlightMode.MISSION:
            self.nav.runner.start(on_ground=True)
        self.failsafe.on_link_lost_and_armed(self)  # forced, link lost: PX4 reacts on its first armed update
        return MavResult.ACCEPTED

    def disarm(self, forced: bool = False, reason: str = "external command") -> MavResult:
        if not self.armed:
            return MavResult.ACCEPTED
        if self.in_air and not forced:
            self.say(Severity.CRITICAL, "Disarming denied: not landed")
            return MavResult.DENIED
        self.armed = False
        self.failsafe.cancel()
        self.say(Severity.INFO, f"Disarmed by {reason}")
        return MavResult.ACCEPTED

    def _cmd_takeoff(self, cmd: Command) -> MavResult:
        # PX4 navigator Takeoff::set_takeoff_position(): an altitude below home + MIS_TAKEOFF_ALT
        # is raised to it (with a critical STATUSTEXT when more than 0.1 m below), not refused.
        min_alt_m = self.params["MIS_TAKEOFF_ALT"]
        alt_m = min_alt_m
        if _finite(cmd.p7):
            alt_m = cmd.p7 - self.origin.alt_amsl_m - self.home.z_m
            if alt_m < min_alt_m:
                if alt_m < min_alt_m - 0.1 and self.armed and not self.in_air:
                    self.say(Severity.CRITICAL, f"Using minimum takeoff altitude: {min_alt_m:.2f} m")
                alt_m = min_alt_m
        elif self.armed and not self.in_air:
            self.say(Severity.INFO, f"Using minimum takeoff altitude: {min_alt_m:.2f} m")
        return self.request_mode(FlightMode.TAKEOFF, takeoff_alt_m=alt_m)

    def _cmd_land(self, cmd: Command) -> MavResult:
        return self.request_mode(FlightMode.LAND)

    def _cmd_rtl(self, cmd: Command) -> MavResult:
        return self.request_mode(FlightMode.RTL)

    def _cmd_set_mode(self, cmd: Command) -> MavResult:
        if not (_finite(cmd.p1) and _finite(cmd.p2) and int(cmd.p1) & 1):
            return MavResult.DENIED
        sub = int(cmd.p3) if _finite(cmd.p3) else 0
        mode = FlightMode.from_main_sub(int(cmd.p2), sub)
        if mode is None:
            return MavResult.DENIED
        return self.request_mode(mode)

    # ----- modes ----------------------------------------------------------------------------

    def request_mode(self, mode: FlightMode, takeoff_alt_m: float | None = None) -> MavResult:
        if mode in MANUAL_MODES and (refused := refuse_manual_mode(self, mode)) is not None:
            return refused
        s = self.kin.state
        self.offboard_fallback_mode = None  # a mode change is the user taking over
        if mode == FlightMode.OFFBOARD:
            # offboardCheck.cpp: OFFBOARD can run only while setpoints arrive (within COM_OF_LOSS_T).
            if not (self.gps_ok and self.offboard.available(self.wall_s, self.params["COM_OF_LOSS_T"])):
                return MavResult.DENIED
            self.cancel_pending()
            self.xy_speed_m_s = None
            self.mode = FlightMode.OFFBOARD
            self.follow_offboard()
            return MavResult.ACCEPTED
        if mode in _HOLD_MODES:
            self.cancel_pending()  # a mode change during the failsafe hold is the user taking over
            self.enter_hold()
            self.mode = mode
            return MavResult.ACCEPTED
        if mode == FlightMode.FOLLOW_TARGET:
            if not (self.armed and self.in_air and self.gps_ok):
                return MavResult.DENIED
            self.cancel_pending()
            self.enter_hold()
            self.mode = mode
            return MavResult.ACCEPTED
        if mode == FlightMode.TAKEOFF:
            if not self.armed:
                self.say(Severity.CRITICAL, "Takeoff denied: disarmed")
                return MavResult.DENIED
            if self.in_air:
                return MavResult.TEMPORARILY_REJECTED
            if not self.gps_ok:
                return MavResult.DENIED
            alt_m = self.params["MIS_TAKEOFF_ALT"] if takeoff_alt_m is None else takeoff_alt_m
            self.cancel_pending()
            self.mode = FlightMode.TAKEOFF
            self.target = Target(s.x_m, s.y_m, self.home.z_m + alt_m, s.yaw_rad)
            return MavResult.ACCEPTED
        if mode == FlightMode.MISSION:
            self.nav.sync(fence_refs(self))
            if not self.nav.runner.has_mission:
                self.say(Severity.CRITICAL, "Mode not available: no valid mission")
                return MavResult.DENIED
            self.cancel_pending()
            if self.mode != FlightMode.MISSION:
                self.mission_land = False
                if self.armed:
                    self.nav.runner.start(on_ground=not self.in_air)
            self.mode = FlightMode.MISSION
            return MavResult.ACCEPTED
        if mode == FlightMode.RTL:
            if not (self.armed and self.in_air):
                return MavResult.DENIED
            self.cancel_pending()
            self.enter_rtl()
            return MavResult.ACCEPTED
        if mode == FlightMode.LAND:
            if not self.armed:
                return MavResult.DENIED
            self.cancel_pending()
            self.enter_land()
            return MavResult.ACCEPTED
        return MavResult.DENIED

    def enter_hold(self) -> None:
        s = self.kin.state
        self.mode = FlightMode.HOLD
        self.xy_speed_m_s = None
        # Brake to a stop as PX4 does: hold where the vehicle can stop, not where it is now.
        speed = s.ground_speed_m_s
        brake_m = speed * speed / (2.0 * self.params["MPC_ACC_HOR"]) if speed > 0 else 0.0
        ux, uy = (s.vx_m_s / speed, s.vy_m_s / speed) if speed > 0 else (0.0, 0.0)
        self.target = Target(s.x_m + ux * brake_m, s.y_m + uy * brake_m, s.z_m, s.yaw_rad)

    def enter_rtl(self) -> None:
        s = self.kin.state
        self.mode = FlightMode.RTL
        self.rtl_phase = RtlPhase.CLIMB
        self.rtl_alt_m = max(s.z_m, self.home.z_m + self.params["RTL_RETURN_ALT"])
        self.xy_speed_m_s = None
        self.target = Target(s.x_m, s.y_m, self.rtl_alt_m, s.yaw_rad)
        # rtl_direct.cpp: the return altitude AMSL, then its height above the destination, rounded up.
        self.say(Severity.INFO, f"RTL: start return at {math.ceil(self.rtl_alt_m + self.origin.alt_amsl_m):d} m "
                                 f"({math.ceil(self.rtl_alt_m - self.home.z_m - 1e-6):d} m above destination)")

    def enter_land(self) -> None:
        s = self.kin.state
        self.mode = FlightMode.LAND
        self.target = Target(s.x_m, s.y_m, 0.0, s.yaw_rad)

    def cancel_pending(self) -> None:
        self.failsafe.cancel()

    @property
    def datalink(self) -> DataLinkMonitor:
        """The ground station link as the failsafes watch it (arming and telemetry read it)."""
        return self.failsafe.datalink

    @property
    def battery_level(self) -> BatteryLevel:
        """The battery level the failsafes last warned of."""
        return self.failsafe.battery_level

    # ----- time -----------------------------------------------------------------------------

    def update(self, dt_s: float, wall_s: float) -> None:
        """Advance phase changes and failsafes by `dt_s` simulated seconds."""
        self.sim_s += dt_s
        self._update_phases(dt_s)
        update_mission(self, dt_s)
        update_geofence(self)
        self._update_auto_disarm(dt_s)
        self.wall_s = wall_s
        update_offboard(self, wall_s)
        update_manual(self)
        update_calibration(self, wall_s)
        self.failsafe.update(self, dt_s, wall_s)

    def _update_phases(self, dt_s: float) -> None:
        s = self.kin.state
        if not self.armed:
            return
        if self.mode == FlightMode.TAKEOFF and abs(s.z_m - self.target.z_m) < _TAKEOFF_REACHED_M:
            self.mode = FlightMode.HOLD
            self.target = Target(self.target.x_m, self.target.y_m, self.target.z_m, self.target.yaw_rad)
        elif self.mode == FlightMode.RTL:
            if self.rtl_phase == RtlPhase.CLIMB and s.z_m >= self.rtl_alt_m - _TAKEOFF_REACHED_M:
                self.rtl_phase = RtlPhase.RETURN
                self.target = Target(self.home.x_m, self.home.y_m, self.rtl_alt_m, s.yaw_rad)
            elif self.rtl_phase == RtlPhase.RETURN:
                at_home = math.hypot(s.x_m - self.home.x_m, s.y_m - self.home.y_m) < _HOME_REACHED_M
                if at_home and s.ground_speed_m_s < 0.3:
                    self.rtl_phase = RtlPhase.LAND
                    self.say(Severity.INFO, "RTL: land at destination")
        if self.in_air:
            self.flew_since_arm = True

    def _update_auto_disarm(self, dt_s: float) -> None:
        if not self.armed:
            return
        self.armed_for_s += dt_s
        resting = not (self.in_air or self.mode == FlightMode.TAKEOFF or self._throttle_high())
        self.on_ground_for_s = self.on_ground_for_s + dt_s if resting else 0.0
        if self.flew_since_arm:
            limit_s = self.params["COM_DISARM_LAND"]
            if limit_s > 0 and self.on_ground_for_s >= limit_s:
                self.say(Severity.INFO, "Landing detected")
                self.disarm(reason="auto disarm on land")
        else:
            limit_s = self.params["COM_DISARM_PRFLT"]
            if limit_s > 0 and self.on_ground_for_s >= limit_s:
                self.disarm(reason="auto preflight disarming")

    def _throttle_high(self) -> bool:
        """PX4's land detector calls a vehicle landed only at low throttle (MulticopterLandDetector: at most
        MPC_THR_MIN + LNDMC_LOW_T_THR, 0.3, of the way to MPC_THR_HOVER); only attitude offboard sets one here."""
        o = self.offboard.target
        if self.mode != FlightMode.OFFBOARD or o is None or o.attitude is None:
            return False
        low, hover = self.params["MPC_THR_MIN"], self.params["MPC_THR_HOVER"]
        return o.attitude[3] > low + (hover - low) * 0.3

    def on_gcs_heartbeat(self, wall_s: float) -> None:
        text = self.datalink.on_heartbeat(wall_s)
        if text is not None:
            self._texts.append(text)

    def on_offboard_setpoint(self, msg: SetPositionTargetLocalNed | SetAttitudeTarget, wall_s: float) -> None:
        refused = self.offboard.on_setpoint(msg, self.kin.state.yaw_rad, wall_s)
        if refused is not None:
            self.say(Severity.CRITICAL, refused)

    def follow_offboard(self) -> None:
        """Steer to the latest offboard setpoint (position; a velocity is tracked in setpoint())."""
        t = self.offboard.target
        if t is None:
            return
        s = self.kin.state
        yaw = t.yaw_rad if t.yaw_rad is not None else self.target.yaw_rad
        if t.position_m is not None:
            self.target = Target(*t.position_m, yaw)
        else:
            self.target = Target(s.x_m, s.y_m, s.z_m, yaw)

    # ----- physics --------------------------------------------------------------------------

    def limits(self) -> Limits:  # asked every tick; changes only with the mode, a speed or a parameter
        key = (self.mode, self.speed_override_m_s, self.xy_speed_m_s, self.params.version)
        if self._limits is None or self._limits[0] != key:
            cruise = self.speed_override_m_s if self.speed_override_m_s is not None else self.params["MPC_XY_CRUISE"]
            if self.xy_speed_m_s is not None:
                cruise = self.xy_speed_m_s
            self._limits = (key, mode_limits(self.params, self.mode, cruise))
        return self._limits[1]

    def setpoint(self) -> Setpoint | None:
        """Where to steer now; None means motors off (disarmed) or idling on the ground."""
        if not self.armed or self.motors_failed:
            return None
        t = self.target
        if (circle := orbit_setpoint(self)) is not None:
            return circle
        if (follow := follow_setpoint(self)) is not None:
            return follow
        if (sticks := stick_setpoint(self)) is not None:
            return Setpoint(t.x_m, t.y_m, t.z_m, None, self.limits(), velocity_m_s=sticks[0], yaw_rate_rad_s=sticks[1])
        mission_flying = self.mode == FlightMode.MISSION and self.nav.runner.state == MissionState.ACTIVE
        offboard = self.mode == FlightMode.OFFBOARD
        if not self.in_air and not (self.mode == FlightMode.TAKEOFF or offboard
                                    or (mission_flying and not self.mission_land)):
            return None
        if offboard and self.offboard.target is not None:
            o = self.offboard.target
            if o.attitude is not None:
                return Setpoint(t.x_m, t.y_m, t.z_m, o.attitude[2], self.limits(),
                                acceleration_m_s2=thrust_acceleration(*o.attitude, self.params["MPC_THR_HOVER"]))
            # A yaw rate without a yaw turns at that rate (PX4: yawspeed feed-forward, yaw NaN).
            turn = o.yaw_rad is None and o.yaw_rate_rad_s is not None
            return Setpoint(t.x_m, t.y_m, t.z_m, None if turn else t.yaw_rad, self.limits(),
                            velocity_m_s=o.velocity_m_s if o.position_m is None else None,
                            yaw_rate_rad_s=o.yaw_rate_rad_s if turn else None)
        land = self._landing
        if self.mode == FlightMode.RTL and self.rtl_phase == RtlPhase.LAND:
            t = Target(self.home.x_m, self.home.y_m, 0.0, t.yaw_rad)
        return Setpoint(t.x_m, t.y_m, t.z_m, t.yaw_rad, self.limits(), land=land)


_COMMAND_HANDLERS: dict[int, Callable[[Commander, Command], MavResult]] = {
    Cmd.COMPONENT_ARM_DISARM: Commander._cmd_arm_disarm,
    Cmd.NAV_TAKEOFF: Commander._cmd_takeoff,
    Cmd.NAV_LAND: Commander._cmd_land,
    Cmd.NAV_RETURN_TO_LAUNCH: Commander._cmd_rtl,
    Cmd.DO_SET_MODE: Commander._cmd_set_mode,
    Cmd.DO_CHANGE_SPEED: change_speed,
    Cmd.DO_REPOSITION: reposition,
    DO_SET_HOME: set_home,
    DO_SET_ACTUATOR: set_actuator,
    DO_ORBIT: start_orbit,
    PREFLIGHT_CALIBRATION: start_calibration,
}
