"""What each vehicle is told to do on its own, should the controller or its link be gone.

Before take-off every vehicle gets (and is read back, so a silently ignored write is caught):
- an inclusion fence: the mission area's bounding rectangle plus `flight.geofence_margin_m`,
  as a polygon in WGS84, and the PX4 limits GF_MAX_VER_DIST (the top of the flight,
  `flight.max_altitude_m` above home) and GF_MAX_HOR_DIST (the fence's farthest corner from
  the base, plus the margin), with GF_ACTION (warn, hold, return, land) on a breach;
- in the same fence mission, an exclusion polygon per obstacle that no layer may fly over (a box
  or polygon of unknown height, or whose top is within `flight.obstacle_clearance_m` of the
  highest layer: the router's own rule, `core.route`), so a vehicle the controller no longer
  steers still keeps out of the buildings. Each is the obstacle shrunk by
  `flight.arrive_tolerance_m` (`no_fly_polygons`): routes run along walls and through corners,
  and a waypoint counts as reached within that tolerance, so a legal flight cuts a corner up to
  that far into the footprint; every point of it stays closer than the tolerance to the outside,
  which the shrunk polygon never holds. A vehicle entering it is in a building by more than
  that. PX4's fence holds at most FENCE_ITEMS_MAX vertices: obstacles beyond that (in mission
  order) are left out and counted;
- the data-link-loss failsafe: with no ground-station heartbeat for COM_DL_LOSS_T seconds,
  NAV_DLL_ACT (hold, return, land).
Parameter values follow PX4's parameter reference (GF_ACTION 1 warning, 2 hold, 3 return,
5 land; NAV_DLL_ACT 1 hold, 2 return, 3 land; COM_DL_LOSS_T an integer number of seconds).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import shapely

from ...core.geo import LocalFrame
from ...core.geometry import Box, blocks_layer
from ...core.polygons import PolygonObstacle

__all__ = ["SafetyPlan", "safety_plan", "readback_problems", "no_fly_polygons", "homes_in_no_fly", "GF_ACTION",
           "NAV_DLL_ACT", "FENCE_ITEMS_MAX"]

XY = tuple[float, float]
# PX4's fence storage: DM_KEY_FENCE_POINTS_MAX - 1 items (MavlinkMissionManager refuses more)
FENCE_ITEMS_MAX = 63

GF_ACTION = {"warn": 1, "hold": 2, "rtl": 3, "land": 5}
NAV_DLL_ACT = {"hold": 1, "rtl": 2, "land": 3}


@dataclass(frozen=True)
class SafetyPlan:
    params: tuple[tuple[str, int | float], ...]  # (name, value); ints are INT32 parameters
    fence: tuple[tuple[float, float], ...]  # inclusion polygon (lat_deg, lon_deg); empty: none
    exclusions: tuple[tuple[tuple[float, float], ...], ...] = ()  # no-fly polygons (lat_deg, lon_deg)
    left_out: int = 0  # no-fly polygons that did not fit in the fence


def no_fly_polygons(boxes: Sequence[Box], polygons: Sequence[PolygonObstacle], *, top_layer_alt_m: float,
                    clearance_m: float, inset_m: float) -> list[tuple[XY, ...]]:
    """The footprints (local metres, counter-clockwise) of the obstacles every layer must go
    round, each shrunk by `inset_m`; one too thin to keep anything is left out."""
    out: list[tuple[XY, ...]] = []
    shapes = [shapely.box(b.x_m, b.y_m, b.x_max_m, b.y_max_m) for b in boxes
              if blocks_layer(b, top_layer_alt_m, clearance_m)]
    shapes += [shapely.Polygon(p.vertices) for p in polygons
               if p.top_m is None or p.top_m > top_layer_alt_m - clearance_m]
    for shape in shapes:
        # mitre joins: a shrunk rectangle stays a rectangle; round ones would add vertices at
        # reflex corners, where a mitre point lies farther than inset_m from the outside anyway
        inner = shape.buffer(-inset_m, join_style="mitre") if inset_m > 0 else shape
        parts = list(getattr(inner, "geoms", [inner]))
        for part in parts:
            if part.is_empty or part.area <= 0:
                continue
            ring = shapely.geometry.polygon.orient(part.simplify(0.01), 1.0).exterior.coords[:-1]
            out.append(tuple((round(float(x), 3), round(float(y), 3)) for x, y in ring))
    return out


def safety_plan(frame: LocalFrame, *, bounds_m: tuple[float, float, float, float], base_xy_m: tuple[float, float],
                margin_m: float, max_altitude_m: float, fence: bool, fence_action: str, link_loss_action: str,
                link_loss_timeout_s: float, no_fly_m: Sequence[Sequence[XY]] = ()) -> SafetyPlan:
    params: list[tuple[str, int | float]] = [
        ("NAV_DLL_ACT", NAV_DLL_ACT[link_loss_action]),
        ("COM_DL_LOSS_T", int(math.ceil(link_loss_timeout_s))),
    ]
    polygon: tuple[tuple[float, float], ...] = ()
    if fence:
        x0, y0, x1, y1 = bounds_m
        corners = [(x0 - margin_m, y0 - margin_m), (x1 + margin_m, y0 - margin_m),
                   (x1 + margin_m, y1 + margin_m), (x0 - margin_m, y1 + margin_m)]
        polygon = tuple(frame.to_global(x, y, 0.0)[:2] for x, y in corners)
        reach = max(math.hypot(x - base_xy_m[0], y - base_xy_m[1]) for x, y in corners) + margin_m
        params += [("GF_ACTION", GF_ACTION[fence_action]), ("GF_MAX_VER_DIST", float(max_altitude_m)),
                   ("GF_MAX_HOR_DIST", float(round(reach, 1)))]
    exclusions: list[tuple[tuple[float, float], ...]] = []
    left_out = 0
    room = FENCE_ITEMS_MAX - len(polygon)
    for verts in no_fly_m if fence else ():
        if len(verts) > room:
            left_out += 1
            continue
        room -= len(verts)
        exclusions.append(tuple(frame.to_global(x, y, 0.0)[:2] for x, y in verts))
    return SafetyPlan(tuple(params), polygon, tuple(exclusions), left_out)


def _same(a: Sequence[Sequence[float]], b: Sequence[Sequence[float]]) -> bool:
    return len(a) == len(b) and all(abs(p[0] - q[0]) <= 1e-6 and abs(p[1] - q[1]) <= 1e-6
                                    for p, q in zip(a, b, strict=True))


def readback_problems(plan: SafetyPlan, params: dict[str, float], fences: list[list[tuple[float, float]]],
                      exclusions: Sequence[Sequence[tuple[float, float]]] = ()) -> list[str]:
    """What the vehicle reports back (parameters, inclusion and exclusion polygons) that
    differs from the plan (empty: all set)."""
    out = []
    for name, want in plan.params:
        got = params.get(name)
        if got is None or abs(float(got) - float(want)) > 1e-3 * max(1.0, abs(float(want))):
            out.append(f"{name} reads {got}, not {want}")
    if plan.fence and not (len(fences) == 1 and _same(fences[0], plan.fence)):
        out.append(f"the fence reads {len(fences)} polygon(s), not the one uploaded")
    if plan.fence and not (len(exclusions) == len(plan.exclusions)
                           and all(_same(a, b) for a, b in zip(exclusions, plan.exclusions, strict=True))):
        out.append(f"the fence reads {len(exclusions)} exclusion polygon(s), not the {len(plan.exclusions)} uploaded")
    return out


def homes_in_no_fly(plan: SafetyPlan, homes: Sequence[tuple[str, float, float]]) -> list[str]:
    """One line per (uav, lat_deg, lon_deg) home inside a no-fly polygon: PX4 discards such an
    area when it loads the fence ("Geofence invalid, doesn't contain Home position"), so that
    vehicle would not keep out of it on its own."""
    zones = [shapely.Polygon([(lon, lat) for lat, lon in e]) for e in plan.exclusions]
    return [f"{uav}: its home lies in no-fly obstacle {i + 1}: PX4 drops that exclusion polygon from its fence, "
            "so this vehicle does not keep out of it by itself" for uav, lat, lon in homes
            for i, z in enumerate(zones) if z.contains(shapely.Point(lon, lat))]
