"""What a transition plan is: stages of straight synchronised moves, each mover at its own speed
so that all of them arrive together (`stage_speeds_m_s`); the plan says which rule made it."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .vocab import Links, Slack, TransitionRule

__all__ = ["MOVE_EPS_M", "Point", "Stage", "TransitionPlan", "as_array", "as_point", "min_pair_m", "move_s",
           "stage_speeds_m_s"]

Point = tuple[float, float, float]  # east, north, up (m)
MOVE_EPS_M = 1e-6  # a move shorter than this is no move


@dataclass(frozen=True)
class Stage:
    movers: tuple[str, ...]  # in mission order
    speeds_m_s: dict[str, float]  # per mover: the speed to set before its goto
    duration_s: float  # planned (synchronised) duration
    # movers that stop short of their target in this stage (a retracted, routed or walked move): where they stop
    waypoints_m: dict[str, Point] = field(default_factory=dict)


@dataclass(frozen=True)
class TransitionPlan:
    stages: tuple[Stage, ...]
    rule: TransitionRule
    links: Links = "3d"  # how the links were judged (none: nothing to keep)
    pace: float = 1.0  # the share of the cruise speed the stages were planned at (PACES)
    everyone: bool = False  # the stages keep every UAV joined to the base, not the master alone
    mesh: bool = False  # both ends have every UAV joined: keeping everyone was asked for
    slack: Slack = "full"  # what the certificate kept in hand (transition._judged)


def as_array(points: Mapping[str, Point], names: Sequence[str]) -> NDArray[np.float64]:
    return np.array([points[u] for u in names], dtype=np.float64).reshape(len(names), 3)



def as_point(p: NDArray[np.float64]) -> Point:
    return float(p[0]), float(p[1]), float(p[2])


def min_pair_m(p: NDArray[np.float64]) -> float:
    """The least distance between two rows of `p` (inf for fewer than two)."""
    if len(p) < 2:
        return math.inf
    d = np.sqrt(((p[:, None, :] - p[None, :, :]) ** 2).sum(axis=2))
    np.fill_diagonal(d, np.inf)
    return float(d.min())


def move_s(d_m: float, cruise_m_s: float, accel_m_s2: float | None) -> float:
    """Time of a straight move at cruise speed, with speeding up and braking when accel is known."""
    return d_m / cruise_m_s + (cruise_m_s / accel_m_s2 if accel_m_s2 else 0.0)


def stage_speeds_m_s(start: Mapping[str, Point], end: Mapping[str, Point], movers: Sequence[str],
                     cruise_m_s: float, accel_m_s2: float | None = None,
                     min_speed_m_s: float = 0.5) -> tuple[dict[str, float], float]:
    """(speed per mover, stage duration): the longest move at cruise speed sets the duration T,
    every other mover flies so that its move lasts T as well.

    With `accel_m_s2` a move of d at top speed v lasts d/v + v/a (speeding up and braking), so
    v is the smaller root of v^2/a - T v + d = 0. Speeds never go below `min_speed_m_s` (PX4
    refuses tiny speeds; such a UAV has almost nowhere to go and arrives a little early)."""
    d = {u: math.dist(start[u], end[u]) for u in movers}
    longest = max(d.values(), default=0.0)
    if longest <= MOVE_EPS_M:
        return {u: cruise_m_s for u in movers}, 0.0
    t_s = move_s(longest, cruise_m_s, accel_m_s2)
    speeds: dict[str, float] = {}
    for u in movers:
        if accel_m_s2:
            disc = max(0.0, t_s * t_s - 4.0 * d[u] / accel_m_s2)
            v = (t_s - math.sqrt(disc)) * accel_m_s2 / 2.0
        else:
            v = d[u] / t_s
        speeds[u] = min(cruise_m_s, max(min_speed_m_s, v))
    return speeds, t_s
