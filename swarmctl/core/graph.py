"""MapGraph: grid nodes, radio links and their c_comm, stored as flat arrays built once.

The chapter's section "Communication Cost and Map Discretization": nodes discretise the area,
a directed edge (n, n') exists wherever f_comm(n, n') = 1 (distance <= range and no obstacle
in between), and c_comm is positive, monotone in distance, 0 at distance 0 and max_cost at
the range, plus a penalty for obstacles near the link. Edges are stored in CSR form (rows =
tail node, sorted heads within a row) so solvers read them as three numpy arrays.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal, Protocol

import networkx as nx
import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from swarmctl.core.geometry import (
    Area,
    Box,
    XWindow,
    area_bounds_m,
    point_box_distance_m,
    points_in_area,
    points_in_boxes,
    segment_box_distance_m,
    segments_cross_boxes,
)
from swarmctl.core.polygons import (
    PolygonObstacle,
    point_polygon_distance_m,
    points_in_polygons,
    segment_polygon_distance_m,
    segments_cross_polygons,
)

# Links up to range_m * (1 + RANGE_REL_EPS) count as in range, so a link of exactly range_m
# (e.g. 10 m on a 5 m grid) is not lost to rounding in the distance computation.
RANGE_REL_EPS = 1e-9


class CommModel(Protocol):
    """How much a radio link p -> q costs. Pluggable: build_map_graph only calls these."""

    @property
    def range_m(self) -> float: ...

    def edge_costs(
        self, p_xy: NDArray[np.float64], q_xy: NDArray[np.float64], boxes: Sequence[Box],
        polygons: Sequence[PolygonObstacle] = (),
    ) -> NDArray[np.float64]:
        """(M,) nonnegative cost per link p[i] -> q[i]; links are in range and unblocked."""
        ...


@dataclass(frozen=True)
class LinearCommModel:
    """c = max_cost * d / range_m + obstacle_penalty * (obstacles within penalty_radius_m).

    A polygon obstacle counts once, as a box does, whatever its number of vertices.

    `penalty_reference` says what "within penalty_radius_m of the link" is measured from:
    "segment" (the whole link, the literal reading of the issue) or "midpoint" (the link's
    midpoint, the variant chapter-results.md reports near the chapter's naive row). See
    docs/chapter.md for the measured difference.
    """

    range_m: float = 12.0
    max_cost: float = 10.0
    obstacle_penalty: float = 2.0
    penalty_radius_m: float = 3.0
    penalty_reference: Literal["segment", "midpoint"] = "segment"

    def __post_init__(self) -> None:
        if not self.range_m > 0:
            raise ValueError("range_m must be positive")
        if self.max_cost < 0 or self.obstacle_penalty < 0 or self.penalty_radius_m < 0:
            raise ValueError("max_cost, obstacle_penalty and penalty_radius_m must be >= 0")
        if self.penalty_reference not in ("segment", "midpoint"):
            raise ValueError("penalty_reference must be 'segment' or 'midpoint'")

    def obstacle_counts(self, p_xy: ArrayLike, q_xy: ArrayLike, boxes: Sequence[Box],
                        polygons: Sequence[PolygonObstacle] = ()) -> NDArray[np.int64]:
        """(M,) number of boxes and polygons within penalty_radius_m of each link."""
        p = np.asarray(p_xy, dtype=np.float64).reshape(-1, 2)
        q = np.asarray(q_xy, dtype=np.float64).reshape(-1, 2)
        counts = np.zeros(len(p), dtype=np.int64)
        mid = 0.5 * (p + q)
        lo = mid if self.penalty_reference == "midpoint" else np.minimum(p, q)
        hi = mid if self.penalty_reference == "midpoint" else np.maximum(p, q)
        r = self.penalty_radius_m
        window = XWindow(lo[:, 0], hi[:, 0]) if len(boxes) > 1 else None
        for box in boxes:
            # Only links whose bounding box reaches the box grown by r can be within r of it;
            # the x window narrows that test to the links near the box (a 1 km map with 100
            # boxes: ~0.1 s instead of ~1 s), with the same links found.
            sub = window.overlapping(box.x_m - r, box.x_max_m + r) if window is not None else np.arange(len(lo))
            sel = (
                (hi[sub, 0] >= box.x_m - r) & (lo[sub, 0] <= box.x_max_m + r)
                & (hi[sub, 1] >= box.y_m - r) & (lo[sub, 1] <= box.y_max_m + r)
            )
            cand = sub[sel]
            if cand.size == 0:
                continue
            if self.penalty_reference == "midpoint":
                gap_m = point_box_distance_m(mid[cand], box)
            else:
                gap_m = segment_box_distance_m(p[cand], q[cand], box)
            counts[cand] += gap_m <= r
        for poly in polygons:
            x0, y0, x1, y1 = poly.bounds_m
            cand = np.flatnonzero((hi[:, 0] >= x0 - r) & (lo[:, 0] <= x1 + r)
                                  & (hi[:, 1] >= y0 - r) & (lo[:, 1] <= y1 + r))
            if cand.size == 0:
                continue
            if self.penalty_reference == "midpoint":
                gap_m = point_polygon_distance_m(mid[cand], poly)
            else:
                gap_m = segment_polygon_distance_m(p[cand], q[cand], poly)
            counts[cand] += gap_m <= r
        return counts

    def edge_costs(self, p_xy: ArrayLike, q_xy: ArrayLike, boxes: Sequence[Box],
                   polygons: Sequence[PolygonObstacle] = ()) -> NDArray[np.float64]:
        p = np.asarray(p_xy, dtype=np.float64).reshape(-1, 2)
        q = np.asarray(q_xy, dtype=np.float64).reshape(-1, 2)
        d_m = np.hypot(q[:, 0] - p[:, 0], q[:, 1] - p[:, 1])
        return self.max_cost * d_m / self.range_m + self.obstacle_penalty * self.obstacle_counts(p, q, boxes, polygons)


@dataclass(frozen=True, eq=False)
class MapGraph:
    """The discretised map. Node ids are 0..N-1 in row-major order from the south-west.

    Arrays are read-only. `indptr`/`indices`/`c_comm` are the CSR edge list: the edges leaving
    node n are positions indptr[n]:indptr[n+1], heads indices[...] sorted ascending.
    """

    xy_m: NDArray[np.float64]  # (N, 2) node positions
    base: int  # node of the base station
    indptr: NDArray[np.int64]  # (N+1,)
    indices: NDArray[np.int64]  # (E,) edge heads
    c_comm: NDArray[np.float64]  # (E,) communication cost per edge
    boxes: tuple[Box, ...]
    spacing_m: float
    range_m: float
    polygons: tuple[PolygonObstacle, ...] = ()  # polygon obstacles, as the boxes
    hop_from_base: NDArray[np.int64] = field(init=False)  # (N,) BFS hops over the comm graph
    tails: NDArray[np.int64] = field(init=False)  # (E,) edge tails (CSR rows expanded)
    _tree: cKDTree = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = len(self.xy_m)
        if len(self.indptr) != n + 1 or not 0 <= self.base < n:
            raise ValueError("inconsistent MapGraph arrays")
        tails = np.repeat(np.arange(n, dtype=np.int64), np.diff(self.indptr))
        object.__setattr__(self, "tails", tails)
        object.__setattr__(self, "hop_from_base", bfs_hops(self.indptr, self.indices, self.base))
        object.__setattr__(self, "_tree", cKDTree(self.xy_m))
        for name in ("xy_m", "indptr", "indices", "c_comm", "hop_from_base", "tails"):
            getattr(self, name).flags.writeable = False

    @property
    def n_nodes(self) -> int:
        return len(self.xy_m)

    @property
    def n_edges(self) -> int:
        return len(self.indices)

    def edge_slice(self, n: int) -> slice:
        """Positions in indices/c_comm of the edges leaving n."""
        return slice(int(self.indptr[n]), int(self.indptr[n + 1]))

    def neighbors(self, n: int) -> NDArray[np.int64]:
        """Heads of the edges leaving n, ascending."""
        return self.indices[self.edge_slice(n)]

    def edge_index(self, u: int, v: int) -> int:
        """Position of edge u -> v in indices/c_comm, or -1 when there is no such edge."""
        sl = self.edge_slice(u)
        row = self.indices[sl]
        k = int(np.searchsorted(row, v))
        return sl.start + k if k < len(row) and row[k] == v else -1

    def has_edge(self, u: int, v: int) -> bool:
        return self.edge_index(u, v) >= 0

    def edge_cost(self, u: int, v: int) -> float:
        """c_comm of edge u -> v; KeyError when there is no such edge."""
        e = self.edge_index(u, v)
        if e < 0:
            raise KeyError((u, v))
        return float(self.c_comm[e])

    def nearest_node(self, x_m: float, y_m: float) -> int:
        return int(self._tree.query([x_m, y_m])[1])

    def as_csr(self) -> sp.csr_matrix:
        """(N, N) sparse matrix of c_comm (all stored values > 0: no self loops)."""
        return sp.csr_matrix((self.c_comm, self.indices, self.indptr), shape=(self.n_nodes, self.n_nodes))

    def to_networkx(self) -> nx.DiGraph[int]:
        """A DiGraph for inspection and tests: node attr `pos`, `hop`; edge attr `c_comm`."""
        g: nx.DiGraph[int] = nx.DiGraph()
        for n, (x, y) in enumerate(self.xy_m.tolist()):
            g.add_node(n, pos=(x, y), hop=int(self.hop_from_base[n]))
        g.add_weighted_edges_from(
            zip(self.tails.tolist(), self.indices.tolist(), self.c_comm.tolist(), strict=True), weight="c_comm"
        )
        return g


def bfs_hops(indptr: NDArray[np.int64], indices: NDArray[np.int64], source: int) -> NDArray[np.int64]:
    """(N,) hop distance from `source` over the CSR graph; -1 where unreachable.

    Level-synchronous BFS: one numpy step per level, so ~diameter Python iterations.
    """
    n = len(indptr) - 1
    hops = np.full(n, -1, dtype=np.int64)
    hops[source] = 0
    frontier = np.array([source], dtype=np.int64)
    level = 0
    while frontier.size:
        level += 1
        starts, ends = indptr[frontier], indptr[frontier + 1]
        counts = ends - starts
        # Gather every out-edge of the frontier without a Python loop over nodes.
        offsets = np.repeat(starts - np.cumsum(counts) + counts, counts) + np.arange(counts.sum())
        heads = np.unique(indices[offsets])
        frontier = heads[hops[heads] < 0]
        hops[frontier] = level
    return hops


def hops_to_nearest(indptr: NDArray[np.int64], indices: NDArray[np.int64], sources: NDArray[np.int64],
                    allowed: NDArray[np.bool_], at: NDArray[np.int64]) -> NDArray[np.int64]:
    """(len(at),) hops from the nearest of `sources` to each node of `at`, moving along edges
    between `allowed` nodes only (sources must be allowed); -1 where none is reached.

    Level-synchronous multi-source BFS that stops as soon as every node of `at` has its
    distance: BFS levels are final when assigned, so stopping early changes no answer, and the
    nodes asked about usually lie a few hops from the sources.
    """
    hops = np.where(allowed, -1, -2)  # -2: never entered
    hops[sources] = 0
    frontier = np.unique(sources)
    need = at[hops[at] < 0]
    level = 0
    while need.size and frontier.size:
        level += 1
        starts = indptr[frontier]
        counts = indptr[frontier + 1] - starts
        offsets = np.repeat(starts - np.cumsum(counts) + counts, counts) + np.arange(counts.sum())
        heads = indices[offsets]
        new = heads[hops[heads] == -1]
        hops[new] = level
        # each node once: np.unique for a small front, a scan of the map for a wide one
        frontier = np.unique(new) if new.size * 64 < len(hops) else np.flatnonzero(hops == level)
        need = need[hops[need] < 0]
    out: NDArray[np.int64] = np.maximum(hops[at], -1)
    return out


def grid_points_m(area: Area, spacing_m: float) -> NDArray[np.float64]:
    """Lattice spacing/2 + i*spacing (i integer) covering the area's bounding box, row-major
    from the south-west (y outer, x inner), filtered to the area.

    The lattice is anchored at the origin, not at the polygon's corner, so a polygon equal to
    the rectangle (w, h) gives exactly the rectangle's nodes.
    """
    if not spacing_m > 0:
        raise ValueError("spacing_m must be positive")
    x0, y0, x1, y1 = area_bounds_m(area)
    half = spacing_m / 2
    i = np.arange(math.floor((x0 - half) / spacing_m), math.ceil((x1 - half) / spacing_m) + 1)
    j = np.arange(math.floor((y0 - half) / spacing_m), math.ceil((y1 - half) / spacing_m) + 1)
    xs, ys = half + i * spacing_m, half + j * spacing_m
    gx, gy = np.meshgrid(xs, ys)  # shape (len(ys), len(xs)): row-major from south-west
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    return xy[points_in_area(xy, area)]


def build_map_graph(
    area: Area,
    spacing_m: float,
    base_xy_m: tuple[float, float],
    boxes: Sequence[Box],
    comm_model: CommModel,
    polygons: Sequence[PolygonObstacle] = (),
) -> MapGraph:
    """Nodes on the grid inside the area and outside the obstacles (boxes and polygons), links
    where f_comm = 1, then only the part reachable from the base (snapped to its nearest free node)."""
    boxes = tuple(boxes)
    polygons = tuple(polygons)
    xy = grid_points_m(area, spacing_m)
    xy = xy[~points_in_boxes(xy, boxes)]
    if polygons:
        xy = xy[~points_in_polygons(xy, polygons)]
    if len(xy) == 0:
        raise ValueError("no free grid node in the area")
    tree = cKDTree(xy)
    base_free = int(tree.query(np.asarray(base_xy_m, dtype=np.float64))[1])

    range_m = float(comm_model.range_m)
    pairs = tree.query_pairs(r=range_m * (1 + RANGE_REL_EPS), output_type="ndarray")
    pairs = pairs.reshape(-1, 2).astype(np.int64)
    pairs = pairs[~segments_cross_boxes(xy[pairs[:, 0]], xy[pairs[:, 1]], boxes)]
    if polygons:
        pairs = pairs[~segments_cross_polygons(xy[pairs[:, 0]], xy[pairs[:, 1]], polygons)]
    # Directed edges both ways; a CommModel may be asymmetric, so cost each direction.
    tails = np.concatenate([pairs[:, 0], pairs[:, 1]])
    heads = np.concatenate([pairs[:, 1], pairs[:, 0]])

    n_free = len(xy)
    hops = bfs_hops(*_csr_structure(n_free, tails, heads), base_free)
    keep = hops >= 0
    new_id = np.cumsum(keep) - 1  # compact ids, same (row-major) order
    edge_keep = keep[tails]  # a kept tail's heads are kept too (same component)
    tails, heads = new_id[tails[edge_keep]], new_id[heads[edge_keep]]
    xy = xy[keep]
    n = len(xy)
    indptr, order = _csr_order(n, tails, heads)
    tails, heads = tails[order], heads[order]
    # a model without polygon support is still called the old way on maps without polygons
    costs = comm_model.edge_costs(xy[tails], xy[heads], boxes, polygons) if polygons else \
        comm_model.edge_costs(xy[tails], xy[heads], boxes)
    c_comm = np.asarray(costs, dtype=np.float64)
    if c_comm.shape != heads.shape or np.any(~np.isfinite(c_comm)) or np.any(c_comm < 0):
        raise ValueError("comm model must return one finite nonnegative cost per edge")
    return MapGraph(
        xy_m=xy,
        base=int(new_id[base_free]),
        indptr=indptr,
        indices=heads,
        c_comm=c_comm,
        boxes=boxes,
        spacing_m=float(spacing_m),
        range_m=range_m,
        polygons=polygons,
    )


def _csr_order(
    n: int, tails: NDArray[np.int64], heads: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.intp]]:
    """indptr and the permutation that sorts edges by (tail, head)."""
    order = np.lexsort((heads, tails))
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(tails, minlength=n), out=indptr[1:])
    return indptr, order


def _csr_structure(
    n: int, tails: NDArray[np.int64], heads: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    indptr, order = _csr_order(n, tails, heads)
    return indptr, heads[order]


def tether_lower_bound(hop_from_base: ArrayLike, k_uavs: int, min_visits: int = 1) -> int:
    """Rounds needed at least to visit every non-base node `min_visits` times with K UAVs.

    A chain base, n_1, ..., n_K has n_i at hop distance <= i from the base, so at most K-j+1
    of its positions can sit at hop >= j; nodes at hop >= j thus need
    ceil(min_visits * |{hop >= j}| / (K - j + 1)) rounds. The bound is the max over j = 1..K.
    Nodes at hop > K can never be visited; they are counted in j = K, and the caller should
    check `hop_from_base.max() <= k_uavs` for feasibility.
    """
    if k_uavs < 1:
        raise ValueError("k_uavs must be >= 1")
    hops = np.asarray(hop_from_base)
    best = 0
    for j in range(1, k_uavs + 1):
        far = int(np.count_nonzero(hops >= j))
        best = max(best, -(-min_visits * far // (k_uavs - j + 1)))
    return best
