"""A mission made concrete: its map graph, local frame, targets and planner settings.

This is the one place that turns the mission's YAML vocabulary into the core's plain
parameters, so the core never imports the mission models. `load_world` / `parse_world` are
the complete check of a mission file: mission.py checks the schema and the rules across
sections, this module that the map can be built, and the World built while checking is the
one returned (a map is built once per file).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .core.energy import PX4_DEFAULTS, RESERVE_PERCENT, Recharge, landing_percent
from .core.geo import LocalFrame
from .core.geometry import Area, Box, points_in_polygon, random_boxes
from .core.graph import LinearCommModel, MapGraph, build_map_graph, grid_points_m, tether_lower_bound
from .core.link_reach import plane_warning, planning_range_m
from .core.polygons import PolygonObstacle
from .core.rotation import flight_per_battery_s, leave_gap_s, nominal_trip_s, resolve_rule
from .core.rounds import PlannerConfig, TargetSpec
from .core.vocab import Solver
from .errors import ExitCode, SwarmctlError
from .mission import Mission, Problem, parse_located, radios, read_mission_text

__all__ = ["World", "MapBuildError", "build_world", "load_world", "parse_world", "MAX_GRID_NODES", "MAX_GRID_EDGES",
           "MAX_LINK_BOX_CHECKS", "rotation_gap_s", "deepest_hop", "logistics_warnings", "validate_warnings",
           "Logistics", "logistics"]

# A grid this large would take minutes and gigabytes to build; far beyond any mission we fly.
MAX_GRID_NODES = 200_000
MAX_GRID_EDGES = 20_000_000
# Every obstacle is tested against every link (blocking, then the penalty radius), at about 10 ns
# a pair: 200 million pairs is a couple of seconds (a 1 km map at 5 m with 100 boxes is 150 million).
MAX_LINK_BOX_CHECKS = 200_000_000


class MapBuildError(SwarmctlError, ValueError):
    """The mission (with this seed offset) gives no usable map: bad input, not a crash."""

    exit_code = ExitCode.INPUT

    def lines(self, command: str, source: str = "") -> list[str]:
        return [f"{source}: obstacles: cannot build the map: {self} (other seeds, or fewer / smaller random obstacles)"]


@dataclass(frozen=True)
class World:
    mission: Mission
    graph: MapGraph
    frame: LocalFrame
    planner: PlannerConfig
    seed_offset: int

    @property
    def lower_bound(self) -> int:
        k = len(self.mission.uavs)
        hops = self.graph.hop_from_base
        # nodes beyond k hops can never be covered and are not coverage targets
        return tether_lower_bound(hops[hops <= k], k, self.planner.min_visits)


# Random box tops come from their own generator, seeded from the map seed and this stream
# tag, so that adding tops changes no box position or size for any seed (the chapter's maps
# and every test built on them stay exactly as they were).
TOP_STREAM = 0x70B5


def mission_boxes(mission: Mission, seed_offset: int = 0) -> tuple[Box, ...]:
    """The fixed boxes, then the random ones; each with its top (None: taller than every layer)."""
    fixed = tuple(Box(b.x_m, b.y_m, b.width_m, b.height_m, b.top_m) for b in mission.obstacles.boxes)
    r = mission.obstacles.random
    if r is None or r.count == 0:
        return fixed
    min_x, min_y, max_x, max_y = mission.area.bounds_m
    rand = random_boxes(
        max_x - min_x, max_y - min_y, r.count, r.min_size_m, r.max_size_m, r.seed + seed_offset,
        (mission.base.x_m - min_x, mission.base.y_m - min_y),
        clear_radius_m=mission.grid.spacing_m / 2,  # keep the base's own node free
    )
    tops: list[float | None] = [None] * len(rand)
    if r.min_top_m is not None and r.max_top_m is not None:
        top_rng = np.random.default_rng([r.seed + seed_offset, TOP_STREAM])
        tops = [float(t) for t in r.min_top_m + top_rng.random(len(rand)) * (r.max_top_m - r.min_top_m)]
    return fixed + tuple(Box(b.x_m + min_x, b.y_m + min_y, b.width_m, b.height_m, top)
                         for b, top in zip(rand, tops, strict=True))


def mission_polygons(mission: Mission) -> tuple[PolygonObstacle, ...]:
    """The polygon obstacles, in the file's order."""
    return tuple(PolygonObstacle(tuple((float(x), float(y)) for x, y in p.vertices), p.top_m)
                 for p in mission.obstacles.polygons)


def mission_area(mission: Mission) -> Area:
    """The area as the map builder takes it: (width_m, height_m) or the polygon's vertices."""
    a = mission.area
    if a.polygon is not None:
        return a.polygon
    assert a.width_m is not None and a.height_m is not None  # Area's validator: both, or a polygon
    return (a.width_m, a.height_m)


def build_world(
    mission: Mission,
    seed_offset: int = 0,
    *,
    beta: float | None = None,
    policy: str | None = None,
    solver: Solver | None = None,
    min_visits: int | None = None,
) -> World:
    """Build the map for `mission`; a seed offset shifts both the random obstacles and the planner.

    A target's task lasts ceil(task_s / sim_round_s) rounds offline; a flight times it on its
    clock instead (`control.swarm.flight_world`), keeping task_s here for that."""
    area = mission_area(mission)
    c = mission.comm
    # with link_model 3d a shorter horizontal reach, so that planned links hold in 3D (link_reach)
    model = LinearCommModel(planning_range_m(radios(mission)), c.max_cost, c.obstacle_penalty, c.penalty_radius_m,
                            c.penalty_reference)
    try:
        graph = build_map_graph(
            area, mission.grid.spacing_m, (mission.base.x_m, mission.base.y_m),
            mission_boxes(mission, seed_offset), model, mission_polygons(mission),
        )
    except ValueError as exc:
        raise MapBuildError(f"seed offset {seed_offset}: {exc}") from exc
    p = mission.planner
    nodes = [graph.nearest_node(t.x_m, t.y_m) for t in mission.targets]
    # Two targets on one node: the planner uses the last one's spec, while a flight has always
    # timed the task by the first one's task_s; every spec on a node carries that first task_s
    # so that neither changes.
    first_task_s: dict[int, float] = {}
    for n, t in zip(nodes, mission.targets, strict=True):
        first_task_s.setdefault(n, t.task_s)
    targets = tuple(
        TargetSpec(n, max(1, math.ceil(t.task_s / p.sim_round_s)), first_task_s[n])
        for n, t in zip(nodes, mission.targets, strict=True)
    )
    cfg = PlannerConfig(
        beta=mission.coverage.beta if beta is None else beta,
        policy=p.policy if policy is None else policy,
        solver=p.solver if solver is None else solver,
        seed=p.seed + seed_offset,
        min_visits=mission.coverage.min_visits if min_visits is None else min_visits,
        normalise=mission.coverage.normalise,
        window_rounds=mission.coverage.window_rounds,
        targets=targets,
        mode=mission.coverage.mode,
        revisit_s=node_revisit_s(mission, graph),
    )
    o = mission.origin  # with `origin: auto` a stand-in: the flight sets the frame from the homes
    return World(mission, graph, LocalFrame(o.lat_deg, o.lon_deg, o.alt_amsl_m), cfg, seed_offset)


def node_revisit_s(mission: Mission, graph: MapGraph) -> tuple[float, ...]:
    """Each node's revisit period (`coverage.revisit_s`): the shortest of the polygons it lies in,
    else the region without a polygon, else inf (none); empty when the mission gives none."""
    regions = mission.coverage.revisit_s
    if not regions:
        return ()
    rest = next((r.revisit_s for r in regions if r.polygon is None), math.inf)
    out = np.full(graph.n_nodes, math.inf)
    for r in regions:
        if r.polygon is not None:
            inside = points_in_polygon(graph.xy_m, r.polygon)
            out[inside] = np.minimum(out[inside], r.revisit_s)
    out[np.isinf(out)] = rest
    return tuple(float(v) for v in out)


def uav_endurance_s(mission: Mission) -> dict[str, float | None]:
    """Each UAV's hover time on a full battery (its own, else the fleet's; None: not modelled)."""
    return {u.id: u.endurance_s if u.endurance_s is not None else mission.fleet.endurance_s for u in mission.uavs}


def deepest_hop(graph: MapGraph, fleet: int) -> int:
    """How many UAVs the chain to the farthest coverage target needs: its hops from the base
    (a node more hops out than the fleet has UAVs is no target)."""
    hops = graph.hop_from_base
    reach = hops[hops <= fleet]
    return int(reach.max()) if len(reach) else 0


@dataclass(frozen=True)
class Logistics:
    """The figures a rotation rule is chosen from: the fleet's shortest battery's flight
    between rejoin and leave, one trip through the base from half the map's reach (the mean
    leaver is somewhere in between; measured: a gap for the farthest trip sent waves home
    earlier than they needed and patrolled worse), the UAVs with a battery, the deepest hop."""

    flight_s: float
    trip_s: float
    fleet: int
    deepest_hop: int
    endurance_s: float
    recharge: Recharge

    def rule(self, rule: str) -> str:
        return resolve_rule(rule, self.flight_s, self.trip_s, self.fleet, self.deepest_hop)


def logistics(mission: Mission, graph: MapGraph) -> Logistics | None:
    """None: no UAV has a modelled battery."""
    endurance = [e for e in uav_endurance_s(mission).values() if e is not None]
    if not endurance:
        return None
    f, fl = mission.flight, mission.fleet
    recharge = Recharge(fl.swap_s, fl.charge_s)
    far_m = float(np.hypot(*(graph.xy_m - graph.xy_m[graph.base]).T).max())
    e = min(endurance)
    flight_s = flight_per_battery_s(e, f.battery_leave_percent, f.battery_rejoin_percent, recharge,
                                    layer_alt_m=f.altitude_m)
    trip_s = nominal_trip_s(far_m / 2.0, f.speed_m_s, f.altitude_m, e, f.battery_leave_percent,
                            f.battery_rejoin_percent, recharge)
    return Logistics(flight_s, trip_s, len(endurance), deepest_hop(graph, len(mission.uavs)), e, recharge)


def rotation_gap_s(mission: Mission, graph: MapGraph) -> tuple[float, int]:
    """The least time between two waves of battery leaves under the mission's `fleet.rotation`,
    and how many waves (`core.rotation.leave_gap_s`)."""
    lg = logistics(mission, graph)
    if lg is None:
        return 0.0, 1
    return leave_gap_s(mission.fleet.rotation, lg.flight_s, lg.trip_s, lg.fleet, lg.deepest_hop)


def validate_warnings(world: World) -> list[str]:
    """What `validate` warns about a mission that loads: links that break in the air, a sky the
    batteries empty, nodes no chain reaches."""
    m, g = world.mission, world.graph
    out = [w for w in (plane_warning(radios(m)),) if w is not None]
    out += logistics_warnings(m, g)
    if int(g.hop_from_base.max()) > len(m.uavs):
        out.append(f"some nodes are more than {len(m.uavs)} hops from the base and can never be covered")
    return out


def logistics_warnings(mission: Mission, graph: MapGraph) -> list[str]:
    """What the fleet's batteries do to the sky, when it is bad news (for `validate`): a base
    too slow for anyone to stay up, or a rotation that empties the sky every battery."""
    lg = logistics(mission, graph)
    if lg is None:
        return []
    f, fl = mission.flight, mission.fleet
    flight_s, trip_s, n = lg.flight_s, lg.trip_s, lg.fleet
    ground = (f"a {fl.swap_s:g} s swap" if fl.charge_s is None
              else f"charging to {f.battery_rejoin_percent:g} % at {fl.charge_s:g} s a full charge")
    trip = (f"a battery trip takes about {trip_s:.0f} s (home, landing, {ground}, the climb back) and a battery "
            f"flies {flight_s:.0f} s between rejoin and leave ({lg.endurance_s:g} s endurance, "
            f"{f.battery_leave_percent:g} % leave)")
    if flight_s <= 0.0:
        return [f"fleet: the base cannot keep anyone up: {trip} (fix: a battery_rejoin_percent above "
                "battery_leave_percent, or a longer endurance)"]
    if trip_s > (n - 1) * flight_s:
        short_s = trip_s - (n - 1) * flight_s
        fixes = [f"at least {math.ceil(trip_s / flight_s) + 1} UAVs"]
        ground_s, _ = lg.recharge.ground_s(f.battery_leave_percent, f.battery_rejoin_percent)
        if short_s < ground_s:
            fixes.append(f"fleet.swap_s at most {math.floor(fl.swap_s - short_s)}" if fl.charge_s is None else
                         f"fleet.charge_s at most {math.floor(fl.charge_s * (ground_s - short_s) / ground_s)}")
        fixes.append("a longer endurance")
        return [f"fleet: the base cannot keep anyone up: {trip}; {n} UAVs keep one up only while a trip takes at "
                f"most {n - 1} x {flight_s:.0f} s, so the sky empties for at least {short_s:.0f} s of every "
                f"{flight_s + trip_s:.0f} s (fix: {', or '.join(fixes)})"]
    if mission.coverage.mode == "patrol" and n > 1 and lg.rule(fl.rotation) == "joint":
        hop = lg.deepest_hop
        avg = n * flight_s / (flight_s + trip_s)
        why = ("fleet.rotation joint" if fl.rotation == "joint" else
               f"fleet.rotation auto: spread out, {n} UAVs would keep {avg:.1f} up on average, fewer than the "
               f"{hop} the farthest ring needs")
        need = math.ceil(hop * (flight_s + trip_s) / flight_s)
        return [f"fleet: all {n} batteries rotate together ({why}): {trip}, so the sky empties for about "
                f"{trip_s:.0f} s of every {flight_s + trip_s:.0f} s; the run waits for them (fix, if that matters: "
                f"{need} UAVs or more, or a longer endurance or a quicker base, for fleet.rotation auto to spread "
                "the trips)"]
    return []


def _patrol_problems(m: Mission, graph: MapGraph) -> list[Problem]:
    """Revisit polygons must hold a node, and a UAV sent home at the battery threshold must land
    above the reserve (from the farthest node, after a whole round: the leave waits for it)."""
    problems: list[Problem] = []
    for i, r in enumerate(m.coverage.revisit_s or ()):
        if r.polygon is not None and not points_in_polygon(graph.xy_m, r.polygon).any():
            problems.append((("coverage", "revisit_s", i, "polygon"),
                             "holds no node of the map (a polygon round at least one grid node)"))
    f = m.flight
    far_m = float(np.hypot(*(graph.xy_m - graph.xy_m[graph.base]).T).max())
    for i, (uid, endurance) in enumerate(uav_endurance_s(m).items()):
        if endurance is None:
            continue
        alt_m = f.altitude_m + i * f.layer_spacing_m
        home_s = PX4_DEFAULTS.move_s(far_m, f.speed_m_s) + PX4_DEFAULTS.landing_s(alt_m)
        lands = landing_percent(f.battery_leave_percent, endurance, f.round_timeout_s, home_s)
        if lands < RESERVE_PERCENT:
            need = f.battery_leave_percent + RESERVE_PERCENT - lands
            where = ("uavs", i, "endurance_s") if m.uavs[i].endurance_s is not None else ("fleet", "endurance_s")
            problems.append((where, f"{uid} sent home at flight.battery_leave_percent {f.battery_leave_percent:g}% "
                             f"may land at {lands:.0f}%, below the {RESERVE_PERCENT:g}% reserve (PX4's BAT_LOW_THR): "
                             f"{home_s:.0f} s home from {far_m:.0f} m plus a round of up to {f.round_timeout_s:g} s "
                             f"(raise battery_leave_percent to {math.ceil(need)} or more, or the endurance)"))
    return problems


def _map_checks(m: Mission) -> tuple[list[Problem], World | None]:
    """The map must be buildable: a sane grid size, and at least the base's node free.
    Returns the problems, or none and the World built to find that out."""
    min_x, min_y, max_x, max_y = m.area.bounds_m
    s = m.grid.spacing_m
    nodes = (math.floor((max_x - min_x) / s) + 2) * (math.floor((max_y - min_y) / s) + 2)
    links_per_node = math.pi * (planning_range_m(radios(m)) / s + 1) ** 2  # the links the planner builds
    if nodes > MAX_GRID_NODES or nodes * links_per_node > MAX_GRID_EDGES:
        return [(("grid", "spacing_m"),
                 f"about {nodes} grid nodes and {int(nodes * links_per_node)} links "
                 f"(at most {MAX_GRID_NODES} nodes and {MAX_GRID_EDGES} links: raise spacing_m)")], None
    # a polygon costs about as much as a box per vertex (one edge test each)
    n_boxes = len(m.obstacles.boxes) + (m.obstacles.random.count if m.obstacles.random else 0) \
        + sum(len(p.vertices) for p in m.obstacles.polygons)
    links = int(nodes * links_per_node)
    if links * n_boxes > MAX_LINK_BOX_CHECKS:
        return [(("obstacles",),
                 f"{n_boxes} obstacles on about {links} links are {links * n_boxes} obstacle-link tests "
                 f"(at most {MAX_LINK_BOX_CHECKS}: fewer obstacles, a larger spacing_m or a shorter range_m)")], None
    if len(grid_points_m(mission_area(m), s)) == 0:
        return [(("grid", "spacing_m"), "no grid node (at spacing_m/2 + i * spacing_m) lies inside the area "
                 "(a spacing_m that fits the area)")], None
    try:
        w = build_world(m)
        problems = _patrol_problems(m, w.graph)
        return problems, (None if problems else w)
    except ValueError as exc:
        cause = exc.__cause__ or exc  # the map builder's own words, without the seed prefix
        obstacles = m.obstacles.boxes or m.obstacles.random or m.obstacles.polygons
        return [(("obstacles",) if obstacles else ("grid", "spacing_m"),
                 f"cannot build the map: {cause} (a grid node inside the area and clear of obstacles)")], None


def parse_world(text: str, file: str = "<mission>") -> World:
    """Parse and check YAML text completely, map included; MissionError lists every problem
    of the first stage that finds any (schema, then cross-section rules, then the map)."""
    located = parse_located(text, file)
    problems, world = _map_checks(located.mission)
    if world is None:
        raise located.error(problems)
    return world


def load_world(path: str | Path) -> World:
    """Read and check a mission file completely and build its map; MissionError (never a
    traceback) on any problem."""
    return parse_world(read_mission_text(path), str(Path(path)))
