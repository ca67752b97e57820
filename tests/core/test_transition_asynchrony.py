"""Transitions certified under bounded asynchrony (transition_check.Asynchrony), checked against
the stub's own kinematics (PX4's speed and acceleration limits, 50 Hz): no sockets, no clock.

1. The lag bound: a move flown at the speed the stage gives it never strays further from the
   stage's straight schedule than `Asynchrony.lag_m` says.
2. Certified stages fly: random swarms, random targets, planned with the asynchrony of the flight
   (`round_exec.asynchrony`); every stage is flown by point masses that start up to the arrival
   tolerance off their place and whose gotos leave up to the skew apart, and the chain (links
   within the radio's range in 3D) joins the base to the master at every physics step.
3. Without the allowance the same flights break the chain: the test can fail.
4. Ends that hold only with less slack than the allowance still have a chain to keep: the plan
   keeps it with the slack the ends leave (`TransitionPlan.slack`), where judging it with the
   whole allowance left nothing to keep and one unchecked stage broke it.
"""

from __future__ import annotations

import math
import random

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sitl_stub.vehicle.physics import PHYSICS_DT_S, Kinematics, KinematicState, Limits, Setpoint
from swarmctl.core.transition import Asynchrony, Point, Stage, TransitionPlan, plan_transition, stage_speeds_m_s
from swarmctl.report.chain_hold import joined as chain_joined

from .test_transition import fly as fly_samples

CRUISE, ACC = 5.0, 3.0
FLIGHT = Asynchrony(arrive_m=1.0, tracking_m=0.5, skew_s=0.1, cruise_m_s=CRUISE, accel_m_s2=ACC, brake_m_s2=0.8 * ACC)
RANGE_M = 18.0
BASE: Point = (0.0, 0.0, 9.0)


def limits(speed_m_s: float) -> Limits:
    return Limits(speed_m_s, 3.0, 1.0, ACC, 4.0, 3.0, 1.0)


@settings(max_examples=80, deadline=None, derandomize=True)
@given(longest_m=st.floats(0.5, 60.0), fraction=st.floats(0.0, 1.0))
def test_a_move_stays_within_its_lag_of_the_schedule(longest_m: float, fraction: float) -> None:
    d = longest_m * fraction
    start = {"long": (0.0, 0.0, 10.0), "u": (0.0, 0.0, 12.0)}
    end = {"long": (longest_m, 0.0, 10.0), "u": (d, 0.0, 12.0)}
    speeds, t_s = stage_speeds_m_s(start, end, ["long", "u"], CRUISE, ACC)
    bound = FLIGHT.lag_m(np.array([longest_m, d]))[1]
    k = Kinematics(KinematicState(z_m=12.0, on_ground=False))
    sp = Setpoint(d, 0.0, 12.0, None, limits(speeds["u"]))
    worst, t = 0.0, 0.0
    while t < 3 * t_s + 5:
        k.advance(PHYSICS_DT_S, sp)
        t += PHYSICS_DT_S
        worst = max(worst, abs(k.state.x_m - d * min(t / t_s, 1.0)))
    assert worst <= bound + 1e-6, (d, speeds["u"], t_s, worst, bound)


def joined(points: list[tuple[float, float, float]], master: int, range_m: float) -> bool:
    """Flood fill from the base over every pair within range in 3D (the brute-force oracle)."""
    seen: set[int] = set()
    todo: list[tuple[float, float, float]] = [BASE]
    while todo:
        here = todo.pop()
        for i, p in enumerate(points):
            if i not in seen and math.dist(here, p) <= range_m:
                seen.add(i)
                todo.append(p)
    return master in seen


def swarm(rng: random.Random, n: int, within_m: float = RANGE_M - 3.0,
          ) -> tuple[dict[str, Point], dict[str, Point]] | None:
    """A chain from the base to the master now and after the move, on layers 10, 12, ... m, its
    links within `within_m` (the planner's margin for arrival and tracking, 3 m of its 4)."""
    for _ in range(200):
        def config() -> dict[str, Point]:
            pts, here = {}, (BASE[0], BASE[1])
            for i in range(n):
                ang, step = rng.uniform(0, 2 * math.pi), rng.uniform(4.0, 12.0)
                here = (here[0] + step * math.cos(ang), here[1] + step * math.sin(ang))
                pts[f"u{i}"] = (here[0], here[1], 10.0 + 2.0 * i)
            return pts
        a, b = config(), config()
        if joined(list(a.values()), n - 1, within_m) and joined(list(b.values()), n - 1, within_m):
            return a, b
    return None


def fly(a: dict[str, Point], b: dict[str, Point], master: str, asynchrony: Asynchrony | None,
        rng: random.Random) -> tuple[str, bool]:
    """Plan, then fly every stage with late gotos and starts off the planned places;
    ("certified" when the plan keeps the links in 3D, else its rule; whether the chain held at
    every step)."""
    plan = plan_transition(a, b, master, BASE, RANGE_M, CRUISE, accel_m_s2=ACC, asynchrony=asynchrony)
    certified = plan.rule != "uncertified" and plan.links == "3d" and plan.slack == "full"
    names = list(a)
    state = {}
    for u, p in a.items():  # where the vehicle really is: within the arrival tolerance of its place
        ang, r = rng.uniform(0, 2 * math.pi), rng.uniform(0, FLIGHT.arrive_m)
        state[u] = Kinematics(KinematicState(p[0] + r * math.cos(ang), p[1] + r * math.sin(ang), p[2],
                                             on_ground=False))
    setpoints = {u: Setpoint(p[0], p[1], p[2], None, limits(CRUISE)) for u, p in a.items()}
    mi = names.index(master)
    held = True
    for stage in plan.stages:
        goal = {u: stage.waypoints_m.get(u, b[u]) for u in stage.movers}
        delay = {u: rng.uniform(0, FLIGHT.skew_s) for u in stage.movers}
        t = 0.0
        while t < 120.0:
            for u in stage.movers:
                if t >= delay[u]:
                    g = goal[u]
                    setpoints[u] = Setpoint(g[0], g[1], g[2], None, limits(stage.speeds_m_s[u]))
            for u in names:
                state[u].advance(PHYSICS_DT_S, setpoints[u])
            t += PHYSICS_DT_S
            pts = [(state[u].state.x_m, state[u].state.y_m, state[u].state.z_m) for u in names]
            held = held and joined(pts, mi, RANGE_M)
            # the next stage goes once every mover counts as arrived, as the flight's watch says
            if t > max(delay.values(), default=0.0) and all(
                    math.dist(pts[names.index(u)], goal[u]) <= FLIGHT.arrive_m for u in stage.movers):
                break
    return ("certified" if certified else plan.rule), held


def test_certified_stages_hold_for_vehicles_off_their_schedule() -> None:
    rng = random.Random(7)
    flown = 0
    for _ in range(40):
        n = rng.randint(2, 5)
        got = swarm(rng, n)
        if got is None:
            continue
        a, b = got
        rule, held = fly(a, b, f"u{n - 1}", FLIGHT, rng)
        if rule == "certified":
            flown += 1
            assert held, (rule, a, b)
    assert flown >= 20


def taut_chain(n: int, turn_rad: float) -> tuple[dict[str, Point], dict[str, Point]]:
    """A straight chain whose every link is 17.95 m long in 3D, and the same chain swung round
    the base: on the schedule every link shortens on the way and holds."""
    a, b, r = {}, {}, 0.0
    z_prev = BASE[2]
    for i in range(n):
        z = 10.0 + 2.0 * i
        r += math.sqrt(17.95**2 - (z - z_prev) ** 2)
        z_prev = z
        a[f"u{i}"] = (BASE[0] + r, BASE[1], z)
        b[f"u{i}"] = (BASE[0] + r * math.cos(turn_rad), BASE[1] + r * math.sin(turn_rad), z)
    return a, b


def test_without_the_allowance_certified_flights_break_the_chain() -> None:
    rng = random.Random(7)
    broken = certified = 0
    for k in range(20):
        n = 2 + k % 4
        a, b = taut_chain(n, rng.uniform(0.2, 0.8))
        rule, held = fly(a, b, f"u{n - 1}", None, rng)
        certified += rule == "certified"
        broken += rule == "certified" and not held
        # with the allowance such a chain is not taken for one that holds: its links are too long
        # for vehicles off their places, so the plan keeps them on the schedule alone, and says so
        plan = plan_transition(a, b, f"u{n - 1}", BASE, RANGE_M, CRUISE, accel_m_s2=ACC, asynchrony=FLIGHT)
        assert (plan.links, plan.slack) == ("3d", "schedule"), plan
    assert certified == 20 and broken >= 10


def on_schedule_holds(plan: TransitionPlan, a: dict[str, Point], b: dict[str, Point], master: str,
                      base: Point, range_m: float) -> bool:
    """Every stage flown exactly on its schedule (synchronised straight lines, sampled) keeps a
    chain of links within range in 3D from the base to the master: the brute-force oracle."""
    return all(chain_joined(pts, base, master, range_m) for pts in fly_samples(plan, a, b, steps=100))


def test_ends_that_hold_only_without_the_whole_allowance_still_keep_their_chain() -> None:
    """The flight test's mission (a 4 m grid, an 11 m radio, the base on the ground, layers 2, 4,
    6 m) with the flight's allowance (1 m arrival + 0.5 m tracking at each end leaves 8 m of an
    11 m link): random rounds whose chains hold at both ends in 3D but not with the whole slack.
    Each is planned to keep its chain with the slack its ends leave, and every plan the rule
    calls certified keeps it on the schedule; the one unchecked stage flown before breaks it in
    some of them (the test can fail)."""
    rng = random.Random(3)
    base: Point = (2.0, 2.0, 0.0)
    range_m = 11.0
    asy = Asynchrony(arrive_m=1.0, tracking_m=0.5, skew_s=0.1, cruise_m_s=3.0, accel_m_s2=3.0)
    nodes = [(2.0 + 4 * i, 2.0 + 4 * j) for i in range(6) for j in range(6)]

    def config() -> dict[str, Point]:
        xy = rng.sample(nodes, 3)
        return {f"uav{i + 1}": (x, y, 2.0 * (i + 1)) for i, (x, y) in enumerate(xy)}

    reduced = direct_broke = 0
    for _ in range(3000):
        a, b = config(), config()
        if not (chain_joined(a, base, "uav1", range_m) and chain_joined(b, base, "uav1", range_m)):
            continue
        plan = plan_transition(a, b, "uav1", base, range_m, 3.0, accel_m_s2=3.0, asynchrony=asy)
        if plan.slack == "full" and plan.links == "3d":
            continue
        reduced += 1
        assert plan.links == "3d", plan  # the ends hold in 3D: never "nothing to keep"
        if plan.rule != "uncertified":
            assert on_schedule_holds(plan, a, b, "uav1", base, range_m), (a, b, plan)
        speeds, t_s = stage_speeds_m_s(a, b, list(a), 3.0, 3.0)
        one = TransitionPlan((Stage(tuple(a), speeds, t_s),), "direct")
        direct_broke += not on_schedule_holds(one, a, b, "uav1", base, range_m)
    assert reduced >= 30 and direct_broke >= 5, (reduced, direct_broke)
