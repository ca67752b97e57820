"""Did the relay chain hold in the air? Read from a flight log alone.

Every 2 Hz `sample` time that falls inside a round (between its `t_s` and its `arrived_t_s`) is
one look at the swarm: the master is joined when some path of radios, each hop within the
header's `radio_range_m`, leads from the base radio (the base node, `base_antenna_m` above the
launch ground) to the round's master, through the UAVs where the samples put them (their
`alt_m` is above their own home, as the layers are). The same look with horizontal distances
only says what the map plane would have claimed. Samples of one time are written together, so a
look is the set of samples with that `t_s`.
"""

from __future__ import annotations

import bisect
import math
from collections import defaultdict
from dataclasses import dataclass

from ..runlog.reader import Run

__all__ = ["ChainHold", "chain_hold", "joined"]

Point = tuple[float, float, float]


@dataclass(frozen=True)
class ChainHold:
    looks: int  # in-round sample times with the round's master among the samples
    joined_3d: int
    joined_plane: int

    @property
    def fraction_3d(self) -> float:
        return self.joined_3d / self.looks if self.looks else 1.0

    @property
    def fraction_plane(self) -> float:
        return self.joined_plane / self.looks if self.looks else 1.0


def joined(points: dict[str, Point], base: Point, master: str, range_m: float, planar: bool = False) -> bool:
    """A path of radios within `range_m` of each other joins the base to the master."""
    def dist(p: Point, q: Point) -> float:
        return math.dist(p[:2], q[:2]) if planar else math.dist(p, q)

    seen: set[str] = set()
    todo = [base]
    while todo:
        here = todo.pop()
        for u, p in points.items():
            if u not in seen and dist(here, p) <= range_m:
                seen.add(u)
                todo.append(p)
    return master in seen


def chain_hold(run: Run) -> ChainHold | None:
    """The looks of a flight log, or None for a log without radios (the simulator's)."""
    h = run.header
    if "radio_range_m" not in h:
        return None
    nodes = {int(i): (float(x), float(y)) for i, x, y in h["nodes"]}
    bx, by = nodes[int(h["base"])]
    base = (bx, by, float(h.get("base_antenna_m") or 0.0))
    range_m = float(h["radio_range_m"])
    at: dict[float, dict[str, Point]] = defaultdict(dict)
    for s in run.samples:
        at[float(s["t_s"])][str(s["uav"])] = (float(s["x_m"]), float(s["y_m"]), float(s["alt_m"]))
    times = sorted(at)
    looks = in_3d = in_plane = 0
    for r in run.rounds:
        start, end, master = r.get("t_s"), r.get("arrived_t_s"), r.get("master")
        if start is None or end is None or master is None:
            continue
        for t in times[bisect.bisect_left(times, start):bisect.bisect_right(times, end)]:
            if master in at[t]:
                looks += 1
                in_3d += joined(at[t], base, master, range_m)
                in_plane += joined(at[t], base, master, range_m, planar=True)
    return ChainHold(looks, in_3d, in_plane)
