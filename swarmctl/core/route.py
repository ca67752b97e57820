"""Flight routes round obstacles too tall to fly over (pure; numpy and scipy).

A UAV flies at its layer altitude. A box blocks that layer when it is not at least
`clearance_m` below it: `top_m is None or top_m > layer_alt_m - clearance_m`
(`geometry.blocks_layer`). A route is the polyline a UAV follows from its start to its goal
in the plane, every segment of which meets no blocking box, with the geometry module's one
convention (`segments_cross_boxes`): a segment is blocked when it meets a box's open interior,
so a route may run along a wall or through a corner, exactly as a radio link may.

Why the box corners are enough (the classic visibility-graph argument): free space is the
plane minus finitely many open rectangles, so a shortest path exists and is a polyline whose
inner vertices are convex vertices of the union of the boxes (anywhere else the path could be
pulled tight and shortened). A convex vertex of a union of rectangles is a rectangle corner
not inside another rectangle (where two edges cross, the union's angle is reflex). So the
shortest route is the shortest path from start to goal in the graph over {start, goal, free
corners} whose edges are the unblocked segments between them: Dijkstra on that graph is exact.

Per set of blocking boxes the corner-to-corner part never changes, so `LayerRouter` builds it
once and keeps all-pairs shortest distances with their predecessors; a query then tests only
start->corners and corners->goal and takes the best combination with one numpy reduction.
The build is O(C^2 * B) segment tests and O(C^2) memory for C = 4 * B corners: milliseconds
for tens of boxes, about a minute for a thousand.

With `margin_m` the turns are the corners of the boxes grown by that much (legs still need
only clear the boxes themselves): a vehicle flying the route keeps that far off a building's
corner where it turns, at the price of slightly longer routes (no longer the shortest).

Errors, both ValueError subclasses: `InsideBoxError` when the start or the goal lies in the open
interior of a blocking box (the planner never puts a node there, but a UAV's reported position
can be, e.g. after a GPS glitch): the caller should not invent a path out of a building but
hold, and route again from a trusted position (or climb above the box first when its top is
known, which changes the layer's blocking set). `NoRouteError` when the goal is walled in (no
route exists at that layer). Between two nodes of one MapGraph this never happens: consecutive
radio links cross no box at all, so the radio path between them is itself a free route.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray
from scipy.sparse.csgraph import dijkstra

from swarmctl.core.geometry import DEFAULT_TOL_M, Box, blocking_boxes, boxes_array, segments_cross_boxes
from swarmctl.core.graph import MapGraph
from swarmctl.core.polygons import PolygonObstacle, segments_cross_polygons, strictly_inside_polygons

XY = tuple[float, float]
Route = tuple[XY, ...]

__all__ = ["InsideBoxError", "LayerRouter", "NoRouteError", "Route", "Router", "path_length_m", "route"]


class InsideBoxError(ValueError):
    """The start or goal of a route lies inside a box that blocks the layer."""


class NoRouteError(ValueError):
    """No free route joins start and goal at this layer (one of them is walled in)."""


def path_length_m(start_xy: Sequence[float], waypoints: Sequence[XY]) -> float:
    """Length of the polyline start -> waypoints[0] -> ... -> waypoints[-1] (plain floats:
    routes have a handful of points, and numpy's per-call overhead would dominate)."""
    return sum(math.dist(a, b) for a, b in itertools.pairwise([tuple(start_xy), *waypoints]))


def _strictly_inside(xy: NDArray[np.float64], arr: NDArray[np.float64], tol_m: float) -> NDArray[np.bool_]:
    """(N,) bool: the point lies in the open interior (shrunk by tol_m) of some box: the same
    interior that segments_cross_boxes tests, so a point it calls free is one a segment may leave."""
    if len(arr) == 0:
        return np.zeros(len(xy), dtype=bool)
    x, y = xy[:, 0:1], xy[:, 1:2]
    inside = (x > arr[:, 0] + tol_m) & (x < arr[:, 2] - tol_m) & (y > arr[:, 1] + tol_m) & (y < arr[:, 3] - tol_m)
    return np.asarray(inside.any(axis=1), dtype=bool)


@dataclass(frozen=True, eq=False)
class LayerRouter:
    """Shortest free routes round a fixed set of blocking boxes (one per layer, or per set).

    Polygon obstacles join in the same way: their vertices are corners (the argument above holds
    for any polygons: a shortest path bends only at convex vertices of the obstacles' union)."""

    boxes: tuple[Box, ...]
    tol_m: float = DEFAULT_TOL_M
    polygons: tuple[PolygonObstacle, ...] = ()
    # the turns are this far out from a box's corner, on its diagonal (legs still only have to
    # clear the boxes themselves): 0, the shortest routes, which touch the corners
    margin_m: float = 0.0
    corners_m: NDArray[np.float64] = field(init=False, repr=False)  # (C, 2) free corners
    _dist_m: NDArray[np.float64] = field(init=False, repr=False)  # (C, C) shortest corner-to-corner
    _pred: NDArray[np.int32] = field(init=False, repr=False)  # (C, C) predecessors (-9999: none)
    _arr: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        arr = boxes_array(self.boxes)
        object.__setattr__(self, "_arr", arr)
        m = self.margin_m
        out = arr + np.array([-m, -m, m, m]) if len(arr) else arr
        corners = np.concatenate([out[:, [0, 1]], out[:, [2, 1]], out[:, [0, 3]], out[:, [2, 3]]])
        if self.polygons:
            corners = np.concatenate([corners, *(p.array for p in self.polygons)])
        corners = np.unique(corners, axis=0)  # abutting boxes share corners
        corners = corners[~self._inside(corners)]
        object.__setattr__(self, "corners_m", corners)
        c = len(corners)
        if c == 0:  # no box: every route is straight and the tables are never read
            object.__setattr__(self, "_dist_m", np.zeros((0, 0)))
            object.__setattr__(self, "_pred", np.zeros((0, 0), dtype=np.int32))
            return
        i, j = np.triu_indices(c, k=1)
        free = ~self._blocked(corners[i], corners[j])
        i, j = i[free], j[free]
        w = np.hypot(*(corners[i] - corners[j]).T)
        g = sp.csr_matrix((w, (i, j)), shape=(c, c))
        dist, pred = dijkstra(g, directed=False, return_predecessors=True)
        object.__setattr__(self, "_dist_m", np.asarray(dist, dtype=np.float64).reshape(c, c))
        object.__setattr__(self, "_pred", np.asarray(pred, dtype=np.int32).reshape(c, c))

    def _blocked(self, p: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.bool_]:
        blocked = segments_cross_boxes(p, q, self.boxes, self.tol_m)
        if self.polygons:
            blocked |= segments_cross_polygons(p, q, self.polygons, self.tol_m)
        return blocked

    def _inside(self, xy: NDArray[np.float64]) -> NDArray[np.bool_]:
        inside = _strictly_inside(xy, self._arr, self.tol_m)
        if self.polygons:
            inside |= strictly_inside_polygons(xy, self.polygons, self.tol_m)
        return inside

    def route(self, start_xy: ArrayLike, goal_xy: ArrayLike) -> Route:
        """The waypoints after the start, ending at the goal, of a shortest free route."""
        return self.routes(np.asarray(start_xy, dtype=np.float64).reshape(1, 2),
                           np.asarray(goal_xy, dtype=np.float64).reshape(1, 2))[0]

    def routes(self, starts_xy: ArrayLike, goals_xy: ArrayLike) -> list[Route]:
        """`route` for many pairs at once: one straight-line test for all of them, then the
        blocked ones together (their visibility tests in one call per chunk)."""
        s = np.asarray(starts_xy, dtype=np.float64).reshape(-1, 2)
        g = np.asarray(goals_xy, dtype=np.float64).reshape(-1, 2)
        out: list[Route] = [((float(b[0]), float(b[1])),) for b in g]
        blocked = np.flatnonzero(self._blocked(s, g))
        # Only blocked pairs get here, so there is at least one box and one corner. Chunks keep
        # the (queries, C, C) table of candidate routes to about 4 million entries.
        chunk = max(1, 4_000_000 // max(1, len(self.corners_m)) ** 2)
        for k in range(0, len(blocked), chunk):
            part = blocked[k:k + chunk]
            for i, r in zip(part.tolist(), self._detours(s[part], g[part]), strict=True):
                out[i] = r
        return out

    def _detours(self, s: NDArray[np.float64], g: NDArray[np.float64]) -> list[Route]:
        for pts, what in ((s, "start"), (g, "goal")):
            bad = np.flatnonzero(self._inside(pts))
            if bad.size:
                x, y = pts[bad[0]]
                raise InsideBoxError(
                    f"route {what} ({x:.3f}, {y:.3f}) is inside an obstacle that blocks this layer "
                    "(hold and route again from a trusted position, or climb over it first)")
        c = self.corners_m
        m, n = len(s), len(c)
        # (m, n): which corners each start (goal) sees, and how far they are
        ends = np.repeat(np.concatenate([s, g]), n, axis=0)
        seen = ~self._blocked(ends, np.tile(c, (2 * m, 1))).reshape(2 * m, n)
        far = np.hypot(*(ends - np.tile(c, (2 * m, 1))).T).reshape(2 * m, n)
        d_s = np.where(seen[:m], far[:m], np.inf)
        d_g = np.where(seen[m:], far[m:], np.inf)
        # best route start -> corner a -> (shortest corner path) -> corner b -> goal, per query
        total = d_s[:, :, None] + self._dist_m[None, :, :] + d_g[:, None, :]
        best = np.argmin(total.reshape(m, n * n), axis=1)
        routes: list[Route] = []
        for q in range(m):
            a, b = divmod(int(best[q]), n)
            if not np.isfinite(total[q, a, b]):
                raise NoRouteError(f"no free route from ({s[q, 0]:.3f}, {s[q, 1]:.3f}) "
                                   f"to ({g[q, 0]:.3f}, {g[q, 1]:.3f}) at this layer")
            chain = [b]
            while chain[-1] != a:
                chain.append(int(self._pred[a, chain[-1]]))
            routes.append(self._smooth(np.vstack([s[q], c[chain[::-1]], g[q]])))
        return routes

    def _smooth(self, pts: NDArray[np.float64]) -> Route:
        """Drop every waypoint the route can skip with a free segment.

        The path is a shortest one, so a skip a -> c over waypoints is free only when they lie
        on the segment a-c (else the skip would be strictly shorter, by the triangle inequality):
        the droppable waypoints are exactly those on a straight run (several box corners on one
        line). Those are found without a segment test, and the skips are then tested once, in
        one call, as a guard against rounding (when one failed, the route is kept unsmoothed)."""
        kept = [0]
        for i in range(1, len(pts) - 1):
            (ax, ay), (bx, by), (cx, cy) = pts[kept[-1]], pts[i], pts[i + 1]
            ux, uy, vx, vy = bx - ax, by - ay, cx - bx, cy - by
            straight_run = abs(ux * vy - uy * vx) <= 1e-12 * math.hypot(ux, uy) * math.hypot(vx, vy)
            if not (straight_run and ux * vx + uy * vy > 0):
                kept.append(i)
        kept.append(len(pts) - 1)
        out = pts[kept]
        if len(kept) < len(pts) and self._blocked(out[:-1], out[1:]).any():
            out = pts
        return tuple((float(x), float(y)) for x, y in out[1:])


class Router:
    """Routes for every layer over one map's boxes; one LayerRouter per distinct blocking set,
    built on first use (layers that block the same boxes share it)."""

    def __init__(self, boxes: Sequence[Box] | MapGraph, clearance_m: float, tol_m: float = DEFAULT_TOL_M,
                 polygons: Sequence[PolygonObstacle] = (), margin_m: float = 0.0) -> None:
        if not clearance_m >= 0:
            raise ValueError(f"clearance_m must be >= 0, got {clearance_m}")
        self.boxes: tuple[Box, ...] = tuple(boxes.boxes if isinstance(boxes, MapGraph) else boxes)
        self.polygons: tuple[PolygonObstacle, ...] = tuple(boxes.polygons if isinstance(boxes, MapGraph) else polygons)
        self.clearance_m = float(clearance_m)
        self.tol_m = tol_m
        self.margin_m = float(margin_m)
        self._layers: dict[tuple[tuple[Box, ...], tuple[PolygonObstacle, ...]], LayerRouter] = {}

    def layer(self, layer_alt_m: float) -> LayerRouter:
        blocking = blocking_boxes(self.boxes, layer_alt_m, self.clearance_m)
        # a polygon blocks a layer by the same rule as a box (`geometry.blocks_layer`)
        polys = tuple(p for p in self.polygons
                      if p.top_m is None or p.top_m > layer_alt_m - self.clearance_m)
        lr = self._layers.get((blocking, polys))
        if lr is None:
            lr = self._layers[(blocking, polys)] = LayerRouter(blocking, self.tol_m, polys, self.margin_m)
        return lr

    def route(self, start_xy: ArrayLike, goal_xy: ArrayLike, layer_alt_m: float) -> Route:
        return self.layer(layer_alt_m).route(start_xy, goal_xy)


def route(
    boxes: Sequence[Box] | MapGraph,
    start_xy: ArrayLike,
    goal_xy: ArrayLike,
    layer_alt_m: float,
    clearance_m: float,
) -> Route:
    """One shortest free route (no cache: build a Router to route many)."""
    return Router(boxes, clearance_m).route(start_xy, goal_xy, layer_alt_m)
