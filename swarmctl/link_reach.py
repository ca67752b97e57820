"""How far apart in the map plane two radios of a mission may be and still hear each other.

The planner draws links on the map plane. With `comm.link_model: 3d` it is given a shorter
horizontal reach instead, so that a planned link also holds between the radios' real positions:
the base antenna `comm.base_antenna_m` above the launch ground and each UAV on its own altitude
layer (`flight.altitude_m + i * flight.layer_spacing_m`, i in mission order).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Radios", "vertical_gap_m", "planning_range_m"]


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
