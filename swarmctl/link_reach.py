"""How far apart in the map plane two radios of a mission may be and still hear each other.

The planner draws links on the map plane. With `comm.link_model: 3d` it is given a shorter
horizontal reach instead, so that a planned link also holds between the radios' real positions:
the base antenna `comm.base_antenna_m` above the launch ground and each UAV on its own altitude
layer (`flight.altitude_m + i * flight.layer_spacing_m`, i in mission order).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Radios", "vertical_gap_m", "planning_range_m", "plane_shortfall_m", "plane_warning"]


@dataclass(frozen=True)
class Radios:
    range_m: float
    link_model: str  # "horizontal" | "3d"
    base_antenna_m: float
    altitude_m: float  # the bottom layer
    layer_spacing_m: float
    n_uavs: int


def vertical_gap_m(r: Radios) -> float:
    """The largest height difference between two radios that may form a chain link: the base
    antenna and the farthest layer, or the bottom and top layers."""
    top = r.altitude_m + (r.n_uavs - 1) * r.layer_spacing_m
    return max(abs(top - r.base_antenna_m), abs(r.altitude_m - r.base_antenna_m), top - r.altitude_m)


def planning_range_m(r: Radios) -> float:
    """The horizontal link range the planner builds the map with. With `link_model: 3d` it is
    the largest horizontal distance at which two radios at any two heights of the mission (base
    antenna, UAV layers) are still within `range_m` of each other in 3D, so that every planned
    link holds whichever UAV flies which hop; 0 when even a vertical link is out of range."""
    if r.link_model == "horizontal":
        return r.range_m
    gap = vertical_gap_m(r)
    return math.sqrt(r.range_m**2 - gap**2) if gap < r.range_m else 0.0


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
