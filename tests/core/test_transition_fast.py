"""The fast certificate of `transition_check` decides exactly what the straightforward one did.

`Straight` below is the formulation the fast one replaced (issue 25): every table a broadcast
over (n, n, 3), every stage's separation the minimum over all n^2 pairs, every stage of the
grouped search checked with its own flood fill, the batch fill over all stages at once, the
start's base -> master path found one pair at a time. The fast one must give the same tables bit
for bit, the same verdict for every stage, the same groups and the same path, and so the same
plans: checked on random tables (asymmetric links too), random swarms and the bench's moves.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from functools import partial
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.bench.controller import bench_mission
from swarmctl.core import transition_check as tc
from swarmctl.core import transition_search as ts
from swarmctl.core.geometry import Box
from swarmctl.core.rounds import RoundPlanner
from swarmctl.core.transition import Asynchrony, Point, TransitionPlan, chain_ordered, plan_transition
from swarmctl.core.transition_check import Ends, Mask, closest_m
from swarmctl.sim.run import layer_altitudes_m
from swarmctl.world import parse_world

from .test_transition_routed import BOX, LAYER
from .test_transition_routed import transition as routed_transition

Array = Any


# --- the straightforward formulation ------------------------------------------------------------
def straight_pair_dist(p: Array, q: Array) -> Array:
    return np.asarray(np.sqrt(((p[:, None, :] - q[None, :, :]) ** 2).sum(axis=2)), dtype=np.float64)


def straight_sep(e: Ends, key: str) -> Array:
    got = e._sep_tables.get(key)
    if got is None:
        pa, pb = e.a, e.b
        n = len(pa)
        move = np.broadcast_to((pb - pa)[:, None, :], (n, n, 3))
        make: dict[str, Callable[[], Array]] = {
            "aa": lambda: straight_pair_dist(pa, pa), "ab": lambda: straight_pair_dist(pa, pb),
            "bb": lambda: straight_pair_dist(pb, pb),
            "mm": lambda: closest_m(pa[:, None, :] - pa[None, :, :], move - (pb - pa)[None, :, :]),
            "ma": lambda: closest_m(pa[:, None, :] - pa[None, :, :], move),
            "mb": lambda: closest_m(pa[:, None, :] - pb[None, :, :], move),
        }
        got = e._sep_tables[key] = make[key]()
    return got


def straight_stage_ok(e: Ends, done: Mask, moving: Mask, master: int) -> bool:
    if e.keep_links and not e.stage_links_ok(done, moving, master):
        return False
    return e.min_separation_m <= 0 or e.stage_separation_m(done, moving) >= e.min_separation_m


def straight_stages_ok(e: Ends, done: Mask, moving: Mask, master: int) -> Mask:
    k, n = done.shape
    ok = np.ones(k, dtype=bool)
    if e.keep_links:
        adj0, base0 = e._links_batch(done)
        adj1, base1 = e._links_batch(done | moving)
        adj, seen = adj0 & adj1, base0 & base1
        frontier = seen.copy()
        while frontier.any():
            nxt = (frontier[:, :, None] & adj).any(axis=1) & ~seen
            seen |= nxt
            frontier = nxt
        ok = np.asarray(seen.all(axis=1) if e.keep_all else seen[:, master], dtype=bool)
    if e.min_separation_m > 0 and n >= 2:
        s = e._sep
        di, dj = done[:, :, None], done[:, None, :]
        static = np.where(di, np.where(dj, s("bb"), s("ab").T), np.where(dj, s("ab"), s("aa")))
        mi, mj = moving[:, :, None], moving[:, None, :]
        one = np.where(dj, s("mb"), s("ma"))
        d = np.where(mi & mj, s("mm"), np.where(mi, one, np.where(mj, one.swapaxes(1, 2), static)))
        d[:, np.arange(n), np.arange(n)] = np.inf
        ok &= d.min(axis=(1, 2)) >= e.min_separation_m
    return ok


def straight_group(e: Ends, done: Mask, left: Sequence[int], master: int) -> list[int]:
    g, out = np.zeros(len(e.a), dtype=bool), []
    for u in left:
        g[u] = True
        if e.stage_ok(done, g, master):
            out.append(u)
        else:
            g[u] = False
    return out


def straight_path_uavs(e: Ends, master: int, names: Sequence[str]) -> set[int]:
    adj, base = e.links(np.zeros(len(e.a), dtype=bool))
    by_name = sorted(range(len(names)), key=lambda i: names[i])
    prev: dict[int, int] = {}
    todo = [i for i in by_name if base[i]]
    for i in todo:
        prev[i] = -1
    while todo:
        nxt: list[int] = []
        for u in todo:
            for v in by_name:
                if adj[u, v] and v not in prev:
                    prev[v] = u
                    nxt.append(v)
        todo = nxt
    if master not in prev:
        return set()
    out, u = set(), master
    while u != -1:
        out.add(u)
        u = prev[u]
    return out


STRAIGHT: tuple[tuple[object, str, Callable[..., Any]], ...] = (
    (tc, "_pair_dist", straight_pair_dist), (Ends, "_sep", straight_sep), (Ends, "stage_ok", straight_stage_ok),
    (Ends, "stages_ok", straight_stages_ok), (Ends, "group", straight_group), (ts, "path_uavs", straight_path_uavs))


@contextmanager
def straight() -> Iterator[None]:
    """The whole rule on the straightforward formulation, for as long as the block runs."""
    saved = [(owner, name, getattr(owner, name)) for owner, name, _ in STRAIGHT]
    for owner, name, fn in STRAIGHT:
        setattr(owner, name, fn)
    tc._BOX_CACHE.clear()
    try:
        yield
    finally:
        for owner, name, fn in saved:
            setattr(owner, name, fn)
        tc._BOX_CACHE.clear()


def both(make: Callable[[], Any]) -> tuple[Any, Any]:
    """(fast, straightforward) results of `make`, each on objects of its own making."""
    fast = make()
    with straight():
        slow = make()
    return fast, slow


# --- random ends ---------------------------------------------------------------------------------
def swarm(rng: random.Random, n: int, step_m: float, layered: bool) -> np.ndarray:
    """A walk from the base, each UAV within a step of the one before: linked in chains."""
    pts, x, y = [], 0.0, 0.0
    for i in range(n):
        ang, d = rng.uniform(0, 2 * math.pi), rng.uniform(0.2, step_m)
        x, y = round(x + d * math.cos(ang), 2), round(y + d * math.sin(ang), 2)
        pts.append((x, y, 5.0 + 0.5 * i if layered else 5.0 + rng.choice([0.0, 0.3])))
    return np.array(pts, dtype=np.float64)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1))
def test_the_pairs_too_close_are_those_of_the_whole_tables(seed: int) -> None:
    """Layers exactly the minimum apart, UAVs sharing one, some climbing: the pairs measured
    past the height-gap bound are exactly the whole table's pairs nearer than the minimum."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 30))
    sep = float(rng.choice([0.5, 0.7, 2.0]))
    a = np.round(rng.uniform(-6.0, 6.0, (n, 3)), 1)
    a[:, 2] = 5.0 + 0.5 * rng.integers(0, n, n)
    b = a + np.round(rng.uniform(-4.0, 4.0, (n, 3)), 1)
    flat = rng.random(n) < 0.7
    b[flat, 2] = a[flat, 2]
    still = rng.random(n) < 0.2
    b[still] = a[still]
    fast, slow = Ends(a, b, np.zeros(3), 5.0, False, sep), Ends(a, b, np.zeros(3), 5.0, False, sep)
    for key in ("aa", "ab", "bb", "mm", "ma", "mb"):
        want = ~(straight_sep(slow, key) >= sep)
        np.fill_diagonal(want, False)
        got = np.zeros((n, n), dtype=bool)
        got[fast._too_close(key)] = True
        assert (got == want).all(), key


def random_ends(seed: int) -> tuple[Callable[[], Ends], random.Random, int]:
    rng = random.Random(seed)
    n = rng.randint(2, 24)
    a = swarm(rng, n, 9.0, rng.random() < 0.5)
    b = a[rng.sample(range(n), n)] + np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), 0.0])
    b[:, 2] = a[:, 2] + np.array([rng.choice([0.0, 0.0, 0.0, 0.5, -1.0]) for _ in range(n)])  # a few climb
    still = np.array([rng.random() < 0.2 for _ in range(n)])
    b[still] = a[still]
    asy = rng.choice([None, Asynchrony(arrive_m=0.4, tracking_m=0.3, skew_s=0.05, cruise_m_s=5.0, accel_m_s2=3.0)])
    boxes = rng.choice([(), (Box(3.0, -6.0, 4.0, 5.0),)])
    sep, planar, keep_all = rng.choice([0.0, 0.5, 1.2, 3.0]), rng.random() < 0.5, rng.random() < 0.3
    base = np.array([0.0, 0.0, rng.choice([0.0, 2.0])])

    def make() -> Ends:
        return Ends(a.copy(), b.copy(), base.copy(), 10.0, planar, sep, True, asy, keep_all, boxes)
    return make, rng, n


def masks(rng: random.Random, n: int, k: int) -> tuple[Mask, Mask]:
    """k stages: each UAV stands at a, stands at b or moves."""
    roles = np.array([[rng.choice([0, 0, 1, 2, 2]) for _ in range(n)] for _ in range(k)])
    return roles == 1, roles == 2


@settings(max_examples=150, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1))
def test_the_tables_are_the_broadcast_ones_bit_for_bit(seed: int) -> None:
    """Per-coordinate arrays give the floats of the (n, n, 3) broadcast, at every magnitude."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 40))
    scale = float(rng.choice([1e-4, 1.0, 37.0, 1e6]))
    a = np.round(rng.normal(size=(n, 3)) * scale, int(rng.integers(0, 9)))
    b = a + np.round(rng.normal(size=(n, 3)) * scale * rng.random(), 3)
    still = rng.random(n) < 0.3  # no move: the closest approach's zero-length branch
    b[still] = a[still]
    b[rng.random(n) < 0.3, 2] = 0.0
    fast, slow = Ends(a, b, np.zeros(3), 5.0, False, 0.5), Ends(a, b, np.zeros(3), 5.0, False, 0.5)
    for key in ("aa", "ab", "bb", "mm", "ma", "mb"):
        assert fast._sep(key).tobytes() == straight_sep(slow, key).tobytes(), key
    assert tc._pair_dist(a, b).tobytes() == straight_pair_dist(a, b).tobytes()


def verdicts(e: Ends, master: int, stages: tuple[Mask, Mask], groups: list[tuple[Mask, list[int]]],
             names: Sequence[str]) -> list[Any]:
    """Everything the searches ask of `e`: each stage's verdict, a batch's (stage by stage and as
    one fill), the grouped search's groups, the start's path."""
    done, moving = stages
    out: list[Any] = [e.stage_ok(d, m, master) for d, m in zip(done, moving, strict=True)]
    out += [e.stages_ok(done[:k], moving[:k], master).tolist() for k in (1, 3, len(done))]
    out += [e.group(at, left, master) for at, left in groups]
    if names:
        out.append(ts.path_uavs(e, master, names))
    return out


def groups_to_try(rng: random.Random, n: int, count: int) -> list[tuple[Mask, list[int]]]:
    """(done, the movers left in the order they are tried) for the grouped search."""
    out = []
    for _ in range(count):
        at = np.array([rng.random() < 0.3 for _ in range(n)])
        out.append((at, rng.sample([i for i in range(n) if not at[i]], k=int((~at).sum()))))
    return out


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1))
def test_every_stage_and_group_gets_the_straightforward_verdict(seed: int) -> None:
    """Random swarms (in 3D or the plane, with an asynchrony, a box, the whole mesh kept)."""
    make, rng, n = random_ends(seed)
    master = rng.randrange(n)
    stages, groups = masks(rng, n, 12), groups_to_try(rng, n, 4)
    names = [f"u{rng.randrange(1000)}-{i}" for i in range(n)]
    fast, slow = both(lambda: verdicts(make(), master, stages, groups, names))
    assert fast == slow
    e = make()
    if e.min_separation_m > 0:
        for d, m in zip(*stages, strict=True):
            assert e.separation_ok(d, m) == (e.stage_separation_m(d, m) >= e.min_separation_m)


def tables(rng: np.random.Generator, n: int, symmetric: bool) -> tuple[Mask, ...]:
    """Random link tables: a-a, a-b, b-b (symmetric or not, no self links) and the base's."""
    def one(p: float, sym: bool) -> Mask:
        t = rng.random((n, n)) < p
        if sym:
            t = np.triu(t, 1)
            t |= t.T
        np.fill_diagonal(t, False)
        return t
    p = float(rng.uniform(0.05, 0.5))
    return (one(p, symmetric), one(p, False), one(p, symmetric), rng.random(n) < 0.3, rng.random(n) < 0.3)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1), st.booleans(), st.booleans())
def test_random_link_and_separation_tables(seed: int, symmetric: bool, keep_all: bool) -> None:
    """Whatever the tables hold (links one way only, pairs too close or not a number), the fast
    verdicts are the straightforward ones: where links hold one way only, the grouped search
    reads them the way `stage_links_ok` does."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 30))
    master = int(rng.integers(-1, n))
    links = tables(rng, n, symmetric)
    seps = {k: np.where(rng.random((n, n)) < 0.02, np.nan, rng.uniform(0.3, 9.0, (n, n)))
            for k in ("aa", "ab", "bb", "mm", "ma", "mb")}
    sep = float(rng.choice([0.0, 0.5]))
    rnd = random.Random(seed)
    stages, groups = masks(rnd, n, 10), groups_to_try(rnd, n, 6)

    def run() -> list[Any]:
        a = np.zeros((n, 3))
        e = Ends(a, a, np.zeros(3), 1.0, False, sep, keep_all=keep_all)
        e.__dict__["_links"] = links
        e._sep_tables.update(seps)
        return verdicts(e, master, stages, groups, ())
    fast, slow = both(run)
    assert fast == slow


# --- whole plans ---------------------------------------------------------------------------------
def bench_moves(n: int, rounds: int) -> list[tuple[dict[str, Point], dict[str, Point], str, Point, float, float]]:
    """The moves of bench/transition_speed.py: the controller bench's mission, planned round after
    round with the hop order kept, each round's start where the last one put everyone."""
    world = parse_world(bench_mission(n, 14540, 10.0), f"<bench {n}>")
    m = world.mission
    planner = RoundPlanner(world.graph, m.uav_ids, world.planner)
    xy, layers = world.graph.xy_m, layer_altitudes_m(world)
    base = (float(xy[world.graph.base][0]), float(xy[world.graph.base][1]), m.comm.base_antenna_m)
    positions = {u: world.graph.base for u in m.uav_ids}
    prev, out = None, []
    for _ in range(rounds):
        plan = chain_ordered(planner.plan(dict(positions)), prev, planner.last_nodes, xy)
        if plan.master is not None and prev is not None:
            pool = [u for u in m.uav_ids if u in plan.assignment]
            start = {u: (float(xy[positions[u]][0]), float(xy[positions[u]][1]), layers[u]) for u in pool}
            goals = {u: (float(xy[k][0]), float(xy[k][1]), layers[u]) for u, k in plan.assignment.items()}
            out.append((start, goals, plan.master, base, world.graph.range_m, m.flight.min_separation_m))
        planner.commit(plan, dict(plan.assignment))
        positions.update(plan.assignment)
        prev = plan
    return out


@pytest.mark.parametrize("n", [20, 60])
def test_the_bench_moves_plan_the_same(n: int) -> None:
    moves = bench_moves(n, 6)
    assert moves
    for start, goals, master, base, range_m, sep in moves:
        fast, slow = both(partial(plan_transition, start, goals, master, base, range_m, 5.0, accel_m_s2=3.0,
                                  min_separation_m=sep))
        assert fast == slow


ASY = Asynchrony(arrive_m=0.5, tracking_m=0.3, skew_s=0.05, cruise_m_s=10.0, accel_m_s2=3.0)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["plain", "asynchrony", "box"]))
def test_random_moves_plan_the_same(seed: int, kind: str) -> None:
    """Chains swapping places (direct, staged, sequential, retracted and uncertified plans all
    turn up)."""
    rng = random.Random(seed)
    n = rng.randint(2, 30)
    pts = swarm(rng, n, 9.0, rng.random() < 0.7)
    names = [f"u{i}" for i in range(n)]
    start = {u: (float(p[0]), float(p[1]), float(p[2])) for u, p in zip(names, pts, strict=True)}
    ends = list(start.values())
    rng.shuffle(ends)
    goals = {u: (q[0] + rng.uniform(-3, 3), q[1] + rng.uniform(-3, 3), start[u][2])
             for u, q in zip(names, ends, strict=True) if rng.random() < 0.85} or {names[0]: start[names[0]]}
    master = rng.choice(sorted(goals))
    kw: dict[str, Any] = {"accel_m_s2": 3.0, "min_separation_m": rng.choice([0.0, 0.5, 1.5])}
    if kind == "asynchrony":
        kw["asynchrony"] = ASY
    if kind == "box":
        kw["boxes"] = (Box(20.0, 20.0, 10.0, 10.0),)
    fast, slow = both(lambda: plan_transition(start, goals, master, (0.0, 0.0, 1.0), 10.0, 5.0, **kw))
    assert isinstance(fast, TransitionPlan)
    assert fast == slow


def off_the_box(rng: random.Random) -> tuple[float, float]:
    while True:
        x, y = round(rng.uniform(0.0, 30.0), 1), round(rng.uniform(0.0, 30.0), 1)
        if not (BOX.x_m - 1 <= x <= BOX.x_max_m + 1 and BOX.y_m - 1 <= y <= BOX.y_max_m + 1):
            return x, y


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.integers(0, 2**32 - 1))
def test_moves_round_the_box_plan_the_same(seed: int) -> None:
    """The bundled demo's box, five UAVs on their layers, routes round it and the walk (routed,
    walked, retracted, uncertified plans turn up)."""
    rng = random.Random(seed)
    start = {u: (*off_the_box(rng), z) for u, z in LAYER.items()}
    goals = {u: (*off_the_box(rng), z) for u, z in LAYER.items() if rng.random() < 0.9} or {"uav1": start["uav1"]}
    master = rng.choice(sorted(goals))
    fast, slow = both(partial(routed_transition, start, goals, master))
    assert fast == slow
