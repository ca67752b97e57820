"""The offline twin of the flight controller: the same planner, UAVs that fly on a model clock.

Scheduled mission `events` are applied at the start of their round. A UAV that rejoins (or
comes back from a planned leave) reappears at the base station, where it would land and
recharge. Runs end when every node has `min_visits` visits or at the round cap, and then say
`covered: false` — never a silent hang; a patrol (`coverage.mode: patrol`) runs on to its
duration or the round cap (the flight's own `end_reason` decides, in both).

Time and energy (`core.energy`, `core.rotation`): a round lasts as long as its slowest move
(each leg of its route at `flight.speed_m_s`, PX4's acceleration at both ends), and at least
until a target task that ends in it has run its `task_s`; patrols and runs with batteries fly
the flight's transitions (hop order kept, certified stages one after the other, `core.transition`)
and last as long as those stages. Every UAV in the air drains its battery
for the round's length; one that reads below `battery_leave_percent` at the start of a round
leaves, flies home, lands, gets its battery swapped or charged, climbs back and rejoins at the
base; `fleet.rotation` may send it earlier (`core.rotation`, the flight's rule too). With the
whole fleet away the run waits for the first UAV back, however long its trip (the flight's
`IdleWatch`), logging the wait once. Without an endurance a UAV has no battery here and the
rounds are exactly those of the planner alone: the clock only measures.

Each move is flown along `core.route` at the UAV's own layer, round the boxes too tall for it,
and its length is counted (`distance_m` per round, `flight_distance_m` and `detour_m`, the part
beyond straight lines, per run). Routing only measures: the planner never sees it, so rounds,
chains and counts are exactly those of a run without it. A route between two map nodes always
exists (the radio links joining them cross no box at all), so routing cannot fail here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..control.decide.loop import IdleWatch, end_reason
from ..core import transition as tr
from ..core.energy import PX4_DEFAULTS, Recharge
from ..core.link_reach import TURN_MARGIN_M, vehicle_asynchrony
from ..core.mesh import keep_spares_in_mesh
from ..core.plan_events import TargetDiscovery
from ..core.roles import UavState
from ..core.rotation import Rotation, waves_of
from ..core.rounds import RoundPlan, RoundPlanner
from ..core.route import LayerRouter, Route, Router, path_length_m
from ..core.transition_assign import certified_assignment, routed_rule, straight_of
from ..core.vocab import EndReason, Solver
from ..mission import radios
from ..mission.model import Event
from ..runlog import RunLog
from ..runlog.records import area_record, header_record, round_record, sim_summary_record, visit_stats
from ..world import World, rotation_gap_s, uav_endurance_s

# round_record moved to records.py; listed here so `from swarmctl.sim import round_record` keeps working
__all__ = ["SimResult", "simulate", "round_record"]


JSON_KEYS = ("beta", "seed", "policy", "solver", "rounds", "covered", "max_visits", "avg_visits",
             "comm_cost_mean", "comm_cost_max", "bottleneck_max", "lower_bound",
             # time, idleness and battery rotation (issue #13): after the keys scripts read first
             "mission_s", "idleness_mean_rounds", "idleness_max_rounds", "idleness_max_s", "revisit_ok_fraction",
             "leaves", "rejoins")
# the summary's keys after the distances: the run's end, its steady state and its energy
PATROL_KEYS = ("mode", "reason", "coverage_s", "idleness_mean_s", "steady_from_round", "steady_from_s",
               "airborne_s", "battery_swaps", "min_landing_percent", "uav_waits", "empty_sky_s")


@dataclass
class SimResult:
    beta: float
    seed: int
    policy: str
    solver: Solver
    rounds: int
    covered: bool
    max_visits: int
    avg_visits: float
    comm_cost_mean: float
    comm_cost_max: float
    bottleneck_max: float
    lower_bound: int
    mission_s: float = 0.0  # the model clock at the end (core.energy)
    idleness_mean_rounds: float = 0.0  # over the steady state in patrol mode, else the whole run
    idleness_max_rounds: int = 0
    idleness_max_s: float = 0.0
    revisit_ok_fraction: float | None = None  # None: no revisit_s
    leaves: int = 0  # applied leave and rejoin events (battery and scheduled)
    rejoins: int = 0
    mode: str = "visits"
    reason: EndReason | Literal[""] = ""  # why the run ended ("" until it has)
    coverage_s: float | None = None  # mission seconds to the first full coverage (every target once)
    idleness_mean_s: float = 0.0
    steady_from_round: int | None = None
    steady_from_s: float | None = None
    airborne_s: float = 0.0  # UAV-seconds in the air (with battery trips)
    battery_swaps: int = 0  # battery trips through the base completed
    min_landing_percent: float | None = None  # the lowest battery any UAV landed with
    uav_waits: int = 0  # spells with nobody up, the run waiting for a battery trip to end
    empty_sky_s: float = 0.0  # mission seconds of those spells: nobody patrols
    solver_fallbacks: int = 0
    flight_distance_m: float = 0.0  # every UAV's routed moves, all rounds
    detour_m: float = 0.0  # flight_distance_m minus the straight lines of the same moves
    comm_costs: list[float] = field(default_factory=list, repr=False)
    counts: list[int] = field(default_factory=list, repr=False)

    def row(self) -> dict[str, Any]:
        """Exactly the `--json` result keys of the issue (scripts read them; extras live in the log)."""
        d = asdict(self)
        return {k: d[k] for k in JSON_KEYS}

    def patrol_extra(self) -> dict[str, Any]:
        d = asdict(self)
        return {k: d[k] for k in PATROL_KEYS}

    @property
    def ended_well(self) -> bool:
        """Exit 0: a visits run reached its goal; a patrol ran to its duration or round cap."""
        if self.mode == "patrol":
            return self.reason in ("time_limit", "round_limit", "covered")
        return self.covered


def layer_altitudes_m(world: World) -> dict[str, float]:
    """Each UAV's layer above its home: the i-th UAV (mission order) flies altitude_m + i * spacing."""
    f = world.mission.flight
    return {u: f.altitude_m + i * f.layer_spacing_m for i, u in enumerate(world.mission.uav_ids)}


def _moves(routers: dict[str, LayerRouter], xy_m: NDArray[np.float64], moves: list[tuple[str, int, int]],
           speed_m_s: float) -> tuple[float, float, float]:
    """(routed metres, straight metres, the slowest move's seconds) of the moves (uav, from node,
    to node), routed in one batch per layer router (layers that block the same boxes share one).
    A routed move stops at each waypoint, as the flight flies it (one goto per leg)."""
    groups: dict[int, tuple[LayerRouter, list[tuple[int, int]]]] = {}
    for u, a, b in moves:
        lr = routers[u]
        groups.setdefault(id(lr), (lr, []))[1].append((a, b))
    routed_m = straight_m = slowest_s = 0.0
    for lr, pairs in groups.values():
        starts, goals = xy_m[[a for a, _ in pairs]], xy_m[[b for _, b in pairs]]
        for start, r in zip(starts, lr.routes(starts, goals), strict=True):
            routed_m += path_length_m(start.tolist(), r)
            slowest_s = max(slowest_s, _legs_s(start.tolist(), r, speed_m_s))
        straight_m += float(np.hypot(*(goals - starts).T).sum())
    return routed_m, straight_m, slowest_s


def _legs_s(start: list[float], route: tuple[tuple[float, float], ...], speed_m_s: float) -> float:
    pts = [tuple(start), *route]
    return sum(PX4_DEFAULTS.move_s(float(np.hypot(b[0] - a[0], b[1] - a[1])), speed_m_s)
               for a, b in zip(pts, pts[1:], strict=False))


def _home_m(router: LayerRouter, xy_m: NDArray[np.float64], node: int, base: int) -> float:
    return path_length_m(xy_m[node].tolist(), router.route(xy_m[node], xy_m[base]))


def _staged(world: World, plan: RoundPlan, positions: dict[str, int], layers_m: dict[str, float],
            routers: dict[str, LayerRouter], speed_factor: float = 1.0) -> tuple[RoundPlan, float, float]:
    """The round as the flight's transition rule flies it: the plan (its spares held where they
    are when only that keeps them heard, as the flight does; the flight's search over other
    hand-rounds of the nodes is left out, at seconds a round it would make a long patrol's
    simulation several times slower), its length (the stages one after the other) and the metres
    its stops add to the routed moves (a retracted move flies in towards the base and out
    again)."""
    if plan.master is None or not plan.assignment:
        return plan, 0.0, 0.0
    xy, f = world.graph.xy_m, world.mission.flight
    pool = [u for u in world.mission.uav_ids if u in plan.assignment]
    start = {u: (float(xy[positions[u]][0]), float(xy[positions[u]][1]), layers_m[u]) for u in pool}
    bx, by = (float(v) for v in xy[world.graph.base])
    # the flight's rule between the radios' real positions (real vehicles: speed factor 1; a
    # stub flown faster leaves its gotos further apart in mission time)
    c, acc = world.mission.comm, PX4_DEFAULTS.accel_m_s2

    def route_of(u: str, a: tr.Point, b: tr.Point) -> Route:
        return routers[u].route(a[:2], b[:2])

    transition = routed_rule(str(plan.master), (bx, by, c.base_antenna_m), c.range_m, f.speed_m_s, route_of,
                             straight_of(route_of), accel_m_s2=acc, min_separation_m=f.min_separation_m,
                             asynchrony=vehicle_asynchrony(f.arrive_tolerance_m, f.speed_m_s, acc, speed_factor),
                             boxes=world.graph.boxes)

    def goal_of(u: str, n: int) -> tr.Point:
        return float(xy[n][0]), float(xy[n][1]), layers_m[u]
    plan, staged = certified_assignment(plan, start, goal_of, transition, positions, tries=0)
    goals = {u: goal_of(u, n) for u, n in plan.assignment.items() if u in start}
    routed = {u: path_length_m(start[u][:2], route_of(u, start[u], g)) for u, g in goals.items()}
    return plan, sum(st.duration_s for st in staged.stages), tr.stops_extra_m(staged, start, goals, routed)


def _rotation(world: World) -> Rotation:
    m = world.mission
    f, fl = m.flight, m.fleet
    endurance = {u: e for u, e in uav_endurance_s(m).items() if e is not None}
    gap_s, waves = rotation_gap_s(m, world.graph)
    return Rotation(endurance, f.battery_leave_percent, f.battery_rejoin_percent, Recharge(fl.swap_s, fl.charge_s),
                    gap_s=gap_s, wave_of=waves_of(list(endurance), waves))


def _task_end_s(planner: RoundPlanner, task_until_s: dict[str, float]) -> float:
    """The latest end of a target task the coming commit frees (0 if none)."""
    return max((task_until_s.get(u, 0.0) for u, b in planner.busy.items() if b.rounds_left == 1), default=0.0)


def simulate(
    world: World,
    *,
    max_rounds: int | None = None,
    duration_s: float | None = None,
    log: RunLog | None = None,
    on_round: Callable[[int], None] | None = None,
    speed_factor: float = 1.0,
) -> SimResult:
    """Run the mission offline to its end (see the module); its steps are the flight's round
    loop's (`control.round_exec`): the round's events and the batteries, the end rule, a wait
    while nobody is up and a battery trip is pending, then plan, fly and record one round."""
    run = SimRun(world, max_rounds, duration_s, log, speed_factor)
    while True:
        run.apply_events()
        reason = run.end_reason()
        if reason is not None:
            break
        if not run.up():
            run.send_leavers_home()  # no round to hold them through: home at once
            if run.rot.trips:
                if run.wait_for_a_uav():
                    reason = "no_uav"
                    break
                continue
        run.fly_round()
        if on_round is not None:
            on_round(run.planner.round)
    return run.finish(reason)


class SimRun:
    """One offline run's state between rounds: the planner, where every UAV is, the batteries on
    their trips, the model clock and what the summary adds up."""

    def __init__(self, world: World, max_rounds: int | None, duration_s: float | None, log: RunLog | None,
                 speed_factor: float):
        self.world, self.log, self.speed_factor = world, log, speed_factor
        mission = self.mission = world.mission
        cfg = self.cfg = world.planner
        self.uavs = mission.uav_ids
        self.planner = RoundPlanner(world.graph, self.uavs, cfg)
        self.cap = max_rounds if max_rounds is not None else mission.planner.max_rounds
        self.limit_s = duration_s if duration_s is not None else mission.coverage.duration_s
        self.patrol = cfg.mode == "patrol"
        self.base = world.graph.base
        self.positions = {u: self.base for u in self.uavs}
        self.layers_m = layer_altitudes_m(world)
        router = Router(world.graph, mission.flight.obstacle_clearance_m, margin_m=TURN_MARGIN_M)
        self.routers = {u: router.layer(alt_m) for u, alt_m in self.layers_m.items()}
        self.xy_m = world.graph.xy_m
        self.speed_m_s = mission.flight.speed_m_s
        self.rot = _rotation(world)
        self.flown_m = self.straight_total_m = 0.0
        self.schedule: dict[int, list[Event]] = {}
        for e in mission.events:
            self.schedule.setdefault(e.round, []).append(e)
        self.costs: list[float] = []
        self.bottlenecks: list[float] = []
        self.fallbacks = 0
        self.t_s = self.airborne_s = 0.0
        self.coverage_s: float | None = 0.0 if self.planner.covered() else None
        self.task_until_s: dict[str, float] = {}
        self.applied_round = -1
        self.nobody_up = IdleWatch()
        self.waits, self.empty_sky_s = 0, 0.0  # spells with nobody to fly, and their mission seconds
        self.leavers: list[str] = []
        # patrols and battery runs fly as the flight does: each relay hop kept by its holder, the
        # moves in certified stages (core.transition); visits runs keep the planner's own
        # assignment, so that the chapter's figures stand as they were
        self.as_flown = self.patrol or bool(self.rot.batteries)
        self.prev_plan: RoundPlan | None = None
        if log is not None:
            log.write(self._header())

    def _header(self) -> dict[str, Any]:
        world, mission, cfg = self.world, self.mission, self.cfg
        return header_record(
            world.graph, policy=cfg.policy, solver=cfg.solver, beta=cfg.beta, normalise=cfg.normalise,
            window=cfg.window_rounds, uavs=list(self.uavs), mission=mission.name, seed=cfg.seed,
            min_visits=cfg.min_visits, lower_bound=world.lower_bound, mode="simulate",
            obstacle_tops_m=[b.top_m for b in world.graph.boxes], layers_m=self.layers_m,
            obstacle_clearance_m=mission.flight.obstacle_clearance_m, turn_margin_m=TURN_MARGIN_M,
            area=area_record(mission.area.bounds_m, mission.area.polygon),
            targets=sorted({t.node for t in cfg.targets}),
            origin={"lat_deg": world.frame.lat_deg, "lon_deg": world.frame.lon_deg,
                    "alt_amsl_m": world.frame.alt_amsl_m},
            coverage_mode=cfg.mode, revisit_s=list(cfg.revisit_s) or None, duration_s=self.limit_s,
            endurance_s=self.rot.endurance_s or None,
        )

    def up(self) -> list[str]:
        """The UAVs in the pool (active or busy), in mission order."""
        return [u for u in self.uavs if self.planner.states[u] in (UavState.ACTIVE, UavState.BUSY)]

    def send_home(self, us: list[str], at_s: float) -> float:
        """Start the leavers' trips through the base at `at_s`; their airborne seconds."""
        air_s = 0.0
        for u in us:
            trip = self.rot.send_home(u, at_s, _home_m(self.routers[u], self.xy_m, self.positions[u], self.base),
                                      self.speed_m_s, self.layers_m[u])
            air_s += trip.landed_s - at_s - PX4_DEFAULTS.disarm_s + PX4_DEFAULTS.takeoff_s(self.layers_m[u])
            self.positions[u] = self.base
        us.clear()
        return air_s

    def apply_events(self) -> None:
        """The round's scheduled events (once: a round waited for applies them once), the UAVs
        back from a battery swap, and those whose battery sends them home."""
        planner, rot = self.planner, self.rot
        if self.applied_round != planner.round:
            self.applied_round = planner.round
            for e in self.schedule.get(planner.round, []):
                if planner.apply_event(e.uav, e.kind, e.rounds, reason="scheduled") and e.kind == "rejoin":
                    self.positions[e.uav] = self.base
                    rot.refill(e.uav)
        for u in rot.back(self.t_s):
            if planner.apply_event(u, "rejoin", reason="battery swapped"):
                self.positions[u] = self.base
        for u in rot.due_home(self.up(), self.t_s):
            if planner.apply_event(u, "leave", reason=f"battery {rot.percent(u):.0f}%"):
                self.leavers.append(u)

    def end_reason(self) -> EndReason | None:
        """The flight's own end rule (`control.decide.loop.end_reason`)."""
        p = self.planner
        return end_reason(aborted=False, covered=p.covered() and not self.patrol, rounds=p.round,
                          max_rounds=self.cap, now_s=self.t_s, max_time_s=self.limit_s)

    def send_leavers_home(self) -> None:
        """The UAVs whose battery sent them home start their trips now."""
        self.airborne_s += self.send_home(self.leavers, self.t_s)

    def wait_for_a_uav(self) -> bool:
        """Nobody can fly until a battery trip is over: the flight waits for it however long it
        takes (the loop's own rule, `IdleWatch`), spending no round, up to the mission's time.
        True when the wait gives up (the run ends `no_uav`)."""
        rot, t_s, limit_s = self.rot, self.t_s, self.limit_s
        nxt = rot.next_ready_s()
        assert nxt is not None  # trips are pending
        look = self.nobody_up.nobody(t_s, nxt - t_s)
        if look.give_up:
            gave_up_at_s = (self.nobody_up.unknown_since_s or t_s) + self.nobody_up.give_up_s
            self.empty_sky_s += max(gave_up_at_s - t_s, 0.0)
            self.t_s = max(t_s, gave_up_at_s)
            return True
        until_s = nxt if limit_s is None else min(nxt, max(limit_s, t_s))
        if look.first:
            self.waits += 1
            if self.log is not None:
                first = min(rot.trips.values(), key=lambda tr_: (tr_.ready_s, tr_.uav))
                self.log.write({"type": "event", "t_s": round(t_s, 3), "kind": "no_uav_wait",
                                "uav": first.uav, "ready_in_s": round(nxt - t_s, 3)})
        self.empty_sky_s += until_s - t_s
        self.t_s = max(t_s, until_s)
        return False

    def plan_round(self) -> RoundPlan:
        """The planner's round for the UAVs up, ordered and meshed as the flight orders it."""
        self.nobody_up.somebody()
        mission, planner, xy_m = self.mission, self.planner, self.xy_m
        plan = planner.plan({u: self.positions[u] for u in self.up()})
        if self.as_flown:
            plan = tr.chain_ordered(plan, self.prev_plan, planner.last_nodes, xy_m)
            if mission.comm.link_model == "3d":  # the spares where the base hears them, as flown
                bx, by = (float(v) for v in xy_m[self.base])
                plan, _ = keep_spares_in_mesh(plan, xy_m, np.ones(len(xy_m), dtype=bool),
                                              (bx, by, mission.comm.base_antenna_m), self.layers_m,
                                              mission.comm.range_m - radios(mission).margin_m, planner.last_nodes,
                                              self.world.graph.boxes)
        return plan

    def fly_round(self) -> None:
        """Plan one round, fly its moves (in the flight's stages when flown as the flight flies),
        drain the batteries, commit it and record it."""
        plan = self.plan_round()
        planner, t_s = self.planner, self.t_s
        staged_s = stops_m = 0.0
        if self.as_flown:
            plan, staged_s, stops_m = _staged(self.world, plan, self.positions, self.layers_m, self.routers,
                                              self.speed_factor)
        moves = [(u, self.positions[u], n) for u, n in plan.assignment.items() if self.positions[u] != n]
        round_m, straight_m, slowest_s = _moves(self.routers, self.xy_m, moves, self.speed_m_s)
        slowest_s, round_m = max(slowest_s, staged_s), round_m + stops_m
        end_s = max(t_s + slowest_s, _task_end_s(planner, self.task_until_s))
        self.prev_plan = plan
        up = [u for u in plan.assignment if planner.states[u] in (UavState.ACTIVE, UavState.BUSY)]
        # the round is planned without the leavers, and they hold where they are while it flies
        # (a relay among them keeps the chain up): home once it is over, as the flight does
        self.rot.fly(up + self.leavers, end_s - t_s)
        self.airborne_s += (end_s - t_s) * len(up + self.leavers) + self.send_home(self.leavers, end_s)
        outcome = planner.commit(plan, dict(plan.assignment), t_s=end_s)
        for found in outcome.events:
            if isinstance(found, TargetDiscovery) and found.uav is not None:
                self.task_until_s[found.uav] = end_s + found.task_s
        self.flown_m += round_m
        self.straight_total_m += straight_m
        self.positions.update(plan.assignment)
        if plan.chain:
            self.costs.append(plan.comm_cost)
            self.bottlenecks.append(plan.bottleneck_cost)
        self.fallbacks += plan.solver == "exact-fallback"
        if self.coverage_s is None and planner.counts.covered(1):
            self.coverage_s = end_s
        if self.log is not None:
            rot = self.rot
            idle_r, idle_s = planner.idleness.current()
            self.log.write(round_record(plan, outcome.visits, list(plan.events) + list(outcome.events),
                                        distance_m=round_m, extra={
                                            "t_s": round(t_s, 3), "arrived_t_s": round(end_s, 3),
                                            "idleness_max_rounds": idle_r, "idleness_max_s": round(idle_s, 3),
                                            **({"battery": {u: round(p, 2) for u in self.uavs
                                                            if (p := rot.percent(u)) is not None}}
                                               if rot.batteries else {})}))
        self.t_s = end_s

    def finish(self, reason: EndReason) -> SimResult:
        """The run's result (and the log's summary record)."""
        planner, cfg, rot, costs = self.planner, self.cfg, self.rot, self.costs
        counts = planner.counts.total
        max_visits, avg_visits = visit_stats(counts, planner.counts.targets())
        idle = planner.idleness.stats(steady=self.patrol)
        landed = [t.landed_percent for t in rot.done] + [t.landed_percent for t in rot.trips.values()]
        result = SimResult(
            beta=cfg.beta,
            seed=self.world.seed_offset,
            policy=cfg.policy,
            solver=cfg.solver,
            rounds=planner.round,
            covered=bool(planner.covered()),
            max_visits=max_visits,
            avg_visits=avg_visits,
            comm_cost_mean=round(float(np.mean(costs)), 4) if costs else 0.0,
            comm_cost_max=round(float(np.max(costs)), 4) if costs else 0.0,
            bottleneck_max=round(float(np.max(self.bottlenecks)), 4) if self.bottlenecks else 0.0,
            lower_bound=self.world.lower_bound,
            mission_s=round(self.t_s, 3),
            idleness_mean_rounds=idle.mean_rounds,
            idleness_max_rounds=idle.max_rounds,
            idleness_max_s=idle.max_s,
            revisit_ok_fraction=idle.revisit_ok_fraction,
            leaves=planner.leaves,
            rejoins=planner.rejoins,
            mode=cfg.mode,
            reason=reason,
            coverage_s=None if self.coverage_s is None else round(self.coverage_s, 3),
            idleness_mean_s=idle.mean_s,
            steady_from_round=idle.from_round if idle.steady else None,
            steady_from_s=idle.from_s if idle.steady else None,
            airborne_s=round(self.airborne_s, 3),
            battery_swaps=len(rot.done),
            min_landing_percent=round(min(landed), 3) if landed else None,
            uav_waits=self.waits,
            empty_sky_s=round(self.empty_sky_s, 3),
            solver_fallbacks=self.fallbacks,
            flight_distance_m=round(self.flown_m, 3),
            detour_m=round(max(self.flown_m - self.straight_total_m, 0.0), 3),  # never negative from rounding
            comm_costs=costs,
            counts=counts.tolist(),
        )
        if self.log is not None:
            self.log.write(sim_summary_record(result.row(), result.solver_fallbacks, counts, {
                "flight_distance_m": result.flight_distance_m, "detour_m": result.detour_m,
                **result.patrol_extra()}))
        return result
