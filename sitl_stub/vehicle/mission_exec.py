"""MISSION mode: walks the uploaded mission item by item and tells the commander where to fly.

Rules from PX4's navigator (mission.cpp, mission_block.cpp, as of v1.14): a position item is
reached within its acceptance radius (param2, else NAV_ACC_RAD) horizontally and NAV_MC_ALT_RAD
vertically, then its hold time (param1 of NAV_WAYPOINT / NAV_LOITER_TIME) runs; an item with
autocontinue 0 is held after it is reached; NAV_LOITER_UNLIM is held for good; NAV_TAKEOFF climbs
at the current position; NAV_LAND lands at its position (the vehicle disarms on touchdown);
NAV_RETURN_TO_LAUNCH switches to RTL with the current item left at the RTL item and no
MISSION_ITEM_REACHED for it (MAVSDK's mission plugin counts on that: its "mission finished" test
adds one for an RTL it appended); DO_CHANGE_SPEED changes the cruise speed; DO_JUMP repeats.
Started on the ground, the vehicle first climbs vertically to the first item's altitude (at least
MIS_TAKEOFF_ALT). After the last item a multicopter loiters there, still in MISSION mode. Every
reached item is reported with MISSION_ITEM_REACHED; the current one with MISSION_CURRENT.
Not emulated: the mission feasibility checks, VTOL items, ROI / gimbal / camera items (accepted
and skipped), terrain frames (taken as relative to home), MIS_YAW_* heading waits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

from ..wire.mission_messages import FRAME_GLOBAL, MissionItem
from .geo import GeoOrigin

NAV_WAYPOINT = 16
NAV_LOITER_UNLIM = 17
NAV_LOITER_TURNS = 18
NAV_LOITER_TIME = 19
NAV_RETURN_TO_LAUNCH = 20
NAV_LAND = 21
NAV_TAKEOFF = 22
NAV_LOITER_TO_ALT = 31
DO_JUMP = 177
DO_CHANGE_SPEED = 178
_POSITION_ITEMS = (NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TURNS, NAV_LOITER_TIME, NAV_LAND, NAV_TAKEOFF,
                   NAV_LOITER_TO_ALT)


class MissionState(IntEnum):
    """MISSION_STATE, as MISSION_CURRENT reports it."""

    UNKNOWN = 0
    NO_MISSION = 1
    NOT_STARTED = 2
    ACTIVE = 3
    PAUSED = 4
    COMPLETE = 5


@dataclass(frozen=True)
class Step:
    """What the commander should do now. `x_m, y_m, z_m` local (east, north, up)."""

    x_m: float
    y_m: float
    z_m: float
    land: bool = False
    rtl: bool = False
    speed_m_s: float | None = None


class MissionRunner:
    def __init__(self, origin: GeoOrigin) -> None:
        self.origin = origin
        self.items: list[MissionItem] = []
        self.current = 0
        self.state = MissionState.NO_MISSION
        self._version = -1
        self._hold_s = 0.0
        self._arrived = False
        self._climb_first = False
        self._jumps_done: dict[int, int] = {}
        self._reached: list[int] = []
        self._speed_m_s: float | None = None
        self._hold_xyz: tuple[float, float, float] | None = None
        self._last_target: tuple[float, float, float] | None = None
        self._reported = False
        self.reached_any = False  # PX4's mission_result.seq_reached >= 0

    # ----- the list -------------------------------------------------------------------------

    def load(self, items: list[MissionItem], version: int) -> bool:
        """Take a new list (True if it changed): the mission restarts at item 0, as after a PX4 upload."""
        if version == self._version:
            return False
        self._version = version
        self.items = list(items)
        self.current = 0
        self._reset_item()
        self._jumps_done = {}
        self.reached_any = False
        self.state = MissionState.NOT_STARTED if self.items else MissionState.NO_MISSION
        return True

    @property
    def has_mission(self) -> bool:
        return bool(self.items)

    def set_current(self, seq: int) -> bool:
        if not 0 <= seq < len(self.items):
            return False
        self.current = seq
        self._reset_item()
        if self.state == MissionState.COMPLETE:
            self.state = MissionState.PAUSED
        return True

    def take_reached(self) -> list[int]:
        reached, self._reached = self._reached, []
        return reached

    # ----- running --------------------------------------------------------------------------

    def start(self, on_ground: bool) -> None:
        if self.state == MissionState.COMPLETE:
            self.current = 0
            self._jumps_done = {}
            self.reached_any = False
        self._reset_item()
        self._climb_first = on_ground
        self.state = MissionState.ACTIVE

    def pause(self) -> None:
        if self.state == MissionState.ACTIVE:
            self.state = MissionState.PAUSED

    def _reset_item(self) -> None:
        self._hold_s = 0.0
        self._arrived = False
        self._hold_xyz = None
        self._reported = False

    def _item_xyz(self, it: MissionItem, here: tuple[float, float, float],
                  home_z_m: float) -> tuple[float, float, float]:
        if it.x == 0 and it.y == 0:
            x_m, y_m = here[0], here[1]  # no position: here (PX4 takes 0/0 as "current position")
        else:
            x_m, y_m, _ = self.origin.to_local(it.x * 1e-7, it.y * 1e-7, 0.0)
        if not math.isfinite(it.z):
            z_m = here[2]
        elif it.frame in FRAME_GLOBAL:
            z_m = it.z - self.origin.alt_amsl_m
        else:
            z_m = it.z + home_z_m
        return x_m, y_m, z_m

    def step(self, here: tuple[float, float, float], home_z_m: float, dt_s: float, acc_rad_m: float,
             alt_rad_m: float, takeoff_alt_m: float) -> Step:
        """Advance by dt_s at position `here`; the step to take. Only while ACTIVE."""
        for _ in range(len(self.items) + 1):  # non-position items are done in the same tick
            if self.current >= len(self.items):
                self.state = MissionState.COMPLETE
                self.current = max(0, len(self.items) - 1)
                x, y, z = self._last_target or here  # loiter at the last item, not where it counted as reached
                return Step(x, y, z, speed_m_s=self._speed_m_s)
            it = self.items[self.current]
            if it.command == DO_CHANGE_SPEED:
                if math.isfinite(it.p2) and it.p2 > 0:
                    self._speed_m_s = it.p2
                self._done()
                continue
            if it.command == DO_JUMP:
                target, repeat = int(it.p1), int(it.p2)
                done = self._jumps_done.get(self.current, 0)
                if 0 <= target < len(self.items) and (repeat < 0 or done < repeat):
                    self._jumps_done[self.current] = done + 1
                    self._reach(self.current)
                    self.current = target
                    self._reset_item()
                else:
                    self._done()
                continue
            if it.command == NAV_RETURN_TO_LAUNCH:
                # PX4 hands over to RTL mode and leaves the current item where it is: MISSION_CURRENT
                # never names a seq past the list (mavlink_mission.cpp refuses "wp index out of bounds").
                self._reset_item()
                return Step(*here, rtl=True)
            if it.command not in _POSITION_ITEMS:
                self._done()
                continue
            return self._position_step(it, here, home_z_m, dt_s, acc_rad_m, alt_rad_m, takeoff_alt_m)
        return Step(*here)

    def _position_step(self, it: MissionItem, here: tuple[float, float, float], home_z_m: float, dt_s: float,
                       acc_rad_m: float, alt_rad_m: float, takeoff_alt_m: float) -> Step:
        x, y, z = self._item_xyz(it, here, home_z_m)
        if it.command == NAV_TAKEOFF:
            x, y = self._hold_xyz[:2] if self._hold_xyz else here[:2]
            z = max(z, home_z_m + takeoff_alt_m)
        self._hold_xyz = (x, y, z)
        self._last_target = (x, y, z)
        if self._climb_first:
            climb_z = max(z, home_z_m + takeoff_alt_m)
            if here[2] < climb_z - alt_rad_m:
                return Step(here[0], here[1], climb_z, speed_m_s=self._speed_m_s)
            self._climb_first = False
        if it.command == NAV_LAND:
            if math.hypot(x - here[0], y - here[1]) > acc_rad_m and not self._arrived:
                return Step(x, y, here[2], speed_m_s=self._speed_m_s)
            self._arrived = True
            return Step(x, y, 0.0, land=True, speed_m_s=self._speed_m_s)
        radius_m = it.p2 if it.command == NAV_WAYPOINT and math.isfinite(it.p2) and it.p2 > 0 else acc_rad_m
        if not self._arrived:
            if math.hypot(x - here[0], y - here[1]) <= radius_m and abs(z - here[2]) <= alt_rad_m:
                self._arrived = True
            else:
                return Step(x, y, z, speed_m_s=self._speed_m_s)
        hold_s = it.p1 if it.command in (NAV_WAYPOINT, NAV_LOITER_TIME) and math.isfinite(it.p1) else 0.0
        if it.command == NAV_LOITER_UNLIM:
            self._report_once()
            return Step(x, y, z, speed_m_s=self._speed_m_s)
        self._hold_s += dt_s
        if self._hold_s < hold_s:
            return Step(x, y, z, speed_m_s=self._speed_m_s)
        if not it.autocontinue:
            self._report_once()
            return Step(x, y, z, speed_m_s=self._speed_m_s)
        self._done()
        nxt = self.current < len(self.items)
        return Step(x, y, z, speed_m_s=self._speed_m_s) if not nxt else self.step(
            here, home_z_m, 0.0, acc_rad_m, alt_rad_m, takeoff_alt_m)

    def landed(self) -> None:
        """The NAV_LAND item touched down."""
        if self.state == MissionState.ACTIVE and self.current < len(self.items):
            if self.items[self.current].command == NAV_LAND:
                self._done()
                self.state = MissionState.COMPLETE
                self.current = max(0, len(self.items) - 1)

    def _report_once(self) -> None:
        if not self._reported:
            self._reported = True
            self._reach(self.current)

    def _reach(self, seq: int) -> None:
        self._reached.append(seq)
        self.reached_any = True

    def _done(self) -> None:
        self._reach(self.current)
        self.current += 1
        self._reset_item()
