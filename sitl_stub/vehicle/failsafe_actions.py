"""The commander's failsafe reactions: data-link loss, battery, GPS loss, offboard signal loss.

`failsafe.py` detects conditions; this module's `Failsafe`, which owns the failsafes' state (the
link monitor, the battery level warned of, the GPS failsafe, the reaction waiting out its hold),
decides what the vehicle does, as PX4's failsafe framework does
(src/modules/commander/failsafe/failsafe.cpp and framework.cpp, PX4 main 2026):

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
    """What the failsafes read of the flight and may do to it (the failsafes' own state is
    theirs: `Failsafe`)."""

    battery: Battery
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


class Failsafe:
    """The commander's failsafes with the state they own: the data-link monitor, the battery
    level last warned of, whether the GPS failsafe is active, and the reaction waiting out PX4's
    hold delay. The commander calls `update` once a step and `cancel` when the user (a mode
    change, a disarm) takes over; it reads `datalink` and `battery_level` for arming and
    telemetry."""

    def __init__(self) -> None:
        self.datalink = DataLinkMonitor()
        self.battery_level = BatteryLevel.OK
        self.gps_lost = False
        self.pending = Reaction.NONE
        self.pending_for_s = 0.0
        self.pending_on_ground = False  # the pending reaction also runs on the ground (data link)

    def update(self, c: FailsafeFlight, dt_s: float, wall_s: float) -> None:
        """One step of the data-link, battery and GPS failsafes, then the pending reaction."""
        self.update_datalink(c, wall_s)
        self.update_battery(c)
        self.update_gps(c)
        self.update_pending(c, dt_s)

    def cancel(self) -> None:
        """The pending reaction is dropped (the user took over, or the vehicle disarmed)."""
        self.pending = Reaction.NONE

    def update_datalink(self, c: FailsafeFlight, wall_s: float) -> None:
        text = self.datalink.check(wall_s, c.params["COM_DL_LOSS_T"])
        if text is None:
            return
        c.tell(text)
        self.on_link_lost_and_armed(c)

    def on_link_lost_and_armed(self, c: FailsafeFlight) -> None:
        """The link-loss reaction, unless PX4 ignores the loss in this state."""
        if self.datalink.lost and not _dll_ignored(c):
            self.react(c, LINK_LOSS_REACTIONS.get(int(c.params["NAV_DLL_ACT"]), Reaction.NONE), on_ground=True)

    def update_battery(self, c: FailsafeFlight) -> None:
        p = c.params
        level = battery_level(c.battery.remaining, p["BAT_LOW_THR"], p["BAT_CRIT_THR"], p["BAT_EMERGEN_THR"])
        if level == self.battery_level:
            return
        rising = level > self.battery_level
        self.battery_level = level
        if not rising:
            return
        c.tell(BATTERY_TEXTS[level])
        self.react(c, battery_reaction(level, int(p["COM_LOW_BAT_ACT"])))

    def update_gps(self, c: FailsafeFlight) -> None:
        lost = not c.gps_ok
        if lost and not self.gps_lost:
            self.gps_lost = True
            c.say(Severity.CRITICAL, "Failsafe activated: no global position")
            if c.armed and c.in_air and c.mode != FlightMode.LAND:
                c.cancel_pending()
                c.enter_land()
        elif not lost and self.gps_lost:
            self.gps_lost = False
            c.say(Severity.INFO, "Global position regained")

    def react(self, c: FailsafeFlight, reaction: Reaction, on_ground: bool = False) -> None:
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
        self.pending = reaction
        self.pending_for_s = 0.0
        self.pending_on_ground = on_ground

    def update_pending(self, c: FailsafeFlight, dt_s: float) -> None:
        if self.pending == Reaction.NONE:
            return
        self.pending_for_s += dt_s
        if self.pending_for_s < c.params["COM_FAIL_ACT_T"]:
            return
        reaction, self.pending = self.pending, Reaction.NONE
        if c.armed and (c.in_air or self.pending_on_ground):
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
