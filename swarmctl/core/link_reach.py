"""How far apart in the map plane two radios of a mission may be and still hear each other.

The planner draws links on the map plane. With `comm.link_model: 3d` (the default) it is given a
shorter horizontal reach instead, so that a planned link also holds between the radios' real
positions: the base antenna `comm.base_antenna_m` above the launch ground and each UAV on its own
altitude layer (`flight.altitude_m + i * flight.layer_spacing_m`, i in mission order), with a
margin for where the vehicles really are. A vehicle counts as arrived within
`flight.arrive_tolerance_m` of its node and PX4 holds a position to a few decimetres
(TRACKING_M), so each end of a link may be that far off; a transition's motion adds MOTION_M at
each end (core.transition_check); the margin is twice their sum unless `comm.link_margin_m`
names it (a real vehicle's GPS without RTK may need more). `horizontal` is
the chapter's plane, kept for reproducing it: links up to `range_m` on the map, no margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .transition_check import Asynchrony

__all__ = ["TRACKING_M", "TURN_MARGIN_M", "GOTO_SKEW_WALL_S", "Radios", "default_margin_m", "vehicle_asynchrony",
           "vertical_gap_m",
           "planning_range_m", "range_for_reach_m", "plane_shortfall_m", "plane_warning", "reach_problem"]

TRACKING_M = 0.5  # how far PX4 may hold a vehicle from its setpoint in calm air, each end of a link
# what a moving vehicle may add at each end while a transition flies (its lag behind the
# schedule, a late goto): without it a link planned at its full reach holds at rest and can
# never be certified in motion, at any pace
MOTION_M = 0.5
# a route round a box turns this far out from its corner (route.LayerRouter.margin_m): PX4's
# tracking error plus the 0.3 m a turn is reached within, and some air, so a UAV waiting at a
# turn is outside the corner and its radio shadow
TURN_MARGIN_M = 1.0
# how far apart the gotos of one stage leave, in wall seconds: the flight sets every speed first,
# then the gotos go out together, each sender polling the others' speeds every 10 ms
GOTO_SKEW_WALL_S = 0.02
BRAKE_SHARE = 0.8  # the softest braking of a move, of the acceleration limit (the stub brakes at 0.8)


def vehicle_asynchrony(arrive_tolerance_m: float, speed_m_s: float, accel_m_s2: float,
                       speed_factor: float = 1.0) -> Asynchrony:
    """How far a flown UAV may stray from a transition stage's schedule (core.transition_check):
    the flight certifies its stages with it, and the simulator plans the same stages. At a speed
    factor f the gotos' wall-clock skew is f times longer in mission time."""
    return Asynchrony(arrive_m=arrive_tolerance_m, tracking_m=TRACKING_M, skew_s=GOTO_SKEW_WALL_S * speed_factor,
                      cruise_m_s=speed_m_s, accel_m_s2=accel_m_s2, brake_m_s2=BRAKE_SHARE * accel_m_s2)


@dataclass(frozen=True)
class Radios:
    range_m: float
    link_model: str  # "horizontal" | "3d"
    base_antenna_m: float
    altitude_m: float  # the bottom layer
    layer_spacing_m: float
    n_uavs: int
    margin_m: float = 0.0  # taken off range_m before the 3d reach (not used on the plane)


def default_margin_m(arrive_tolerance_m: float) -> float:
    """Both ends of a link may be off their nodes by the arrival tolerance plus PX4's tracking,
    plus what the motion of a transition adds."""
    return 2.0 * (arrive_tolerance_m + TRACKING_M + MOTION_M)


def vertical_gap_m(r: Radios) -> float:
    """The largest height difference between two radios that may form a chain link: the base
    antenna and the farthest layer, or the bottom and top layers."""
    top = r.altitude_m + (r.n_uavs - 1) * r.layer_spacing_m
    return max(abs(top - r.base_antenna_m), abs(r.altitude_m - r.base_antenna_m), top - r.altitude_m)


def planning_range_m(r: Radios) -> float:
    """The horizontal link range the planner builds the map with. With `link_model: 3d` it is
    the largest horizontal distance at which two radios at any two heights of the mission (base
    antenna, UAV layers) are still within `range_m - margin_m` of each other in 3D, so that every
    planned link holds whichever UAV flies which hop; 0 when even a vertical link is out of range."""
    if r.link_model == "horizontal":
        return r.range_m
    gap, usable = vertical_gap_m(r), r.range_m - r.margin_m
    return math.sqrt(usable**2 - gap**2) if gap < usable else 0.0


def range_for_reach_m(r: Radios, reach_m: float) -> float:
    """The `range_m` whose 3d reach is `reach_m` for these heights and margin."""
    return math.hypot(reach_m, vertical_gap_m(r)) + r.margin_m


def reach_problem(r: Radios, spacing_m: float) -> str | None:
    """Why the radios cannot join two neighbouring nodes in the air (None when they can): the
    numbers, and what to change."""
    reach = planning_range_m(r)
    if r.link_model == "horizontal" or reach >= spacing_m:
        return None
    need = range_for_reach_m(r, spacing_m)
    return (f"link_model 3d: a {r.range_m:g} m radio less a {r.margin_m:g} m margin (comm.link_margin_m; default "
            f"2 x (arrive_tolerance_m + {TRACKING_M:g} m of tracking + {MOTION_M:g} m in motion)) leaves "
            f"{reach:.1f} m of horizontal reach "
            f"between radios {vertical_gap_m(r):g} m apart in height (the base antenna and the layers), less than "
            f"the grid spacing {spacing_m:g} m: raise range_m to at least {math.ceil(need * 10) / 10:g}, bring "
            "base_antenna_m nearer the layers or lower flight.altitude_m / layer_spacing_m "
            "(comm.link_model: horizontal plans on the map plane as the chapter does, not for aircraft)")


def plane_shortfall_m(r: Radios) -> float:
    """With links drawn on the map plane: how far beyond `range_m` a link the planner may use
    (range_m long on the plane) reaches in 3D between the two radios farthest apart in height."""
    if r.link_model != "horizontal":
        return 0.0
    return math.hypot(r.range_m, vertical_gap_m(r)) - r.range_m


def plane_warning(r: Radios) -> str | None:
    """One line for a flight whose planned links may be out of range in the air, else None (a
    shortfall under 1 % of the range is left to the radio's margin)."""
    short = plane_shortfall_m(r)
    if short <= 0.01 * r.range_m:
        return None
    return (f"comm.link_model horizontal: a planned {r.range_m:g} m link is {r.range_m + short:.1f} m long between "
            f"radios {vertical_gap_m(r):g} m apart in height (base antenna, layers), beyond range_m; "
            "comm.link_model: 3d plans links that hold in the air")
