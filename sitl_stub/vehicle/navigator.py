"""The commander's link to MISSION mode and the geofence: what the commander asks each tick.

Kept apart from `commander.py` so each module holds one idea: the commander owns modes and
failsafes, `mission_exec.py` walks the mission, `geofence.py` tells inside from outside; this
module holds the two for one vehicle, the GF_ACTION reaction table, and the per-tick mission and
geofence updates the commander runs (`update_mission`, `update_geofence`).
"""

from __future__ import annotations

import math
from typing import Protocol

from ..wire.mission_messages import MissionCurrent, MissionType
from ..wire.modes import FlightMode, Severity
from .failsafe import Reaction
from .flight import Flight, Target
from .geo import GeoOrigin
from .geofence import Breach, Geofence, GfAction
from .mission_exec import MissionRunner, MissionState
from .mission_store import MissionStore

_NO_MISSION_TOTAL = 0xFFFF  # PX4 sends UINT16_MAX as MISSION_CURRENT.total when no mission is stored

GF_REACTIONS: dict[GfAction, Reaction] = {
    GfAction.NONE: Reaction.NONE,
    GfAction.WARN: Reaction.NONE,
    GfAction.HOLD: Reaction.HOLD,
    GfAction.RETURN: Reaction.RETURN,
    GfAction.LAND: Reaction.LAND,
}


class Navigator:
    def __init__(self, origin: GeoOrigin) -> None:
        self.store = MissionStore()
        self.runner = MissionRunner(origin)
        self.geofence = Geofence(origin)
        self._synced_version = -1

    def pending(self) -> bool:
        """An upload not picked up yet (sync does nothing otherwise: both loads go by the version)."""
        return self.store.version != self._synced_version

    def sync(self, fence_refs: tuple[tuple[float, float], tuple[float, float] | None] | None = None) -> bool:
        """Pick up uploads; True if the mission changed. `fence_refs`: (home, current position or
        None) that a new fence's areas must pass (fence_refs below)."""
        home, current = fence_refs if fence_refs is not None else (None, None)
        self._synced_version = self.store.version
        self.geofence.load(self.store.lists[MissionType.FENCE], self.store.version, home, current)
        return self.runner.load(self.store.lists[MissionType.MISSION], self.store.version)

    def check_fence(self, pos_m: tuple[float, float, float], home_m: tuple[float, float, float],
                    max_hor_m: float, max_ver_m: float, sim_s: float) -> tuple[Breach | None, bool, str | None]:
        breach = self.geofence.check(pos_m, home_m, max_hor_m, max_ver_m)
        new, text = self.geofence.update(breach, sim_s)
        return breach, new, text

    def mission_current(self, mode: FlightMode) -> MissionCurrent:
        """MISSION_CURRENT as PX4 main's MavlinkMissionManager::send_mission_current() fills it:
        seq always inside the list, total UINT16_MAX without a mission, mission_state from
        get_mission_state(), mission_mode left 0 (PX4 does not set it)."""
        r = self.runner
        total = len(r.items)
        return MissionCurrent(min(r.current, max(0, total - 1)), total if total else _NO_MISSION_TOTAL,
                              int(self._mission_state(mode)), 0, self.store.opaque_id(MissionType.MISSION),
                              self.store.opaque_id(MissionType.FENCE), self.store.opaque_id(MissionType.RALLY))

    def _mission_state(self, mode: FlightMode) -> MissionState:
        # get_mission_state(): UNKNOWN without a mission; NOT_STARTED until an item was reached;
        # COMPLETE once finished; otherwise ACTIVE in MISSION, PAUSED in HOLD (AUTO_LOITER),
        # UNKNOWN in any other mode (an RTL the mission handed over to, for one).
        r = self.runner
        if not r.items:
            return MissionState.UNKNOWN
        if not r.reached_any:
            return MissionState.NOT_STARTED
        if r.state == MissionState.COMPLETE:
            return MissionState.COMPLETE
        if mode == FlightMode.MISSION:
            return MissionState.ACTIVE
        if mode == FlightMode.HOLD:
            return MissionState.PAUSED
        return MissionState.UNKNOWN


class MissionFlight(Flight, Protocol):
    """The flight state with the mission and fence it flies by."""

    nav: Navigator
    mission_land: bool  # the current mission item is a NAV_LAND descent
    xy_speed_m_s: float | None
    sim_s: float


def fence_refs(c: MissionFlight) -> tuple[tuple[float, float], tuple[float, float] | None]:
    """(home, the current position when flying with a GF_ACTION): what a new fence's areas must
    pass (PX4's checkHomeRequirementsForGeofence / checkCurrentPositionRequirementsForGeofence)."""
    s = c.kin.state
    flying = c.in_air and int(c.params["GF_ACTION"]) != 0
    return (c.home.x_m, c.home.y_m), ((s.x_m, s.y_m) if flying else None)


def update_mission(c: MissionFlight, dt_s: float) -> None:
    """MISSION mode for one tick: pick up uploads, step the runner, steer to its target."""
    runner = c.nav.runner
    if c.nav.pending() and c.nav.sync(fence_refs(c)) and c.mode == FlightMode.MISSION and c.armed:
        runner.start(on_ground=not c.in_air)  # a new upload restarts the mission at item 0
    if c.mode != FlightMode.MISSION:
        runner.pause()
        c.mission_land = False
        return
    if not c.armed or runner.state != MissionState.ACTIVE:
        return
    s, p = c.kin.state, c.params
    if c.mission_land and not c.in_air:
        runner.landed()
        c.mission_land = False
        return
    step = runner.step((s.x_m, s.y_m, s.z_m), c.home.z_m, dt_s, p["NAV_ACC_RAD"], p["NAV_MC_ALT_RAD"],
                       p["MIS_TAKEOFF_ALT"])
    if step.rtl:
        c.mission_land = False
        c.enter_rtl()
        return
    c.mission_land = step.land
    c.xy_speed_m_s = step.speed_m_s
    yaw = c.target.yaw_rad
    dx, dy = step.x_m - s.x_m, step.y_m - s.y_m
    if math.hypot(dx, dy) > 1.0:
        yaw = math.atan2(dx, dy)  # PX4 multicopters point their nose along the leg in missions
    c.target = Target(step.x_m, step.y_m, step.z_m, yaw)


def update_geofence(c: MissionFlight) -> None:
    """Check the fence while armed in the air; react once per breach (GF_ACTION)."""
    while c.nav.geofence.rejected:
        c.say(Severity.CRITICAL, c.nav.geofence.rejected.pop(0))
    if not (c.armed and c.in_air):
        c.nav.geofence.breached = False
        return
    s, h, p = c.kin.state, c.home, c.params
    breach, new, text = c.nav.check_fence((s.x_m, s.y_m, s.z_m), (h.x_m, h.y_m, h.z_m), p["GF_MAX_HOR_DIST"],
                                          p["GF_MAX_VER_DIST"], c.sim_s)
    action = GfAction(int(p["GF_ACTION"]))
    if text is not None and action != GfAction.NONE:
        c.say(Severity.CRITICAL, text)
    if not new or breach is None:
        return
    if action == GfAction.TERMINATE:
        c.say(Severity.EMERGENCY, "Flight termination active")
        c.disarm(forced=True, reason="flight termination")
        return
    reaction = GF_REACTIONS[action]
    if reaction == Reaction.HOLD:
        c.cancel_pending()
        c.enter_hold()
    elif reaction == Reaction.RETURN and c.mode != FlightMode.RTL:
        c.cancel_pending()
        c.enter_rtl()
    elif reaction == Reaction.LAND and c.mode != FlightMode.LAND:
        c.cancel_pending()
        c.enter_land()
