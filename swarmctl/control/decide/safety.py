"""What each vehicle is told to do on its own, should the controller or its link be gone.

Before take-off every vehicle gets (and is read back, so a silently ignored write is caught):
- an inclusion fence: the mission area's bounding rectangle plus `flight.geofence_margin_m`,
  as a polygon in WGS84, and the PX4 limits GF_MAX_VER_DIST (the top of the flight,
  `flight.max_altitude_m` above home) and GF_MAX_HOR_DIST (the fence's farthest corner from
  the base, plus the margin), with GF_ACTION (warn, hold, return, land) on a breach;
- the data-link-loss failsafe: with no ground-station heartbeat for COM_DL_LOSS_T seconds,
  NAV_DLL_ACT (hold, return, land).
Parameter values follow PX4's parameter reference (GF_ACTION 1 warning, 2 hold, 3 return,
5 land; NAV_DLL_ACT 1 hold, 2 return, 3 land; COM_DL_LOSS_T an integer number of seconds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...geo import LocalFrame

__all__ = ["SafetyPlan", "safety_plan", "readback_problems", "GF_ACTION", "NAV_DLL_ACT"]

GF_ACTION = {"warn": 1, "hold": 2, "rtl": 3, "land": 5}
NAV_DLL_ACT = {"hold": 1, "rtl": 2, "land": 3}


@dataclass(frozen=True)
class SafetyPlan:
    params: tuple[tuple[str, int | float], ...]  # (name, value); ints are INT32 parameters
    fence: tuple[tuple[float, float], ...]  # inclusion polygon (lat_deg, lon_deg); empty: none


def safety_plan(frame: LocalFrame, *, bounds_m: tuple[float, float, float, float], base_xy_m: tuple[float, float],
                margin_m: float, max_altitude_m: float, fence: bool, fence_action: str, link_loss_action: str,
                link_loss_timeout_s: float) -> SafetyPlan:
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
    return SafetyPlan(tuple(params), polygon)


def readback_problems(plan: SafetyPlan, params: dict[str, float], fences: list[list[tuple[float, float]]]) -> list[str]:
    """What the vehicle reports back that differs from the plan (empty: all set)."""
    out = []
    for name, want in plan.params:
        got = params.get(name)
        if got is None or abs(float(got) - float(want)) > 1e-3 * max(1.0, abs(float(want))):
            out.append(f"{name} reads {got}, not {want}")
    if plan.fence:
        same = len(fences) == 1 and len(fences[0]) == len(plan.fence) and all(
            abs(a[0] - b[0]) <= 1e-6 and abs(a[1] - b[1]) <= 1e-6 for a, b in zip(fences[0], plan.fence, strict=True))
        if not same:
            out.append(f"the fence reads {len(fences)} polygon(s), not the one uploaded")
    return out
