"""Vertical moves over the homes while the others fly: keeping separation in the column.

A UAV takes off and lands straight up and down over its home, through every lower layer. The
homes stand round the base, under the chain's first hop, so the others fly over them all the
time: a UAV at 6 m flying out over a neighbour's home while that neighbour climbs to 14 m passes
close by (seen in a patrol flight against the stub: 1.17 m apart, min_separation 1.5 m; 0.84 m
in another run).

The vertical move sweeps a column: its axis is the home, its span the altitudes still to be
crossed (a climber from where it is up to its layer, a descender from where it is down to the
ground), widened by the separation. A flying UAV *crosses* a column when its altitude is in the
span and its straight way (where it is to where it was sent) passes within the separation of the
axis. Three gates use it (the shell applies them; nothing here waits):
  - take-off: a UAV on the ground takes off again only when no flying UAV crosses its column;
  - landing: a leaver flies home at its layer and descends (RTL over its home) only when no
    flying UAV below it crosses its column, for at most `LANDING_WAIT_S`: a battery must not be
    spent waiting on a UAV that hovers there for good;
  - rounds: a stage of a round starts only when none of its moves crosses the column of a UAV
    climbing or descending over its home, for at most the round timeout.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from ...core.geometry import point_segment_distance_m

__all__ = ["Column", "Way", "LANDING_WAIT_S", "Landing", "crossing", "descent", "climb", "landing_step"]

LANDING_WAIT_S = 60.0  # mission seconds a leaver holds over its home for its column to clear


@dataclass(frozen=True)
class Way:
    """A flying UAV's straight way: from (x, y) to (to_x, to_y) at altitude alt_m (local m)."""

    x_m: float
    y_m: float
    alt_m: float
    to_x_m: float
    to_y_m: float


@dataclass(frozen=True)
class Column:
    """The vertical move of `uav` over (x_m, y_m) through altitudes low_m..high_m."""

    uav: str
    x_m: float
    y_m: float
    low_m: float
    high_m: float


def climb(uav: str, home_xy_m: tuple[float, float], alt_m: float, layer_alt_m: float) -> Column:
    return Column(uav, home_xy_m[0], home_xy_m[1], min(alt_m, layer_alt_m), max(alt_m, layer_alt_m))


def descent(uav: str, home_xy_m: tuple[float, float], alt_m: float) -> Column:
    return Column(uav, home_xy_m[0], home_xy_m[1], 0.0, max(alt_m, 0.0))


def crossing(column: Column, ways: Mapping[str, Way], separation_m: float) -> list[str]:
    """The UAVs (other than the column's own) whose way crosses the column, sorted."""
    near = [(u, w) for u, w in ways.items()
            if u != column.uav and column.low_m - separation_m < w.alt_m < column.high_m + separation_m]
    if not near:
        return []
    gaps = point_segment_distance_m((column.x_m, column.y_m), [(w.x_m, w.y_m) for _, w in near],
                                    [(w.to_x_m, w.to_y_m) for _, w in near])
    return sorted(u for (u, _), gap in zip(near, gaps, strict=True) if gap < separation_m)


@dataclass(frozen=True)
class Landing:
    """What a leaver whose way home is clear does now: fly over its home at its layer
    (`over`), hold there because `blockers` cross its column, or go down (RTL over its home)."""

    action: str  # over, hold, down
    blockers: tuple[str, ...] = ()


def landing_step(uav: str, here_m: tuple[float, float, float], home_xy_m: tuple[float, float],
                 ways: Mapping[str, Way], separation_m: float, tolerance_m: float, held_s: float) -> Landing:
    """`held_s`: how long it has held over its home for its column already (mission s)."""
    if separation_m <= 0:
        return Landing("down")
    if math.dist(here_m[:2], home_xy_m) > tolerance_m:
        return Landing("over")
    blockers = crossing(descent(uav, home_xy_m, here_m[2]), ways, separation_m)
    if blockers and held_s < LANDING_WAIT_S:
        return Landing("hold", tuple(blockers))
    return Landing("down", tuple(blockers))
