"""The stage certificate of `transition`, on arrays: two configurations of the same UAVs, a (where
they are) and b (where they go), and every stage between mixtures of the two.

A mixture is a mask: UAV i stands at b_i where the mask is set, else at a_i. A stage moves the
UAVs of `moving` from a to b while those of `done` stand at b and the others at a. Whether two
UAVs are linked in a mixture depends only on which end each of them is at, so four (n, n) link
tables (a-a, a-b, b-a, b-b) precomputed once answer every stage of every subset and sequence
with a few mask selections and a breadth-first search over at most n UAVs; the same goes for the
separation: the closest approach of two straight synchronised moves, of a move and a UAV
standing at either end, and the static distances.

**What a check costs** (250 UAVs: a plan asks some 500 stages, most of them of the grouped
search). The separation tables are read once, for the few pairs nearer than the minimum
(usually none: the layers keep UAVs apart, and a pair its height gap alone keeps apart is not
even measured); a stage keeps the separation when none of those pairs has, in it, the roles of
its table (`separation_ok`). The grouped search grows a stage a
mover at a time (`Ends.group`): a mover changes only its own links, so the stage graph keeps the
breadth-first path from the base to the master unless the mover is on it and loses a link of
it, and only then is the graph filled again. Every shortcut gives the verdict of the plain
check, and tests/core/test_transition_fast.py holds them to it.

**Bounded asynchrony.** Real vehicles do not keep the common schedule: a stage's next goto goes
out once a UAV is within the arrival tolerance of its last end, PX4 holds a position to a few
decimetres, the gotos of one stage leave a few milliseconds apart, and a UAV speeds up and
brakes instead of flying its line at one speed. `Asynchrony` bounds how far each UAV may be
from its place on the schedule (`slack_m`); a link then counts only when it is within range less
both ends' slack (a base link: less the UAV's), so a link certified on the schedule holds for
any vehicle within its slack, by the triangle inequality. The acceleration term: a move of d
flown from rest to rest with acceleration a and braking b in the time T it is given lags or
leads the straight schedule a + (t / T)(b - a) by at most (d / T)^2 / (2 b) (the average speed
squared over twice the braking; the largest gap is where the vehicle reaches that average
speed), and T is never shorter than the mover's own time at cruise speed, so
(d / T(d))^2 / (2 b) bounds it in every stage. A mover that would need less than the minimum
speed flies at it and arrives early instead: by d (1 - d / (min_speed T)) at most, T the longest
stage it can be part of (the longest move's), which is 0 for a move long enough never to be
slowed that far and never more than min_speed T / 4. Slower stages lag less (the square of the
average speed), which is why `transition.plan_transition` tries slower paces before it gives up.
`tests/core/test_transition_asynchrony.py` checks the bound against the stub's kinematics and
flies certified stages through it.

**Boxes in the way.** A box blocks radio whatever its height (as the planner's links read it);
with `boxes` a link counts at rest only when its segment crosses none, and while a stage moves
only when the plan-view convex hull of both UAVs' legs' ends (where the link's segment is at
every instant, whoever is where on its leg) meets none, tested exactly by separating axes (the
hull's edges are among the six pairs of its four points): it holds for every stage between the
two ends. The segments are exact: a vehicle's cross-track error (PX4: decimetres)
near a box is not in the certificate, which is why a route turns `route.LayerRouter.margin_m`
off a box's corner (a UAV waiting exactly at a corner is as often inside it as outside).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from .geometry import Box, segments_cross_boxes

__all__ = ["Asynchrony", "Ends", "Mask", "closest_m", "reaches"]

Mask = NDArray[np.bool_]
OVERSHOOT_M = 0.01  # a move may end a little past its goal (the stub's point mass: millimetres)
Array = NDArray[np.float64]


def _norm(x: Array, y: Array, z: Array) -> Array:
    """sqrt(x^2 + y^2 + z^2), summed x + y + z in that order: the same floats as summing the
    (..., 3) squares over their last axis (numpy adds a row of three left to right), at a
    fraction of the cost; tests/core/test_transition_fast.py holds the two to equality."""
    out = x * x
    out += y * y
    out += z * z
    return np.sqrt(out, out=out)


def _pair_dist(p: Array, q: Array) -> Array:
    """(n, m): |p_i - q_j|, one (n, m) array per coordinate."""
    x, y, z = (np.subtract.outer(p[:, k], q[:, k]) for k in range(3))
    return _norm(x, y, z)


def _closest_table(d0: tuple[Array, Array, Array], dd: tuple[Array, Array, Array]) -> Array:
    """`closest_m` with each coordinate in an array of its own (the same floats, summed in the
    same order; see `_norm`)."""
    vv = dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2]
    dot = d0[0] * dd[0] + d0[1] * dd[1] + d0[2] * dd[2]
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(vv > 0, -dot / np.where(vv > 0, vv, 1.0), 0.0)
    s = np.clip(s, 0.0, 1.0)
    x, y, z = (d0[k] + s * dd[k] for k in range(3))
    return _norm(x, y, z)


def closest_m(d0: Array, dd: Array) -> Array:
    """Closest approach of relative positions d0 + s dd, s in [0, 1] (last axis: coordinates)."""
    vv = (dd * dd).sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(vv > 0, -(d0 * dd).sum(axis=-1) / np.where(vv > 0, vv, 1.0), 0.0)
    s = np.clip(s, 0.0, 1.0)
    return np.asarray(np.sqrt(((d0 + s[..., None] * dd) ** 2).sum(axis=-1)), dtype=np.float64)


def reaches(adj: Mask, base: Mask, target: int) -> bool:
    """Breadth first from the base (its neighbours `base`) over the UAV adjacency `adj`."""
    seen = base.copy()
    frontier = base.copy()
    while frontier.any():
        if seen[target]:
            return True
        nxt = adj[frontier].any(axis=0) & ~seen
        seen |= nxt
        frontier = nxt
    return bool(seen[target])


@dataclass(frozen=True)
class Asynchrony:
    """How far a real vehicle may stray from the synchronised schedule (see the module)."""

    arrive_m: float = 0.0  # a UAV counts as at an end within this of it
    tracking_m: float = 0.0  # PX4's position error about its setpoint
    skew_s: float = 0.0  # how far apart the gotos of one stage may leave
    cruise_m_s: float = 1.0
    accel_m_s2: float | None = None  # None: no acceleration model (moves at one speed)
    brake_m_s2: float | None = None  # the softest braking; default: accel_m_s2
    min_speed_m_s: float = 0.5

    def _move_s(self, d_m: Array) -> Array:
        a = self.accel_m_s2
        return np.asarray(d_m / self.cruise_m_s + (self.cruise_m_s / a if a else 0.0), dtype=np.float64)

    def lag_m(self, d_m: Array) -> Array:
        """Per move of length d (a stage's legs): the most it may lag or lead the schedule."""
        d = np.asarray(d_m, dtype=np.float64)
        if self.accel_m_s2 is None or not d.size:
            return np.zeros_like(d)
        brake = self.brake_m_s2 or self.accel_m_s2
        longest_s = float(self._move_s(d.max(initial=0.0)))
        with np.errstate(invalid="ignore", divide="ignore"):
            own = np.where(d > 0, (d / self._move_s(d)) ** 2 / (2.0 * brake), 0.0)
        v_min = self.min_speed_m_s
        early = np.maximum(d * (1.0 - d / (v_min * longest_s)), 0.0) if longest_s > 0 else np.zeros_like(d)
        early = np.where(early > 0, early + v_min**2 / (2.0 * brake), 0.0)  # plus its own lag at v_min
        return np.asarray(np.minimum(d, np.maximum(own, early)) + OVERSHOOT_M, dtype=np.float64)

    def slack_m(self, a: Array, b: Array, in_motion: bool = True) -> Array:
        """(n,): each UAV's allowance between configurations a and b: at rest, the arrival and
        the tracking; in motion a mover's also covers its lag and a late goto."""
        d = np.sqrt(((b - a) ** 2).sum(axis=1))
        moving = (d > 1e-6) & in_motion
        late = self.skew_s * self.cruise_m_s
        return np.asarray(self.arrive_m + self.tracking_m + np.where(moving, self.lag_m(d) + late, 0.0),
                          dtype=np.float64)


def _clear(p: Array, q: Array, boxes: tuple[Box, ...]) -> Mask:
    """(n, m): the segment p_i - q_j (plan view) crosses no box."""
    n, m = len(p), len(q)
    pp = np.broadcast_to(p[:, None, :2], (n, m, 2)).reshape(-1, 2)
    qq = np.broadcast_to(q[None, :, :2], (n, m, 2)).reshape(-1, 2)
    return np.asarray(~segments_cross_boxes(pp, qq, boxes).reshape(n, m), dtype=bool)


def _hull_hits(pts: Array, boxes: tuple[Box, ...], tol_m: float = 1e-9) -> Mask:
    """(...): the convex hull of the plan-view points pts (..., m, 2) meets the open interior of
    some box. Separating axes: the two of the boxes and the normals of every pair of points
    (which include the hull's edges); disjoint when one of them separates the projections."""
    m = pts.shape[-2]
    pairs = [(i, j) for i in range(m) for j in range(i + 1, m)]
    d = np.stack([pts[..., j, :] - pts[..., i, :] for i, j in pairs], axis=-2)  # (..., k, 2)
    normals = np.concatenate([np.stack([-d[..., 1], d[..., 0]], axis=-1),
                              np.broadcast_to(np.eye(2), (*pts.shape[:-2], 2, 2))], axis=-2)  # (..., k + 2, 2)
    proj = np.einsum("...ad,...pd->...ap", normals, pts)  # (..., axes, m)
    p_lo, p_hi = proj.min(axis=-1), proj.max(axis=-1)
    hit = np.zeros(pts.shape[:-2], dtype=bool)
    for b in boxes:
        corners = np.array([[b.x_m, b.y_m], [b.x_max_m, b.y_m], [b.x_max_m, b.y_max_m], [b.x_m, b.y_max_m]])
        c = np.einsum("...ad,pd->...ap", normals, corners)
        c_lo, c_hi = c.min(axis=-1), c.max(axis=-1)
        # a zero normal (two equal points) projects everything to 0: it separates nothing
        zero = (np.abs(normals) < 1e-12).all(axis=-1)
        apart = ((p_hi <= c_lo + tol_m) | (c_hi <= p_lo + tol_m)) & ~zero
        hit |= ~apart.any(axis=-1)
    return hit


_BOX_CACHE: dict[tuple[bytes, bytes, bytes, tuple[Box, ...], bool], tuple[Mask, Mask, Mask, Mask, Mask]] = {}


def _box_clear(a: Array, b: Array, base: Array, boxes: tuple[Box, ...],
               in_motion: bool) -> tuple[Mask, Mask, Mask, Mask, Mask]:
    """(a-a, a-b, b-b, base-a, base-b): the links the boxes leave, at rest (each link's segment)
    or in motion (the hull of its ends' legs). Remembered for the last few hundred pairs of
    configurations: a transition's searches ask about the same ends many times over."""
    key = (a[:, :2].tobytes(), b[:, :2].tobytes(), base[:2].tobytes(), boxes, in_motion)
    hit = _BOX_CACHE.get(key)
    if hit is not None:
        return hit
    if in_motion:  # wherever the link can be while its ends fly their legs
        ends = np.stack([a[:, :2], b[:, :2]], axis=1)  # (n, 2, 2)
        n = len(ends)
        four = np.concatenate([np.broadcast_to(ends[:, None], (n, n, 2, 2)),
                               np.broadcast_to(ends[None, :], (n, n, 2, 2))], axis=2)  # (n, n, 4, 2)
        pair = ~_hull_hits(four, boxes)
        three = np.concatenate([ends, np.broadcast_to(base[:2], (n, 1, 2))], axis=1)  # (n, 3, 2)
        to_base = ~_hull_hits(three, boxes)
        hit = (pair, pair, pair, to_base, to_base)
    else:
        hit = (_clear(a, a, boxes), _clear(a, b, boxes), _clear(b, b, boxes),
               _clear(base[None, :], a, boxes)[0], _clear(base[None, :], b, boxes)[0])
    if len(_BOX_CACHE) >= 512:
        _BOX_CACHE.clear()
    _BOX_CACHE[key] = hit
    return hit


def _pick(x: Mask, aa: NDArray[np.generic], ab: NDArray[np.generic], ba: NDArray[np.generic],
          bb: NDArray[np.generic]) -> NDArray[np.generic]:
    """Per pair (i, j): the table for i's end (row) and j's end (column) in the mixture x."""
    if not x.any():  # the stage ends (everyone at a, or everyone at b) need no selection
        return aa
    if x.all():
        return bb
    xi, xj = x[:, None], x[None, :]
    return np.where(xi, np.where(xj, bb, ba), np.where(xj, ab, aa))


@dataclass(eq=False)
class Ends:
    """Configurations a and b, (n, 3) each, with the base, the range and the link model. The
    tables are built on first use (a plan often needs only the links, or only one check)."""

    a: Array
    b: Array
    base: Array  # (3,)
    range_m: float
    planar: bool  # links judged by horizontal distance
    min_separation_m: float  # 0: not kept
    keep_links: bool = True  # False: only the separation is kept
    asynchrony: Asynchrony | None = None  # None: the vehicles keep the schedule exactly
    keep_all: bool = False  # every UAV joined to the base, not the master alone (the whole mesh)
    boxes: tuple[Box, ...] = ()  # radio obstacles (none: open air)
    _cache: dict[bytes, tuple[Mask, Mask]] = field(default_factory=dict, init=False, repr=False)
    _sep_tables: dict[str, Array] = field(default_factory=dict, init=False, repr=False)
    _near: dict[str, tuple[NDArray[np.intp], NDArray[np.intp]]] = field(default_factory=dict, init=False, repr=False)

    @cached_property
    def _links(self) -> tuple[Mask, Mask, Mask, Mask, Mask]:
        """(a-a, a-b, b-b UAV links, base-a, base-b links) that hold while the UAVs move."""
        return self._tables(in_motion=True)

    @cached_property
    def _links_at_rest(self) -> tuple[Mask, Mask, Mask, Mask, Mask]:
        """The same for UAVs standing at their ends (no lag, no late goto, each link's own
        segment past the boxes); the same tables as in motion only when neither differs."""
        return self._tables(in_motion=False) if self.asynchrony is not None or self.boxes else self._links

    def _tables(self, in_motion: bool) -> tuple[Mask, Mask, Mask, Mask, Mask]:
        a, b, base = self.a, self.b, self.base
        if self.planar:
            a, b, base = a.copy(), b.copy(), base.copy()
            a[:, 2] = b[:, 2] = base[2] = 0.0
        off = ~np.eye(len(a), dtype=bool)
        # each UAV's slack, measured on the real legs (a planar model still flies them in 3D)
        slack = (self.asynchrony.slack_m(self.a, self.b, in_motion) if self.asynchrony is not None
                 else np.zeros(len(a), dtype=np.float64))
        r = self.range_m - slack  # a base link: the UAV's slack only
        rr = r[:, None] - slack[None, :]
        aa, ab, bb = (_pair_dist(a, a) <= rr) & off, (_pair_dist(a, b) <= rr) & off, (_pair_dist(b, b) <= rr) & off
        base_a, base_b = np.sqrt(((a - base) ** 2).sum(axis=1)) <= r, np.sqrt(((b - base) ** 2).sum(axis=1)) <= r
        if self.boxes:
            c_aa, c_ab, c_bb, c_base_a, c_base_b = _box_clear(self.a, self.b, self.base, self.boxes, in_motion)
            aa, ab, bb, base_a, base_b = aa & c_aa, ab & c_ab, bb & c_bb, base_a & c_base_a, base_b & c_base_b
        return aa, ab, bb, base_a, base_b

    def _sep(self, key: str) -> Array:
        """Distances in 3D whatever the link model, built on first use: static (aa, ab, bb),
        both moving together (mm), i moving while j stands at a_j (ma) or at b_j (mb)."""
        got = self._sep_tables.get(key)
        if got is None:
            n = len(self.a)
            got = self._sep_tables[key] = self._sep_of(key, np.arange(n)[:, None], np.arange(n)[None, :])
        return got

    def _sep_of(self, key: str, i: NDArray[np.intp], j: NDArray[np.intp]) -> Array:
        """Table `key`'s entries (i, j), index arrays broadcast together: the whole table or a
        few of its pairs, the same floats either way (every operation is element by element)."""
        p, q = (self.b if key == "bb" else self.a), (self.a if key in ("aa", "mm", "ma") else self.b)
        rel = (p[i, 0] - q[j, 0], p[i, 1] - q[j, 1], p[i, 2] - q[j, 2])
        if key in ("aa", "ab", "bb"):
            return _norm(*rel)
        m = self.b - self.a
        move = tuple(m[i, k] - m[j, k] if key == "mm" else np.broadcast_to(m[i, k], rel[k].shape) for k in range(3))
        return _closest_table(rel, (move[0], move[1], move[2]))
    def links(self, at_b: Mask, at_rest: bool = False) -> tuple[Mask, Mask]:
        """(UAV-UAV adjacency, UAV-base links) of the mixture `at_b`: those that hold while a
        stage moves, or (`at_rest`) with everyone standing still."""
        aa, ab, bb, base_a, base_b = self._links_at_rest if at_rest else self._links
        return _pick(at_b, aa, ab, ab.T, bb).astype(bool), base_b if at_b.all() else np.where(at_b, base_b, base_a)

    def connected(self, at_b: Mask, master: int) -> bool:
        """The mixture, everyone standing still, joins the base to the master."""
        adj, base = self.links(at_b, at_rest=True)
        return self._joined(adj, base, master)

    def _joined(self, adj: Mask, base: Mask, master: int) -> bool:
        if not self.keep_all:
            return reaches(adj, base, master)
        seen, frontier = base.copy(), base.copy()
        while frontier.any():
            nxt = adj[frontier].any(axis=0) & ~seen
            seen |= nxt
            frontier = nxt
        return bool(seen.all())

    def _links_cached(self, at_b: Mask) -> tuple[Mask, Mask]:
        """`links`, remembered for the last few mixtures: a search asks for the same start of
        a stage with many different movers."""
        key = at_b.tobytes()
        hit = self._cache.get(key)
        if hit is None:
            if len(self._cache) >= 64:
                self._cache.clear()
            hit = self._cache[key] = self.links(at_b)
        return hit

    def stage_links_ok(self, done: Mask, moving: Mask, master: int) -> bool:
        """The links within range at both ends of the stage join the base to the master."""
        adj0, base0 = self._links_cached(done)
        after = done | moving
        few = np.flatnonzero(moving)
        if len(few) <= 8:
            # a few movers change only their own rows: u at b sees j at b (b-b) or at a (a-b)
            aa, ab, bb, _, base_b = self._links
            adj1, base1 = adj0.copy(), base0.copy()
            for u in few.tolist():
                row = np.where(after, bb[u], ab[:, u])
                adj1[u, :] = row
                adj1[:, u] = row
                base1[u] = base_b[u]
        else:
            adj1, base1 = self._links_cached(after)
        return self._joined(adj0 & adj1, base0 & base1, master)

    def stage_separation_m(self, done: Mask, moving: Mask) -> float:
        """The least distance between two UAVs at any instant of the stage."""
        if len(self.a) < 2:
            return float("inf")
        s = self._sep
        if moving.all():  # everyone moves (a direct stage): only the joint closest approach
            d = s("mm").copy()
        else:
            static = _pick(done, s("aa"), s("ab"), s("ab").T, s("bb")) if (~moving).sum() >= 2 else s("aa")
            mi, mj = moving[:, None], moving[None, :]
            # i moves while j stands at the end it is at (b when done), and the same seen from j
            one = np.where(done[None, :], s("mb"), s("ma")) if moving.any() else static
            d = np.where(mi & mj, s("mm") if moving.sum() >= 2 else static,
                         np.where(mi, one, np.where(mj, one.T, static))).astype(np.float64)
        np.fill_diagonal(d, np.inf)
        return float(d.min())

    def _too_close(self, key: str) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """The pairs (i, j), i != j, of separation table `key` nearer than the minimum (or not a
        number): few or none, so a stage's separation is a look at them, not a minimum over n^2.
        Only the pairs the height gap alone does not keep apart are measured (`_apart`)."""
        got = self._near.get(key)
        if got is None:
            if key in self._sep_tables or not self._bounded:
                near = ~(self._sep(key) >= self.min_separation_m)
            else:
                near = ~self._apart(key)
            np.fill_diagonal(near, False)
            i, j = np.nonzero(near)
            if key not in self._sep_tables and self._bounded:
                close = ~(self._sep_of(key, i, j) >= self.min_separation_m)
                i, j = i[close], j[close]
            got = self._near[key] = (i, j)
        return got

    def _apart(self, key: str) -> Mask:
        """(n, n): pairs of table `key` that its height gap alone keeps at least the minimum apart.
        Each entry is sqrt(x^2 + y^2 + z^2) (rounded at every step, and monotone in each term),
        never below sqrt(z^2), and z is the height gap itself when neither UAV climbs relative
        to the other; so the entry is at least the minimum wherever sqrt(z^2) is."""
        p, q = (self.b if key == "bb" else self.a), (self.a if key in ("aa", "mm", "ma") else self.b)
        dz = np.subtract.outer(p[:, 2], q[:, 2])
        apart = np.sqrt(dz * dz) >= self.min_separation_m
        if key in ("mm", "ma", "mb"):
            mz = self.b[:, 2] - self.a[:, 2]
            climb = np.subtract.outer(mz, mz) if key == "mm" else np.broadcast_to(mz[:, None], dz.shape)
            apart &= climb == 0
        return np.asarray(apart, dtype=bool)

    @cached_property
    def _bounded(self) -> bool:
        """Coordinates finite and far from overflow, so that no entry is ever infinite or not a
        number, where the bound of `_apart` would not hold."""
        return bool(np.isfinite(self.a).all() and np.isfinite(self.b).all()
                    and max(np.abs(self.a).max(initial=0.0), np.abs(self.b).max(initial=0.0)) < 1e100)

    def separation_ok(self, done: Mask, moving: Mask) -> bool:
        """`stage_separation_m(done, moving) >= min_separation_m`: no pair too close in the table
        that holds the pair in this stage (by the roles of its two UAVs, `_SEP_ROLES`)."""
        if len(self.a) < 2:
            return True
        role = np.where(moving, 2, done.astype(np.int8))
        present = np.bincount(role, minlength=3)
        for key, (ri, rj) in _SEP_ROLES.items():
            if present[ri] < (2 if ri == rj else 1) or present[rj] == 0:
                continue  # no pair of these roles in this stage
            i, j = self._too_close(key)
            if i.size and ((role[i] == ri) & (role[j] == rj)).any():
                return False
        return True

    def stage_ok(self, done: Mask, moving: Mask, master: int) -> bool:
        """The stage is certified: the links (when kept) and the separation (when kept)."""
        if self.keep_links and not self.stage_links_ok(done, moving, master):
            return False
        return self.min_separation_m <= 0 or self.separation_ok(done, moving)

    # --- many stages at once (the subset search of a small swarm) -------------------------------
    def _links_batch(self, at_b: Mask) -> tuple[Mask, Mask]:
        aa, ab, bb, base_a, base_b = self._links
        xi, xj = at_b[:, :, None], at_b[:, None, :]
        adj = np.where(xi, np.where(xj, bb, ab.T), np.where(xj, ab, aa))
        return adj, np.where(at_b, base_b, base_a)

    def stages_ok(self, done: Mask, moving: Mask, master: int) -> Mask:
        """`stage_ok` of K stages at once: done and moving (K, n); (K,) bool."""
        k, n = done.shape
        ok = np.ones(k, dtype=bool)
        if self.keep_links and k <= FEW_STAGES and self._symmetric:  # one fill of K n^2 a step: dear
            ok = np.array([self.stage_links_ok(d, m, master) for d, m in zip(done, moving, strict=True)], dtype=bool)
        elif self.keep_links:
            adj0, base0 = self._links_batch(done)
            adj1, base1 = self._links_batch(done | moving)
            adj, seen = adj0 & adj1, base0 & base1
            frontier = seen.copy()
            while frontier.any():
                nxt = (frontier[:, :, None] & adj).any(axis=1) & ~seen
                seen |= nxt
                frontier = nxt
            ok = np.asarray(seen.all(axis=1) if self.keep_all else seen[:, master], dtype=bool)
        if self.min_separation_m > 0 and n >= 2:
            role = np.where(moving, 2, done.astype(np.int8))
            present = np.bincount(role.ravel(), minlength=3)
            for key, (ri, rj) in _SEP_ROLES.items():
                if not (present[ri] and present[rj]):
                    continue  # no stage of the batch has a pair of these roles: no table to build
                i, j = self._too_close(key)
                if i.size:
                    ok &= ~((role[:, i] == ri) & (role[:, j] == rj)).any(axis=1)
        return ok

    # --- the grouped search: one mover more at a time -------------------------------------------
    def group(self, done: Mask, left: Sequence[int], master: int) -> list[int]:
        """The movers of `left`, in its order, that join the stage from `done` while it stays
        certified: each in turn is kept when `stage_ok(done, group so far + it)`, which is what
        this answers without a flood fill per mover. A mover changes only its own links, so a
        certified stage stays certified with one more mover when the breadth-first path from
        the base to the master (`keep_all`: the tree that reaches everyone) does not pass
        through it, or keeps the mover's links on it (a leaf of the tree: any link); only
        otherwise is the stage graph it would make filled again (`_Tree`)."""
        if not (self.keep_links and self._symmetric):
            return self._group_each(done, left, master)
        n = len(self.a)
        g = np.zeros(n, dtype=bool)
        out: list[int] = []
        sep = self.min_separation_m > 0
        _, ab, bb, _, base_b = self._links
        adj0, base0 = self._links_cached(done)
        graph, base = adj0.copy(), base0.copy()  # the stage's links, the movers so far at b
        tree = _Tree.of(graph, base, master, self.keep_all)
        if tree is None:  # one mover's stage keeps a subset of these links: none is certified
            return out
        for u in left:
            at_b = done | g
            at_b[u] = True
            row = adj0[u] & np.where(at_b, bb[u], ab[:, u])  # u's links at both ends of the stage
            base_u = bool(base0[u] and base_b[u])
            new_tree: _Tree | None = None
            linked = tree.holds(u, row, base_u)
            if not linked:
                g_adj, g_base = graph.copy(), base.copy()
                g_adj[u, :] = g_adj[:, u] = row
                g_base[u] = base_u
                new_tree = _Tree.of(g_adj, g_base, master, self.keep_all)
                linked = new_tree is not None
            g[u] = True
            if not linked or (sep and not self.separation_ok(done, g)):
                g[u] = False
                continue
            out.append(u)
            graph[u, :] = graph[:, u] = row
            base[u] = base_u
            if new_tree is not None:
                tree = new_tree
            else:
                tree.reattach(u, row, base_u)
        return out

    def _group_each(self, done: Mask, left: Sequence[int], master: int) -> list[int]:
        """`group` one `stage_ok` per mover."""
        g = np.zeros(len(self.a), dtype=bool)
        out: list[int] = []
        for u in left:
            g[u] = True
            if self.stage_ok(done, g, master):
                out.append(u)
            else:
                g[u] = False
        return out

    @cached_property
    def _symmetric(self) -> bool:
        """The links in motion between two UAVs at the same end hold both ways. Less both ends'
        slack, r - s_i - s_j, may round apart from r - s_j - s_i; where it does, a stage's links
        are read as `stage_links_ok` reads them, one mover at a time."""
        aa, _, bb, _, _ = self._links
        return bool((aa == aa.T).all() and (bb == bb.T).all())


# a UAV's role in a stage: 0 standing at a, 1 standing at b, 2 moving; the separation table that
# holds a pair (i, j) by their roles (the tables are indexed (i, j) in that order)
_SEP_ROLES: dict[str, tuple[int, int]] = {"aa": (0, 0), "ab": (0, 1), "bb": (1, 1), "mm": (2, 2), "ma": (2, 0),
                                          "mb": (2, 1)}
FEW_STAGES = 8  # below this many a batch's links are checked stage by stage


@dataclass
class _Tree:
    """A breadth-first tree of a stage graph from the base, when it certifies the stage: each
    UAV's parent (-1: linked to the base, -2: not reached) and, when only the master must be
    reached, the path to it (`child`: the next UAV on it, -1 past the master, -2 off it)."""

    parent: NDArray[np.intp]
    child: NDArray[np.intp]
    keep_all: bool

    @staticmethod
    def of(adj: Mask, base: Mask, master: int, keep_all: bool) -> _Tree | None:
        n = len(base)
        parent = np.full(n, -2, dtype=np.intp)
        parent[base] = -1
        seen, frontier = base.copy(), base.copy()
        while frontier.any() and (keep_all or not seen[master]):  # the path is found once the master is
            idx = np.flatnonzero(frontier)
            step = adj[idx] & ~seen
            nxt = np.asarray(step.any(axis=0), dtype=bool)
            parent[nxt] = idx[step[:, nxt].argmax(axis=0)]
            seen |= nxt
            frontier = nxt
        child = np.full(n, -2, dtype=np.intp)
        if keep_all:
            return _Tree(parent, child, True) if seen.all() else None
        if not seen[master]:
            return None
        u, below = master % n, -1  # the master's index as numpy reads it (-1: the last UAV)
        while u >= 0:
            child[u] = below
            u, below = int(parent[u]), u
        return _Tree(parent, child, False)

    def holds(self, u: int, row: Mask, base_u: bool) -> bool:
        """The tree (or a leaf u hung from another of its links) still certifies the stage once
        u's links are `row` and, when base_u, the base's: the stage graph changes nowhere else."""
        if not self.keep_all and self.child[u] == -2:
            return True  # the path to the master does not touch u
        up = base_u if self.parent[u] == -1 else bool(row[self.parent[u]])
        if self.keep_all:
            kids = self.parent == u
            if not kids.any():
                return base_u or bool(row.any())  # a leaf: any link reaches the rest
            return up and bool(row[kids].all())
        return up and (self.child[u] == -1 or bool(row[self.child[u]]))

    def reattach(self, u: int, row: Mask, base_u: bool) -> None:
        """u now has the links `row` (and the base's when base_u), which `holds`."""
        if not self.keep_all or (base_u if self.parent[u] == -1 else row[self.parent[u]]):
            return  # its own tree links are still there
        self.parent[u] = -1 if base_u else int(np.argmax(row))  # a leaf: hang it from a link it has
