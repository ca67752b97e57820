"""Polygon obstacles: any simple polygon (a QGC exclusion zone, a building's outline), pure numpy.

The conventions are the boxes' (`geometry.py`), so that nodes, radio links and routes treat a
polygon exactly as they treat a box:
- a point is *inside* when it lies in the closed polygon (a node on a wall is not free);
- a segment is *blocked* when it meets the open interior: grazing a wall, running along an edge
  or passing exactly through a vertex is not blocked (decided with the tolerance `tol_m`).

How a segment is tested: it is cut at every point where it touches the boundary (its crossings
with the edges, and the vertices that lie on it); between two cuts a piece lies wholly inside,
wholly outside or along the boundary, so the segment is blocked exactly when the midpoint of
some piece lies inside and more than `tol_m` from the boundary. Work is chunked so memory stays
at a few million numbers whatever the number of links or vertices.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmctl.core.geometry import DEFAULT_TOL_M, point_segment_distance_m, points_in_polygon

__all__ = [
    "PolygonObstacle",
    "point_polygon_distance_m",
    "points_in_polygons",
    "polygon_area_m2",
    "polygon_problem",
    "segment_polygon_distance_m",
    "segments_cross_polygons",
    "strictly_inside_polygons",
]

_CHUNK = 500_000  # numbers per (segments x edges) table


@dataclass(frozen=True)
class PolygonObstacle:
    """A solid obstacle bounded by a simple polygon, its vertices in either winding order.

    `top_m` as for a box: its top above the launch ground; None means taller than any layer."""

    vertices: tuple[tuple[float, float], ...]
    top_m: float | None = None

    def __post_init__(self) -> None:
        if len(self.vertices) < 3:
            raise ValueError("a polygon obstacle needs at least 3 vertices")
        if not all(math.isfinite(c) for v in self.vertices for c in v):
            raise ValueError("polygon vertices must be finite")
        if self.top_m is not None and not math.isfinite(self.top_m):
            raise ValueError(f"polygon top must be finite, got {self.top_m}")

    @property
    def array(self) -> NDArray[np.float64]:
        return np.asarray(self.vertices, dtype=np.float64).reshape(-1, 2)

    @property
    def bounds_m(self) -> tuple[float, float, float, float]:
        a = self.array
        return float(a[:, 0].min()), float(a[:, 1].min()), float(a[:, 0].max()), float(a[:, 1].max())


def polygon_area_m2(vertices: ArrayLike) -> float:
    """Unsigned area (shoelace)."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 2)
    x, y = v[:, 0], v[:, 1]
    return abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))) / 2


def _cross(ax: NDArray[np.float64], ay: NDArray[np.float64],
           bx: NDArray[np.float64], by: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(ax * by - ay * bx, dtype=np.float64)


def _meet(a1: NDArray[np.float64], b1: NDArray[np.float64], a2: NDArray[np.float64], b2: NDArray[np.float64],
          eps: float) -> NDArray[np.bool_]:
    """(K,) bool: closed segments a1-b1 and a2-b2 share a point (orientation test, eps-tolerant)."""
    def orient(o: NDArray[np.float64], s: NDArray[np.float64], e: NDArray[np.float64]) -> NDArray[np.float64]:
        return _cross(e[:, 0] - o[:, 0], e[:, 1] - o[:, 1], s[:, 0] - o[:, 0], s[:, 1] - o[:, 1])

    def on(o: NDArray[np.float64], e: NDArray[np.float64], s: NDArray[np.float64]) -> NDArray[np.bool_]:
        lo, hi = np.minimum(o, e) - eps, np.maximum(o, e) + eps
        return np.asarray((np.abs(orient(o, s, e)) <= eps * np.hypot(*(e - o).T))
                          & np.all((s >= lo) & (s <= hi), axis=1), dtype=bool)

    o1, o2 = orient(a1, a2, b1), orient(a1, b2, b1)
    o3, o4 = orient(a2, a1, b2), orient(a2, b1, b2)
    proper = (np.sign(o1) * np.sign(o2) < 0) & (np.sign(o3) * np.sign(o4) < 0)
    return np.asarray(proper | on(a1, b1, a2) | on(a1, b1, b2) | on(a2, b2, a1) | on(a2, b2, b1), dtype=bool)


def polygon_problem(vertices: Sequence[tuple[float, float]]) -> str | None:
    """Why these vertices make no simple polygon (too few, no area, edges crossing), or None.

    Edges that are not neighbours must not meet at all; neighbours meet only at their shared
    vertex (they must not fold back onto each other)."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 2)
    n = len(v)
    if n < 3:
        return "a polygon needs at least 3 vertices"
    span = float(np.ptp(v, axis=0).max()) or 1.0
    eps = 1e-9 * span
    a, b = v, np.roll(v, -1, axis=0)
    f = b - a
    if np.any(np.hypot(f[:, 0], f[:, 1]) <= eps):
        k = int(np.flatnonzero(np.hypot(f[:, 0], f[:, 1]) <= eps)[0])
        return f"vertices {k + 1} and {(k + 1) % n + 1} coincide: give each vertex once"
    g = np.roll(f, -1, axis=0)  # the next edge
    folded = (np.abs(_cross(f[:, 0], f[:, 1], g[:, 0], g[:, 1])) <= eps * np.hypot(*f.T)) \
        & (np.einsum("ij,ij->i", f, g) < 0)
    if np.any(folded):
        k = int(np.flatnonzero(folded)[0])
        return f"the polygon folds back on itself at vertex {(k + 1) % n + 1}: give a simple polygon"
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))  # the last edge neighbours the first
    i, j = i[keep], j[keep]
    for k in range(0, len(i), _CHUNK):
        ii, jj = i[k:k + _CHUNK], j[k:k + _CHUNK]
        hit = _meet(a[ii], b[ii], a[jj], b[jj], eps)
        if np.any(hit):
            h = int(np.flatnonzero(hit)[0])
            return (f"edges {int(ii[h]) + 1} and {int(jj[h]) + 1} cross or touch: give a simple polygon, "
                    "whose edges meet only at shared vertices (edge k runs from vertex k to k+1)")
    if polygon_area_m2(v) <= eps * span:
        return "the polygon has no area: its vertices lie on one line"
    return None


def _boundary_distance_m(xy: NDArray[np.float64], poly: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N,) distance from each point to the polygon's boundary."""
    out = np.full(len(xy), np.inf)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        out = np.minimum(out, point_segment_distance_m(xy, np.broadcast_to(a, xy.shape), np.broadcast_to(b, xy.shape)))
    return out


def points_in_polygons(xy_m: ArrayLike, polygons: Sequence[PolygonObstacle],
                       tol_m: float = DEFAULT_TOL_M) -> NDArray[np.bool_]:
    """(N,) bool: the point lies in the closed region of at least one polygon."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    inside = np.zeros(len(xy), dtype=bool)
    for poly in polygons:
        x0, y0, x1, y1 = poly.bounds_m
        cand = np.flatnonzero(~inside & (xy[:, 0] >= x0 - tol_m) & (xy[:, 0] <= x1 + tol_m)
                              & (xy[:, 1] >= y0 - tol_m) & (xy[:, 1] <= y1 + tol_m))
        if cand.size:
            pts = xy[cand]
            inside[cand] = points_in_polygon(pts, poly.vertices) | (_boundary_distance_m(pts, poly.array) <= tol_m)
    return inside


def strictly_inside_polygons(xy_m: ArrayLike, polygons: Sequence[PolygonObstacle],
                             tol_m: float = DEFAULT_TOL_M) -> NDArray[np.bool_]:
    """(N,) bool: the point lies in the open interior (more than tol_m inside) of some polygon."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    inside = np.zeros(len(xy), dtype=bool)
    for poly in polygons:
        x0, y0, x1, y1 = poly.bounds_m
        cand = np.flatnonzero(~inside & (xy[:, 0] > x0) & (xy[:, 0] < x1) & (xy[:, 1] > y0) & (xy[:, 1] < y1))
        if cand.size:
            pts = xy[cand]
            inside[cand] = points_in_polygon(pts, poly.vertices) & (_boundary_distance_m(pts, poly.array) > tol_m)
    return inside


def _cuts(p: NDArray[np.float64], q: NDArray[np.float64], poly: NDArray[np.float64],
          tol_m: float) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """(segment index, t) of every point where segment p->q touches the polygon's boundary."""
    d = q - p
    a, b = poly, np.roll(poly, -1, axis=0)
    f = b - a
    m = len(p)
    len2 = np.einsum("ij,ij->i", d, d)
    # crossings with edges that are not parallel to the segment
    denom = d[:, None, 0] * f[None, :, 1] - d[:, None, 1] * f[None, :, 0]  # (m, V)
    ap_x = a[None, :, 0] - p[:, None, 0]
    ap_y = a[None, :, 1] - p[:, None, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ap_x * f[None, :, 1] - ap_y * f[None, :, 0]) / denom
        u = (ap_x * d[:, None, 1] - ap_y * d[:, None, 0]) / denom
    slack = (tol_m / np.maximum(np.hypot(f[:, 0], f[:, 1]), tol_m))[None, :]  # tol_m along each edge
    ok = (np.abs(denom) > 0) & (t >= 0) & (t <= 1) & (u >= -slack) & (u <= 1 + slack)
    si, ei = np.nonzero(ok)
    # vertices lying on the segment (this also catches edges running along it)
    with np.errstate(divide="ignore", invalid="ignore"):
        tv = ((a[None, :, 0] - p[:, None, 0]) * d[:, None, 0] + (a[None, :, 1] - p[:, None, 1]) * d[:, None, 1]) \
            / len2[:, None]
    tv = np.clip(np.nan_to_num(tv), 0.0, 1.0)
    gap = np.hypot(p[:, None, 0] + tv * d[:, None, 0] - a[None, :, 0],
                   p[:, None, 1] + tv * d[:, None, 1] - a[None, :, 1])
    vi, vj = np.nonzero(gap <= tol_m)
    seg = np.concatenate([si, vi, np.arange(m), np.arange(m)]).astype(np.int64)
    ts = np.concatenate([t[si, ei], tv[vi, vj], np.zeros(m), np.ones(m)])
    return seg, ts


def segments_cross_polygons(p_xy: ArrayLike, q_xy: ArrayLike, polygons: Sequence[PolygonObstacle],
                            tol_m: float = DEFAULT_TOL_M) -> NDArray[np.bool_]:
    """(M,) bool: segment p->q meets the open interior of at least one polygon."""
    p = np.asarray(p_xy, dtype=np.float64).reshape(-1, 2)
    q = np.asarray(q_xy, dtype=np.float64).reshape(-1, 2)
    blocked = np.zeros(len(p), dtype=bool)
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    for poly in polygons:
        x0, y0, x1, y1 = poly.bounds_m
        cand = np.flatnonzero(~blocked & (hi[:, 0] > x0) & (lo[:, 0] < x1) & (hi[:, 1] > y0) & (lo[:, 1] < y1))
        arr = poly.array
        step = max(1, _CHUNK // len(arr))
        for k in range(0, len(cand), step):
            part = cand[k:k + step]
            blocked[part] = _cross_one(p[part], q[part], arr, tol_m)
    return blocked


def _cross_one(p: NDArray[np.float64], q: NDArray[np.float64], poly: NDArray[np.float64],
               tol_m: float) -> NDArray[np.bool_]:
    seg, ts = _cuts(p, q, poly, tol_m)
    order = np.lexsort((ts, seg))
    seg, ts = seg[order], ts[order]
    same = seg[1:] == seg[:-1]
    d = q - p
    length = np.hypot(d[:, 0], d[:, 1])
    piece = same & ((ts[1:] - ts[:-1]) * length[seg[1:]] > tol_m)
    s = seg[1:][piece]
    tm = 0.5 * (ts[1:][piece] + ts[:-1][piece])
    mid = p[s] + tm[:, None] * d[s]
    out = np.zeros(len(p), dtype=bool)
    if len(mid):
        inside = points_in_polygon(mid, [(float(x), float(y)) for x, y in poly])
        inside &= _boundary_distance_m(mid, poly) > tol_m
        out[s[inside]] = True
    short = np.flatnonzero(length <= tol_m)  # a point, not a segment: is it inside?
    if short.size:
        pt = p[short]
        out[short] = points_in_polygon(pt, [(float(x), float(y)) for x, y in poly]) \
            & (_boundary_distance_m(pt, poly) > tol_m)
    return out


def point_polygon_distance_m(xy_m: ArrayLike, poly: PolygonObstacle) -> NDArray[np.float64]:
    """(N,) distance from each point to the closed polygon (0 inside)."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    arr = poly.array
    return np.where(points_in_polygon(xy, poly.vertices), 0.0, _boundary_distance_m(xy, arr))


def segment_polygon_distance_m(p_xy: ArrayLike, q_xy: ArrayLike, poly: PolygonObstacle,
                               tol_m: float = DEFAULT_TOL_M) -> NDArray[np.float64]:
    """(M,) shortest distance between segment p->q and the solid polygon (0 when they meet).

    Apart, two closed sets bounded by segments are closest between an endpoint of one and a
    segment of the other: the segment's ends against every edge, every vertex against the
    segment. They meet when the segment touches the boundary or starts inside."""
    p = np.asarray(p_xy, dtype=np.float64).reshape(-1, 2)
    q = np.asarray(q_xy, dtype=np.float64).reshape(-1, 2)
    arr = poly.array
    dist = np.minimum(_boundary_distance_m(p, arr), _boundary_distance_m(q, arr))
    for v in arr:
        dist = np.minimum(dist, point_segment_distance_m(v, p, q))
    meets = points_in_polygon(p, poly.vertices) | (dist <= tol_m)
    step = max(1, _CHUNK // len(arr))
    for k in range(0, len(p), step):
        seg, _ = _cuts(p[k:k + step], q[k:k + step], arr, tol_m)
        # beyond the two ends (t = 0 and 1) that every segment gets, a cut is a boundary contact
        meets[k:k + step] |= np.bincount(seg, minlength=len(p[k:k + step])) > 2
    return np.where(meets, 0.0, dist)
