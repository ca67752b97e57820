"""PX4's geofence: uploaded inclusion / exclusion polygons and circles plus GF_MAX_HOR_DIST /
GF_MAX_VER_DIST around home, checked against the vehicle's position while it is armed.

Rules from PX4's navigator (src/modules/navigator/geofence.cpp): the vehicle is inside when no
inclusion area exists or it is inside at least one of them, and it is inside no exclusion area
(areas are a union, not an intersection); the max distance / altitude checks count from home and
are off at 0; their STATUSTEXTs ("Maximum distance from home reached (%.5f)", "Maximum altitude
above home reached (%.5f)") repeat at most every 5 s (GEOFENCE_RANGE_WARNING_LIMIT).
The reaction is GF_ACTION (0 none, 1 warning, 2 hold, 3 return, 4 terminate, 5 land), taken
once per breach, when the vehicle goes from inside to outside. The position checked is the
vehicle's own, as PX4 main's Navigator::geofence_breach_check() does ("we no longer predict
ahead of the vehicle"; GF_PREDICT is gone from main), so an exclusion polygon is breached when
the vehicle is in it, and GF_ACTION hold stops it there.
When a fence is loaded, PX4's Geofence::_updateFence() discards every area that home violates
(an inclusion area without it, an exclusion area holding it) with "Geofence invalid, doesn't
contain Home position", and, flying with GF_ACTION not 0, every area the current position
violates ("... doesn't contain current vehicle position"); the others stay active. The stub does
the same (`load(..., home_xy_m, current_xy_m)`); the uploaded items are kept as they are, so a
download reads back everything that was sent. Not emulated: GF_ALTMODE, GF_SOURCE and the fence
check of uploaded missions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

from ..wire.mission_messages import (
    FENCE_CIRCLE_EXCLUSION,
    FENCE_CIRCLE_INCLUSION,
    FENCE_POLYGON_EXCLUSION,
    FENCE_POLYGON_INCLUSION,
    MissionItem,
)
from .geo import GeoOrigin

RANGE_WARNING_INTERVAL_S = 5.0


class GfAction(IntEnum):
    NONE = 0
    WARN = 1
    HOLD = 2
    RETURN = 3
    TERMINATE = 4
    LAND = 5


@dataclass(frozen=True)
class _Polygon:
    inclusion: bool
    vertices: tuple[tuple[float, float], ...]  # local (east, north) metres

    def contains(self, x_m: float, y_m: float) -> bool:
        inside = False
        pts = self.vertices
        j = len(pts) - 1
        for i in range(len(pts)):
            xi, yi = pts[i]
            xj, yj = pts[j]
            if (yi > y_m) != (yj > y_m) and x_m < (xj - xi) * (y_m - yi) / (yj - yi) + xi:
                inside = not inside
            j = i
        return inside


@dataclass(frozen=True)
class _Circle:
    inclusion: bool
    x_m: float
    y_m: float
    radius_m: float

    def contains(self, x_m: float, y_m: float) -> bool:
        return math.hypot(x_m - self.x_m, y_m - self.y_m) <= self.radius_m


@dataclass(frozen=True)
class Breach:
    """What is violated now; `text` is the STATUSTEXT PX4 sends for it."""

    kind: str  # "distance", "altitude" or "fence"
    text: str


def build_areas(items: list[MissionItem], origin: GeoOrigin) -> list[_Polygon | _Circle]:
    areas: list[_Polygon | _Circle] = []
    i = 0
    while i < len(items):
        it = items[i]
        if it.command in (FENCE_POLYGON_INCLUSION, FENCE_POLYGON_EXCLUSION):
            n = max(int(it.p1), 1)
            run = items[i : i + n]
            vertices = tuple(origin.to_local(v.x * 1e-7, v.y * 1e-7, 0.0)[:2] for v in run)
            areas.append(_Polygon(it.command == FENCE_POLYGON_INCLUSION, vertices))
            i += n
            continue
        if it.command in (FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION):
            x_m, y_m, _ = origin.to_local(it.x * 1e-7, it.y * 1e-7, 0.0)
            areas.append(_Circle(it.command == FENCE_CIRCLE_INCLUSION, x_m, y_m, it.p1))
        i += 1
    return areas


def _passes(area: _Polygon | _Circle, xy_m: tuple[float, float]) -> bool:
    """PX4's checkPointAgainstPolygonCircle: inside an inclusion area, outside an exclusion one."""
    return area.contains(*xy_m) == area.inclusion


class Geofence:
    def __init__(self, origin: GeoOrigin) -> None:
        self.origin = origin
        self.areas: list[_Polygon | _Circle] = []
        self._store_version = -1
        self.breached = False
        self._last_range_warning_s: float | None = None
        self.rejected: list[str] = []  # STATUSTEXTs of discarded areas, for the commander to send
        self.breaches = 0  # how many times the vehicle went from inside to outside (tests read it)

    def load(self, items: list[MissionItem], version: int, home_xy_m: tuple[float, float] | None = None,
             current_xy_m: tuple[float, float] | None = None) -> None:
        """Pick up a new upload; `home_xy_m` and (flying with a GF_ACTION) `current_xy_m` are the
        points every area must pass, or it is discarded (PX4's load-time checks)."""
        if version == self._store_version:
            return
        self._store_version = version
        self.areas = []
        for area in build_areas(items, self.origin):
            if home_xy_m is not None and not _passes(area, home_xy_m):
                self.rejected.append("Geofence invalid, doesn't contain Home position")
            elif current_xy_m is not None and not _passes(area, current_xy_m):
                self.rejected.append("Geofence invalid, doesn't contain current vehicle position")
            else:
                self.areas.append(area)

    def inside_areas(self, x_m: float, y_m: float) -> bool:
        inclusions = [a for a in self.areas if a.inclusion]
        if inclusions and not any(a.contains(x_m, y_m) for a in inclusions):
            return False
        return not any(a.contains(x_m, y_m) for a in self.areas if not a.inclusion)

    def check(self, pos_m: tuple[float, float, float], home_m: tuple[float, float, float],
              max_hor_m: float, max_ver_m: float) -> Breach | None:
        """The first thing violated at `pos_m` (local east, north, up), or None."""
        x_m, y_m, z_m = pos_m
        if max_hor_m > 0 and math.hypot(x_m - home_m[0], y_m - home_m[1]) > max_hor_m:
            return Breach("distance", f"Maximum distance from home reached ({max_hor_m:.5f})")
        if max_ver_m > 0 and z_m - home_m[2] > max_ver_m:
            return Breach("altitude", f"Maximum altitude above home reached ({max_ver_m:.5f})")
        if self.areas and not self.inside_areas(x_m, y_m):
            return Breach("fence", "Geofence violation")
        return None

    def update(self, breach: Breach | None, sim_s: float) -> tuple[bool, str | None]:
        """(newly breached, text to send now) for this tick's check result."""
        if breach is None:
            self.breached = False
            return False, None
        new = not self.breached
        self.breached = True
        self.breaches += new
        text: str | None = None
        last = self._last_range_warning_s
        if new or last is None or sim_s - last > RANGE_WARNING_INTERVAL_S:
            text = breach.text
            self._last_range_warning_s = sim_s
        return new, text
