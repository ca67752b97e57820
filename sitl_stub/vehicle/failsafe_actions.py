"""The commander's failsafe reactions: data-link loss, battery, GPS loss, offboard signal loss.

`failsafe.py` detects conditions; this module decides what the vehicle does, as PX4's failsafe
framework does (src/modules/commander/failsafe/failsafe.cpp and framework.cpp, PX4 main 2026):

- Data link (NAV_DLL_ACT): 0 disabled, 1 Hold, 2 Return, 3 Land, 5 Terminate, 6 Disarm; 4 (and
  any other value) is no action (PX4's switch default). Only while armed, in the air *and on the
  ground* (failsafe.cpp ignores the loss only when disarmed, in LAND and in the modes
  COM_DLL_EXCEPT names: bit 0 Mission, bit 1 auto modes: Hold / Takeoff / Land / RTL, bit 2
  Offboard); on the ground the action is the mode (Hold, Return and Land stay put: PX4's RTL does
  not climb from the ground either) or the disarm. Armed while the link is already lost (forced),
  the action follows at once, as the condition holds on PX4's first armed update.
- Disarmed, a lost link blocks arming (rcAndDataLinkCheck.cpp: "No connection to the ground control
  station", when NAV_DLL_ACT > 0 or there is no manual control, i.e. always unless COM_RC_IN_MODE 4;
  the check reads the sticks, so it is `manual_control.link_blocks_arming`).
- Return and Land (data link, battery) first hold for COM_FAIL_ACT_T ("Failsafe activated:
  entering Hold for N seconds"; with COM_FAIL_ACT_T <= 0.1 s at once, "Failsafe activated").
  Hold, Terminate and Disarm are never delayed. Already in RTL, a Return only warns.
- The data-link action clears on a mode change or disarm (ClearCondition::OnModeChangeOrDisarm),
  not when the link comes back: a regained link during the hold still ends in the action, and the
  vehicle stays in it until the user changes mode.
- Offboard loss: see `offboard.py` (immediate fallback, back to OFFBOARD when setpoints resume).
"""

from __future__ import annotations

from typing import Protocol

from ..wire.messages import StatusText
from ..wire.modes import FlightMode, Severity
from .battery import Battery
from .failsafe import BATTERY_TEXTS, BatteryLevel, DataLinkMonitor, Reaction, battery_level, battery_reaction
from .flight import Flight
from .offboard import LINK_LOSS_REACTIONS, OffboardSignal, offboard_loss_reaction

_DELAY_MIN_S = 0.1  # PX4 framework.cpp: the hold delay applies only when COM_FAIL_ACT_T > 0.1 s
_DLL_EXCEPT_MISSION = 1
_DLL_EXCEPT_AUTO = 2
_DLL_EXCEPT_OFFBOARD = 4
_AUTO_MODES = (FlightMode.HOLD, FlightMode.TAKEOFF, FlightMode.LAND, FlightMode.RTL)


class FailsafeFlight(Flight, Protocol):
    """The flight state with the monitors and the pending reaction these failsafes own."""

    battery: Battery
    battery_level: BatteryLevel
    datalink: DataLinkMonitor
    gps_failsafe: bool
    pending_reaction: Reaction
    pending_for_s: float
    pending_on_ground: bool
    offboard: OffboardSignal
    offboard_fallback_mode: FlightMode | None

    def tell(self, text: StatusText) -> None: ...

    def follow_offboard(self) -> None: ...


def _dll_ignored(c: FailsafeFlight) -> bool:
    if not c.armed or c.mode == FlightMode.LAND:
        return True
    mask = int(c.params["COM_DLL_EXCEPT"])
    return bool((mask & _DLL_EXCEPT_MISSION and c.mode == FlightMode.MISSION)
                or (mask & _DLL_EXCEPT_AUTO and c.mode in _AUTO_MODES)
                or (mask & _DLL_EXCEPT_OFFBOARD and c.mode == FlightMode.OFFBOARD))


def update_datalink(c: FailsafeFlight, wall_s: float) -> None:
    text = c.datalink.check(wall_s, c.params["COM_DL_LOSS_T"])
    if text is None:
        return
    c.tell(text)
    on_link_lost_and_armed(c)


def on_link_lost_and_armed(c: FailsafeFlight) -> None:
    """The link-loss reaction, unless PX4 ignores the loss in this state."""
    if c.datalink.lost and not _dll_ignored(c):
        react(c, LINK_LOSS_REACTIONS.get(int(c.params["NAV_DLL_ACT"]), Reaction.NONE), on_ground=True)


def update_battery(c: FailsafeFlight) -> None:
    p = c.params
    level = battery_level(c.battery.remaining, p["BAT_LOW_THR"], p["BAT_CRIT_THR"], p["BAT_EMERGEN_THR"])
    if level == c.battery_level:
        return
    rising = level > c.battery_level
    c.battery_level = level
    if not rising:
        return
    c.tell(BATTERY_TEXTS[level])
    react(c, battery_reaction(level, int(p["COM_LOW_BAT_ACT"])))


def update_gps(c: FailsafeFlight) -> None:
    lost = not c.gps_ok
    if lost and not c.gps_failsafe:
        c.gps_failsafe = True
        c.say(Severity.CRITICAL, "Failsafe activated: no global position")
        if c.armed and c.in_air and c.mode != FlightMode.LAND:
            c.cancel_pending()
            c.enter_land()
    elif not lost and c.gps_failsafe:
        c.gps_failsafe = False
        c.say(Severity.INFO, "Global position regained")


def react(c: FailsafeFlight, reaction: Reaction, on_ground: bool = False) -> None:
    """Start a failsafe reaction (armed; in the air unless `on_ground`), with PX4's hold delay
    where it applies."""
    if reaction == Reaction.NONE or not c.armed or not (c.in_air or on_ground):
        return
    if c.mode == FlightMode.LAND and reaction in (Reaction.LAND, Reaction.RETURN, Reaction.HOLD):
        return
    if reaction == Reaction.RETURN and c.mode == FlightMode.RTL:
        return  # framework.cpp: already in RTL, do not hold and restart it
    if reaction in (Reaction.TERMINATE, Reaction.DISARM, Reaction.HOLD):
        c.say(Severity.CRITICAL, "Failsafe activated")
        execute(c, reaction)
        return
    delay_s = c.params["COM_FAIL_ACT_T"]
    if delay_s <= _DELAY_MIN_S:
        c.say(Severity.CRITICAL, "Failsafe activated")
        execute(c, reaction)
        return
    c.say(Severity.CRITICAL, f"Failsafe activated: entering Hold for {round(delay_s):d} seconds")
    c.enter_hold()
    c.pending_reaction = reaction
    c.pending_for_s = 0.0
    c.pending_on_ground = on_ground


def update_pending(c: FailsafeFlight, dt_s: float) -> None:
    if c.pending_reaction == Reaction.NONE:
        return
    c.pending_for_s += dt_s
    if c.pending_for_s < c.params["COM_FAIL_ACT_T"]:
        return
    reaction, c.pending_reaction = c.pending_reaction, Reaction.NONE
    if c.armed and (c.in_air or c.pending_on_ground):
        execute(c, reaction)


def execute(c: FailsafeFlight, reaction: Reaction) -> None:
    c.cancel_pending()
    if reaction == Reaction.HOLD:
        c.enter_hold()
    elif reaction == Reaction.RETURN:
        c.enter_rtl()
    elif reaction == Reaction.LAND:
        c.enter_land()
    elif reaction == Reaction.TERMINATE:
        c.say(Severity.EMERGENCY, "Flight termination active")
        c.disarm(forced=True, reason="flight termination")
    elif reaction == Reaction.DISARM:
        c.disarm(forced=True, reason="failsafe lockdown")


def update_offboard(c: FailsafeFlight, wall_s: float) -> None:
    """OFFBOARD: follow the stream; on loss fall back at once; on resumption return to OFFBOARD."""
    available = c.offboard.available(wall_s, c.params["COM_OF_LOSS_T"]) and c.gps_ok
    if c.mode == FlightMode.OFFBOARD:
        if available:
            c.follow_offboard()
            return
        c.offboard_fallback_mode = None
        reaction = offboard_loss_reaction(int(c.params["COM_OBL_RC_ACT"]), int(c.params["NAV_RCL_ACT"]))
        c.say(Severity.CRITICAL, "Failsafe activated: offboard signal lost")
        if reaction == Reaction.NONE or not c.armed:
            c.enter_hold()  # nothing to fly: hold where it is
        else:
            execute(c, reaction)
        if c.armed and c.mode != FlightMode.OFFBOARD:
            c.offboard_fallback_mode = c.mode
        return
    if c.offboard_fallback_mode is not None:
        if c.mode != c.offboard_fallback_mode or not c.armed:
            c.offboard_fallback_mode = None  # the user (or another failsafe) took over
        elif available:
            c.offboard_fallback_mode = None
            c.mode = FlightMode.OFFBOARD
            c.follow_offboard()
