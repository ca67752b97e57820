"""The radio medium's rule, pure: where the radios are in, who is joined to the base station out.

Every vehicle and the ground station carry a radio; the radios form a mesh, so a vehicle's
datagrams reach the base through other vehicles' radios when it is out of the base's range
itself. Positions are metres in one local frame (x east, y north, z up; z = 0 is the ground
under the base). `routes()` says, for each vehicle joined to the base, the path its datagrams
take, its hop count and the chance that one datagram gets through. The shell (`radio_link.py`)
applies that to every datagram; nothing here knows about sockets or clocks.

The link model is log-distance path loss: a link's margin above the edge is
`10 * n * log10(range_m / d) - obstacle_loss_db * boxes crossed - shadowing`, 0 dB at `range_m`
in the open. With the hard edge (default) a link holds iff the margin without shadowing is >= 0
(in the open: iff d <= range_m, compared as distances, not logarithms) and delivers every
datagram. The soft edge adds seeded shadowing (one Gaussian draw per pair of radios, fixed for the
run) and makes delivery a chance: the logistic of margin / fade_width_db (one half at the edge);
links below MIN_DELIVERY_P are not used, as a mesh protocol drops links it cannot keep. Routes
minimise the expected transmissions (ETX, the sum of 1 / delivery chance over the hops, the metric
of mesh routing protocols); with the hard edge that is the fewest hops. Ties break on hops, then
on the radios' keys, so the same positions always give the same routes.
"""

from __future__ import annotations

import hashlib
import heapq
import math
import random
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache

BASE = 0  # the ground station's radio; vehicles are keyed by their sysid (1..250)
MIN_DELIVERY_P = 0.1  # a soft-edge link worse than this is not routed over
BOX_TOL_M = 1e-9  # the planner's: a box's interior shrunk by this, so touching it is not crossing
Point = tuple[float, float, float]

# RADIO_STATUS in SiK units (about 1.9 per dB: dBm = rssi / 1.9 - 127): received power at the edge
# and the noise floor, so a link at its edge reads a few dB above the noise, as a SiK link does
# when it starts to drop packets.
EDGE_DBM = -115.0
NOISE_DBM = -121.0
SIK_UNITS_PER_DB = 1.9


@dataclass(frozen=True)
class Box:
    """An obstacle: an axis-aligned box standing on the ground, in the medium's frame; top_m
    None: taller than any radio."""

    x_min_m: float
    y_min_m: float
    x_max_m: float
    y_max_m: float
    top_m: float | None = None

    def __post_init__(self) -> None:
        if not (self.x_min_m <= self.x_max_m and self.y_min_m <= self.y_max_m):
            raise ValueError(f"box corners out of order: {self}")


@dataclass(frozen=True)
class RadioModel:
    range_m: float
    path_loss_exponent: float = 2.0  # free space; 2-3 for low air-to-ground links
    obstacle_loss_db: float = 20.0  # per box a link crosses (a building: two walls and more)
    boxes: tuple[Box, ...] = ()
    soft_edge: bool = False
    shadowing_sigma_db: float = 4.0  # soft edge only
    fade_width_db: float = 2.0  # soft edge only: delivery chance 1/(1+e^-1) ~ 0.73 at this margin
    seed: int = 0
    _boxes_xy: tuple[tuple[float, float, float, float, float], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("range_m", "path_loss_exponent", "fade_width_db"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"radio {name} must be > 0, got {value!r}")
        for name in ("obstacle_loss_db", "shadowing_sigma_db"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"radio {name} must be >= 0, got {value!r}")
        tops = tuple((b.x_min_m, b.y_min_m, b.x_max_m, b.y_max_m, math.inf if b.top_m is None else b.top_m)
                     for b in self.boxes)
        object.__setattr__(self, "_boxes_xy", tops)


@dataclass(frozen=True)
class Link:
    distance_m: float
    boxes_crossed: int
    margin_db: float  # above the edge, shadowing included (soft edge)
    delivery_p: float  # the chance one datagram crosses it; 0 for a link that does not hold


@dataclass(frozen=True)
class Route:
    path: tuple[int, ...]  # radio keys from the vehicle to BASE, both ends included
    delivery_p: float  # the product of the hops' chances
    first_hop: Link  # from the vehicle's own radio
    last_hop: Link  # into the base station's radio (the same link for one hop)

    @property
    def hops(self) -> int:
        return len(self.path) - 1


def segment_crosses_box(p: Point, q: Point, box: tuple[float, float, float, float, float]) -> bool:
    """Does the segment p-q pass through the open interior of the box (x0, y0, x1, y1, top),
    which reaches down into the ground? As the planner's rule (swarmctl.core.geometry): a link
    that grazes a wall, the top or a corner is not blocked, robustly to rounding."""
    t0, t1 = 0.0, 1.0
    lows = (box[0] + BOX_TOL_M, box[1] + BOX_TOL_M, -math.inf)
    highs = (box[2] - BOX_TOL_M, box[3] - BOX_TOL_M, box[4] - BOX_TOL_M)
    for axis in range(3):
        start, delta = p[axis], q[axis] - p[axis]
        if delta == 0.0:
            if not lows[axis] < start < highs[axis]:
                return False
            continue
        a = (lows[axis] - start) / delta
        b = (highs[axis] - start) / delta
        if a > b:
            a, b = b, a
        t0, t1 = max(t0, a), min(t1, b)
        if t0 >= t1:
            return False
    return True


def boxes_crossed(model: RadioModel, p: Point, q: Point) -> int:
    lo = (min(p[0], q[0]), min(p[1], q[1]), min(p[2], q[2]))
    hi = (max(p[0], q[0]), max(p[1], q[1]))
    count = 0
    for box in model._boxes_xy:
        # cheap rejection first: most boxes are nowhere near a link
        if box[0] > hi[0] or box[2] < lo[0] or box[1] > hi[1] or box[3] < lo[1] or box[4] < lo[2]:
            continue
        if segment_crosses_box(p, q, box):
            count += 1
    return count


@lru_cache(maxsize=65536)
def _unit_shadow(seed: int, a: int, b: int) -> float:
    """A standard normal draw fixed by the seed and the (unordered) pair of radios, whatever
    the order links are looked at in."""
    lo, hi = min(a, b), max(a, b)
    digest = hashlib.blake2b(f"{seed}:{lo}:{hi}".encode(), digest_size=8).digest()
    return random.Random(int.from_bytes(digest, "little")).gauss(0.0, 1.0)


def shadowing_db(model: RadioModel, a: int, b: int) -> float:
    if not model.soft_edge or model.shadowing_sigma_db == 0.0:
        return 0.0
    return model.shadowing_sigma_db * _unit_shadow(model.seed, a, b)


def link(model: RadioModel, a: int, p: Point, b: int, q: Point) -> Link:
    """The link between radio a at p and radio b at q (symmetric)."""
    d_m = math.dist(p, q)
    crossed = boxes_crossed(model, p, q) if model._boxes_xy else 0
    loss_db = model.obstacle_loss_db * crossed
    # the range after the boxes' loss: compared as distances so that d == range_m holds exactly
    reach_m = model.range_m * 10.0 ** (-loss_db / (10.0 * model.path_loss_exponent)) if loss_db else model.range_m
    # below a hundredth of the range the log would run off to infinity for radios side by side
    margin_db = 10.0 * model.path_loss_exponent * math.log10(reach_m / max(d_m, 0.01 * model.range_m))
    if not model.soft_edge:
        return Link(d_m, crossed, margin_db, 1.0 if d_m <= reach_m else 0.0)
    margin_db -= shadowing_db(model, a, b)
    return Link(d_m, crossed, margin_db, 1.0 / (1.0 + math.exp(-margin_db / model.fade_width_db)))


def usable(model: RadioModel, lk: Link) -> bool:
    return lk.delivery_p >= MIN_DELIVERY_P if model.soft_edge else lk.delivery_p > 0.0


def routes(model: RadioModel, base: Point, radios: Mapping[int, Point]) -> dict[int, Route]:
    """Every vehicle (key -> position) joined to the base through usable links, with its route.
    A vehicle missing from the result is not heard, and hears nothing."""
    if BASE in radios:
        raise ValueError(f"radio key {BASE} is the base station's")
    where = {BASE: base, **radios}
    keys = sorted(where)
    links: dict[tuple[int, int], Link] = {}
    near: dict[int, list[int]] = {k: [] for k in keys}
    hard_reach_m = None if model.soft_edge else model.range_m
    for i, a in enumerate(keys):
        for b in keys[i + 1:]:
            # boxes only shorten a hard edge: a pair out of range in the open needs no box test
            if hard_reach_m is not None and math.dist(where[a], where[b]) > hard_reach_m:
                continue
            lk = link(model, a, where[a], b, where[b])
            if usable(model, lk):
                links[(a, b)] = links[(b, a)] = lk
                near[a].append(b)
                near[b].append(a)
    # Dijkstra from the base on (ETX, hops, path): every term adds up along a path, so a best
    # path's prefix is a best path too.
    best: dict[int, tuple[float, int, tuple[int, ...]]] = {}
    heap: list[tuple[float, int, tuple[int, ...]]] = [(0.0, 0, (BASE,))]
    while heap:
        etx, hops, path = heapq.heappop(heap)
        here = path[-1]
        if here in best:
            continue
        best[here] = (etx, hops, path)
        for there in near[here]:
            if there not in best:
                heapq.heappush(heap, (etx + 1.0 / links[(here, there)].delivery_p, hops + 1, (*path, there)))
    out: dict[int, Route] = {}
    for key, (_, _, path) in best.items():
        if key == BASE:
            continue
        to_base = tuple(reversed(path))
        p = 1.0
        for a, b in zip(to_base, to_base[1:], strict=False):
            p *= links[(a, b)].delivery_p
        out[key] = Route(to_base, p, links[(to_base[0], to_base[1])], links[(to_base[-2], BASE)])
    return out


def sik_rssi(margin_db: float) -> int:
    """A link margin as a SiK radio reports received power in RADIO_STATUS (0..254)."""
    return _sik_units(EDGE_DBM + margin_db)


def sik_noise() -> int:
    return _sik_units(NOISE_DBM)


def _sik_units(dbm: float) -> int:
    return max(0, min(254, round((dbm + 127.0) * SIK_UNITS_PER_DB)))
