"""Plane geometry for the map: obstacle boxes, areas, and segment tests (pure numpy).

Frame: x_m east, y_m north, metres. Every helper is vectorised over points or segments and
loops (in Python) only over boxes or polygon edges, which are few; so memory stays O(points).

Conventions, chosen so that grid nodes and radio links agree:
- A point is *inside* a box when it lies in the closed box (a node on a wall is not free).
- A segment is *blocked* by a box when it meets the box's open interior. A link that only
  grazes a wall or passes exactly through a corner is not blocked; to make that decision
  robust to rounding, the interior is shrunk by `tol_m` (1e-9 m by default) on every side.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

# A rectangle (width_m, height_m) with its south-west corner at the origin, or a polygon
# given as its vertices [(x_m, y_m), ...] in either winding order.
Area = tuple[float, float] | Sequence[tuple[float, float]]

DEFAULT_TOL_M = 1e-9


@dataclass(frozen=True)
class Box:
    """An axis-aligned obstacle; (x_m, y_m) is its SOUTH-WEST corner.

    `top_m` is how tall it is (its top above the launch ground); None means taller than any
    flight layer. Radio links ignore it (a box blocks radio whatever its height); only flight
    routing reads it, through `blocks_layer`.
    """

    x_m: float
    y_m: float
    width_m: float
    height_m: float
    top_m: float | None = None

    def __post_init__(self) -> None:
        if not (self.width_m > 0 and self.height_m > 0):
            raise ValueError(f"box sides must be positive, got {self.width_m} x {self.height_m}")
        if self.top_m is not None and not math.isfinite(self.top_m):
            raise ValueError(f"box top must be finite, got {self.top_m}")

    @property
    def x_max_m(self) -> float:
        return self.x_m + self.width_m

    @property
    def y_max_m(self) -> float:
        return self.y_m + self.height_m


def blocks_layer(box: Box, layer_alt_m: float, clearance_m: float) -> bool:
    """A UAV flying at `layer_alt_m` must go round `box` unless it passes at least
    `clearance_m` above the box's top; a box of unknown height (top_m None) always blocks."""
    return box.top_m is None or box.top_m > layer_alt_m - clearance_m


def blocking_boxes(boxes: Sequence[Box], layer_alt_m: float, clearance_m: float) -> tuple[Box, ...]:
    """The boxes a layer cannot fly over (see `blocks_layer`), in their given order."""
    return tuple(b for b in boxes if blocks_layer(b, layer_alt_m, clearance_m))


def boxes_array(boxes: Sequence[Box]) -> NDArray[np.float64]:
    """(B, 4) float64 array of [x_min, y_min, x_max, y_max] per box."""
    if len(boxes) == 0:
        return np.zeros((0, 4), dtype=np.float64)
    return np.array([[b.x_m, b.y_m, b.x_max_m, b.y_max_m] for b in boxes], dtype=np.float64)


def points_in_boxes(xy_m: ArrayLike, boxes: Sequence[Box]) -> NDArray[np.bool_]:
    """(N,) bool: the point lies in the closed region of at least one box."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    inside = np.zeros(len(xy), dtype=bool)
    for x0, y0, x1, y1 in boxes_array(boxes):
        inside |= (xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)
    return inside


def _slab_open(
    p: NDArray[np.float64], d: NDArray[np.float64], lo: float, hi: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Parameter interval (t_enter, t_exit) where p + t*d lies strictly between lo and hi.

    For d == 0 the interval is (-inf, inf) when lo < p < hi and empty (inf, -inf) otherwise,
    so the caller can intersect slabs without special cases.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t_a = (lo - p) / d
        t_b = (hi - p) / d
    t_enter = np.minimum(t_a, t_b)
    t_exit = np.maximum(t_a, t_b)
    flat = d == 0
    if np.any(flat):
        inside = (p > lo) & (p < hi)
        t_enter = np.where(flat, np.where(inside, -np.inf, np.inf), t_enter)
        t_exit = np.where(flat, np.where(inside, np.inf, -np.inf), t_exit)
    return t_enter, t_exit


def segments_cross_box(
    p_xy: ArrayLike, q_xy: ArrayLike, box: Box, tol_m: float = DEFAULT_TOL_M
) -> NDArray[np.bool_]:
    """(M,) bool: segment p->q meets the open interior of `box` (Liang-Barsky slab test)."""
    p = np.asarray(p_xy, dtype=np.float64).reshape(-1, 2)
    q = np.asarray(q_xy, dtype=np.float64).reshape(-1, 2)
    d = q - p
    tx0, tx1 = _slab_open(p[:, 0], d[:, 0], box.x_m + tol_m, box.x_max_m - tol_m)
    ty0, ty1 = _slab_open(p[:, 1], d[:, 1], box.y_m + tol_m, box.y_max_m - tol_m)
    # The open interior is crossed for t in (max enter, min exit), intersected with [0, 1].
    t_in = np.maximum(tx0, ty0)
    t_out = np.minimum(tx1, ty1)
    return (t_in < t_out) & (t_in < 1.0) & (t_out > 0.0)


def segments_cross_boxes(
    p_xy: ArrayLike, q_xy: ArrayLike, boxes: Sequence[Box], tol_m: float = DEFAULT_TOL_M
) -> NDArray[np.bool_]:
    """(M,) bool: segment p->q meets the open interior of at least one box."""
    p = np.asarray(p_xy, dtype=np.float64).reshape(-1, 2)
    q = np.asarray(q_xy, dtype=np.float64).reshape(-1, 2)
    blocked = np.zeros(len(p), dtype=bool)
    lo = np.minimum(p, q)
    hi = np.maximum(p, q)
    window = XWindow(lo[:, 0], hi[:, 0]) if len(boxes) > 1 else None
    for box in boxes:
        # Cheap bounding-box rejection first; the slab test runs only on candidates.
        sub = window.overlapping(box.x_m, box.x_max_m) if window is not None else np.arange(len(lo))
        sel = (
            (hi[sub, 0] > box.x_m) & (lo[sub, 0] < box.x_max_m)
            & (hi[sub, 1] > box.y_m) & (lo[sub, 1] < box.y_max_m)
        )
        cand = sub[sel]
        cand = cand[~blocked[cand]]
        if cand.size:
            blocked[cand] = segments_cross_box(p[cand], q[cand], box, tol_m)
    return blocked


class XWindow:
    """Intervals [lo, hi] on the x axis, sorted by lo once, so that the ones a box's x range can
    touch are read as one slice instead of testing all of them for every box (a 1 km map has
    750,000 links and 100 boxes). The slice is a superset; callers keep their exact test on it."""

    def __init__(self, lo: NDArray[np.float64], hi: NDArray[np.float64]):
        self.order = np.argsort(lo, kind="stable")
        self.lo_sorted = lo[self.order]
        self.max_len = float((hi - lo).max()) if len(lo) else 0.0

    def overlapping(self, x0: float, x1: float) -> NDArray[np.intp]:
        """Indices of every interval that may meet [x0, x1]: lo <= x1 and hi >= x0, and
        hi <= lo + max_len, so lo >= x0 - max_len."""
        # widened a little: max_len is a rounded difference, and a superset costs nothing
        a = int(np.searchsorted(self.lo_sorted, x0 - self.max_len - 1e-6 * (1.0 + abs(x0) + self.max_len),
                                side="left"))
        b = int(np.searchsorted(self.lo_sorted, x1, side="right"))
        picked: NDArray[np.intp] = self.order[a:max(a, b)]
        return picked


def point_box_distance_m(xy_m: ArrayLike, box: Box) -> NDArray[np.float64]:
    """(N,) Euclidean distance from each point to the closed box (0 inside)."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    dx = np.maximum(np.maximum(box.x_m - xy[:, 0], 0.0), xy[:, 0] - box.x_max_m)
    dy = np.maximum(np.maximum(box.y_m - xy[:, 1], 0.0), xy[:, 1] - box.y_max_m)
    return np.hypot(dx, dy)


def point_segment_distance_m(xy_m: ArrayLike, p_xy: ArrayLike, q_xy: ArrayLike) -> NDArray[np.float64]:
    """(M,) distance from point xy[i] (or one point broadcast) to segment p[i]->q[i]."""
    xy = np.asarray(xy_m, dtype=np.float64)
    p = np.asarray(p_xy, dtype=np.float64).reshape(-1, 2)
    q = np.asarray(q_xy, dtype=np.float64).reshape(-1, 2)
    d = q - p
    len2 = np.einsum("ij,ij->i", d, d)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.einsum("ij,ij->i", xy - p, d) / len2
    t = np.where(len2 > 0, np.clip(t, 0.0, 1.0), 0.0)
    closest = p + t[:, None] * d
    gap = xy - closest
    return np.hypot(gap[:, 0], gap[:, 1])


def segment_box_distance_m(
    p_xy: ArrayLike, q_xy: ArrayLike, box: Box, tol_m: float = DEFAULT_TOL_M
) -> NDArray[np.float64]:
    """(M,) shortest distance between segment p->q and the solid box.

    Two disjoint convex sets in the plane are closest at a vertex of one of them, so when the
    segment does not enter the box the distance is the minimum of: its two endpoints to the
    box, and the box's four corners to the segment. A segment that enters the box is at 0.
    """
    p = np.asarray(p_xy, dtype=np.float64).reshape(-1, 2)
    q = np.asarray(q_xy, dtype=np.float64).reshape(-1, 2)
    dist = np.minimum(point_box_distance_m(p, box), point_box_distance_m(q, box))
    for cx, cy in (
        (box.x_m, box.y_m), (box.x_max_m, box.y_m), (box.x_m, box.y_max_m), (box.x_max_m, box.y_max_m)
    ):
        dist = np.minimum(dist, point_segment_distance_m(np.array([cx, cy]), p, q))
    return np.where(segments_cross_box(p, q, box, tol_m), 0.0, dist)


def points_in_polygon(xy_m: ArrayLike, polygon: Sequence[tuple[float, float]]) -> NDArray[np.bool_]:
    """(N,) bool, even-odd (crossing number) rule, vectorised over points.

    Points exactly on the boundary may fall either way; grid nodes sit at spacing/2 offsets,
    so with round-number polygon vertices they are never on the boundary.
    """
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    poly = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
    if len(poly) < 3:
        raise ValueError("a polygon needs at least 3 vertices")
    x, y = xy[:, 0], xy[:, 1]
    inside = np.zeros(len(xy), dtype=bool)
    for (xa, ya), (xb, yb) in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        # Edge straddles the horizontal ray's line (half-open rule avoids double counts).
        straddles = (ya > y) != (yb > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = xa + (y - ya) * (xb - xa) / (yb - ya)
        inside ^= straddles & (x < x_cross)
    return inside


def is_rectangle(area: Area) -> bool:
    return len(area) == 2 and all(np.isscalar(v) for v in area)


def area_bounds_m(area: Area) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) of the area."""
    if is_rectangle(area):
        width_m, height_m = float(area[0]), float(area[1])  # type: ignore[arg-type]
        return 0.0, 0.0, width_m, height_m
    poly = np.asarray(area, dtype=np.float64).reshape(-1, 2)
    return (float(poly[:, 0].min()), float(poly[:, 1].min()),
            float(poly[:, 0].max()), float(poly[:, 1].max()))


def points_in_area(xy_m: ArrayLike, area: Area) -> NDArray[np.bool_]:
    """(N,) bool: inside the closed rectangle, or inside the polygon (even-odd rule)."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    if is_rectangle(area):
        width_m, height_m = float(area[0]), float(area[1])  # type: ignore[arg-type]
        return (xy[:, 0] >= 0) & (xy[:, 0] <= width_m) & (xy[:, 1] >= 0) & (xy[:, 1] <= height_m)
    return points_in_polygon(xy, area)  # type: ignore[arg-type]


def random_boxes(
    area_w_m: float,
    area_h_m: float,
    count: int,
    min_size_m: float,
    max_size_m: float,
    seed: int,
    keep_clear_xy: tuple[float, float] | None = None,
    *,
    clear_radius_m: float = 0.0,
    max_attempts_per_box: int = 1000,
) -> tuple[Box, ...]:
    """`count` seeded random boxes inside [0, area_w_m] x [0, area_h_m].

    Exact sampling (so a seed names one map forever): rng = numpy.random.default_rng(seed);
    each attempt draws u = rng.random(4) and sets
        width  = min_size + u[0] * (max_size - min_size)   (clamped to the area width)
        height = min_size + u[1] * (max_size - min_size)   (clamped to the area height)
        x      = u[2] * (area_w - width),  y = u[3] * (area_h - height)   (south-west corner)
    An attempt is rejected, and redrawn, when the closed box comes within `clear_radius_m` of
    `keep_clear_xy` (the base). Boxes may overlap each other. After `max_attempts_per_box`
    rejections in a row, ValueError: the keep-clear point cannot be honoured.
    """
    if count < 0:
        raise ValueError("count must be >= 0")
    if not (0 < min_size_m <= max_size_m):
        raise ValueError("need 0 < min_size_m <= max_size_m")
    rng = np.random.default_rng(seed)
    boxes: list[Box] = []
    attempts = 0
    while len(boxes) < count:
        u = rng.random(4)
        width_m = min(min_size_m + u[0] * (max_size_m - min_size_m), area_w_m)
        height_m = min(min_size_m + u[1] * (max_size_m - min_size_m), area_h_m)
        box = Box(float(u[2] * (area_w_m - width_m)), float(u[3] * (area_h_m - height_m)),
                  float(width_m), float(height_m))
        if keep_clear_xy is not None:
            gap_m = point_box_distance_m(np.array(keep_clear_xy, dtype=np.float64), box)[0]
            if gap_m <= clear_radius_m:
                attempts += 1
                if attempts >= max_attempts_per_box:
                    raise ValueError(f"cannot place box {len(boxes)} clear of {keep_clear_xy}")
                continue
        attempts = 0
        boxes.append(box)
    return tuple(boxes)
