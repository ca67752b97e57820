"""Mission files: YAML in, frozen typed models out.

Every problem in a file is reported as one line `FILE:LINE: field.path: what is wrong (what is
allowed)` through `MissionError`; the CLI prints those lines and exits with code 2. Nothing here
raises a traceback for bad user input. This module checks the schema and the rules across
sections; whether the map can be built is checked by `world.load_world`, which builds it once.

Frame: `x_m` east and `y_m` north of `origin`, in metres. A rectangular area spans
[0, width_m] x [0, height_m]; obstacle boxes are given by their south-west corner.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..core.link_reach import Radios, default_margin_m, reach_problem
from ..core.vocab import LinkModel, Policy, Solver
from .field_checks import read_signing_key, signing_key_problem, url_port
from .gcs import Gcs, gcs_problem
from .patrol import Coverage, Fleet
from .problems import LineMap, MissionError, MissionProblem, Problem, dotted, line_for, mission_error
from .schema_errors import allowed_for, clean_message
from .shapes import MAX_POLYGONS, PolygonSpec, RallyPoint, check_polygon
from .yamlsafe import MAX_FILE_BYTES, load_yaml

__all__ = [
    "PX4_SITL_HOME",
    "LineMap",
    "LocatedMission",
    "Mission",
    "MissionError",
    "MissionProblem",
    "Problem",
    "load_mission",
    "mission_error",
    "parse_located",
    "parse_mission",
    "read_mission_text",
    "radios",
    "read_signing_key",  # re-exported: it lives in field_checks
    "signing_key_problem",
]

# Every number has a physical range, tight enough that nothing computed from a valid mission can
# overflow (grid sizes, c_comm sums, task rounds, WGS84 conversions, timeouts): the mission
# file reference (docs/mission-reference.md, generated from these models) lists them. Strict:
# YAML `true` or a quoted "5" is a typing mistake, not a number (ints still pass as floats).
MAP_M = 100_000.0  # 100 km: coordinates and lengths on the map; a tethered swarm spans a few km
DAY_S = 86_400.0  # durations: a day
MAX_COST = 1e6  # costs and weights: sums over chains and visit counts stay far below float range
MAX_ROUNDS = 1_000_000  # round numbers and counts: a run of a million rounds is already days long


def _f(*, gt: float | None = None, ge: float | None = None, le: float) -> Any:
    """A finite float's range (gt or ge, and le) for Annotated[float, ...]."""
    return Field(strict=True, gt=gt, ge=ge, le=le, allow_inf_nan=False)


Coord = Annotated[float, _f(ge=-MAP_M, le=MAP_M)]
Length = Annotated[float, _f(gt=0, le=MAP_M)]
NonNegLength = Annotated[float, _f(ge=0, le=MAP_M)]
Cost = Annotated[float, _f(ge=0, le=MAX_COST)]
Duration = Annotated[float, _f(ge=0, le=DAY_S)]
PositiveDuration = Annotated[float, _f(gt=0, le=DAY_S)]
Altitude = Annotated[float, _f(gt=0, le=10_000.0)]  # 10 km: above any multicopter's ceiling
Percent = Annotated[float, _f(ge=0, le=100)]
Rounds = Annotated[int, Field(strict=True, ge=1, le=MAX_ROUNDS)]
# numpy's generators take no negative seeds; 32 bits name more maps than anyone will sweep
Seed = Annotated[int, Field(strict=True, ge=0, le=2**32 - 1)]
StrictBool = Annotated[bool, Field(strict=True)]
MAX_BOXES = 1_000  # fixed boxes; map building time grows with boxes x links (world.py caps that too)
MAX_VERTICES = 1_000
MAX_TARGETS = 1_000
MAX_UAVS = 250  # one sysid each, 1..250
# The controller's own MAVLink system id, outside the vehicles' 1..MAX_UAVS: MAVSDK's default
# (245) is a vehicle's id in a fleet of 245 or more, and MAVSDK never answered that vehicle
GROUND_SYSID = 254
MAX_EVENTS = 2_000
MAX_FAULTS = 1_000


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class Origin(_Model):
    lat_deg: Annotated[float, Field(strict=True, ge=-90, le=90, allow_inf_nan=False)]
    lon_deg: Annotated[float, Field(strict=True, ge=-180, le=180, allow_inf_nan=False)]
    alt_amsl_m: Annotated[float, _f(ge=-1_000.0, le=10_000.0)] = 0.0
    # `origin: auto` in the file: the flight puts the base station at the centroid of the UAVs'
    # homes (the numbers above are then PX4 SITL's default home, where a bundled stub starts)
    auto: StrictBool = False


# Where PX4's SITL puts a vehicle unless told otherwise (PX4_HOME_LAT/LON/ALT)
PX4_SITL_HOME = Origin(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)


class Area(_Model):
    width_m: Length | None = None
    height_m: Length | None = None
    polygon: Annotated[tuple[tuple[Coord, Coord], ...], Field(max_length=MAX_VERTICES)] | None = None

    @model_validator(mode="after")
    def _one_shape(self) -> Area:
        rect = self.width_m is not None or self.height_m is not None
        if rect and self.polygon is not None:
            raise ValueError("give either width_m/height_m or polygon, not both")
        if self.polygon is None and (self.width_m is None or self.height_m is None):
            raise ValueError("needs width_m and height_m (or a polygon)")
        if self.polygon is not None and len(self.polygon) < 3:
            raise ValueError("a polygon needs at least 3 [x_m, y_m] vertices")
        check_polygon(self.polygon)
        return self

    @property
    def bounds_m(self) -> tuple[float, float, float, float]:
        """(min_x, min_y, max_x, max_y) of the area."""
        if self.polygon is None:
            return (0.0, 0.0, float(self.width_m), float(self.height_m))  # type: ignore[arg-type]
        xs = [p[0] for p in self.polygon]
        ys = [p[1] for p in self.polygon]
        return (min(xs), min(ys), max(xs), max(ys))


class Grid(_Model):
    # 0.1 m: finer than any GPS, and grid sizes stay computable (world.py caps the node count)
    spacing_m: Annotated[float, _f(ge=0.1, le=MAP_M)] = 5.0


class Point(_Model):
    x_m: Coord
    y_m: Coord


class BoxSpec(_Model):
    x_m: Coord
    y_m: Coord
    width_m: Length  # east
    height_m: Length  # north (the box's footprint, not how tall it is: that is top_m)
    top_m: Altitude | None = None  # its top above the launch ground; absent: taller than every layer


class RandomObstacles(_Model):
    count: Annotated[int, Field(strict=True, ge=0, le=10_000)] = 0
    min_size_m: Length = 5.0
    max_size_m: Length = 15.0
    seed: Seed = 0
    min_top_m: Altitude | None = None  # tops drawn uniformly in [min, max]; absent: taller than every layer
    max_top_m: Altitude | None = None

    @model_validator(mode="after")
    def _sizes(self) -> RandomObstacles:
        if self.min_size_m > self.max_size_m:
            raise ValueError("min_size_m must not exceed max_size_m")
        if (self.min_top_m is None) != (self.max_top_m is None):
            raise ValueError("give both min_top_m and max_top_m, or neither")
        if self.min_top_m is not None and self.max_top_m is not None and self.min_top_m > self.max_top_m:
            raise ValueError("min_top_m must not exceed max_top_m")
        return self


class Obstacles(_Model):
    boxes: Annotated[tuple[BoxSpec, ...], Field(max_length=MAX_BOXES)] = ()
    polygons: Annotated[tuple[PolygonSpec, ...], Field(max_length=MAX_POLYGONS)] = ()
    random: RandomObstacles | None = None


class Target(_Model):
    x_m: Coord
    y_m: Coord
    task_s: Duration = 30.0


class Comm(_Model):
    # 30 m: with the default layers (10 m up, 2 m apart) a ground antenna still joins five UAVs
    # over 20 m of map in the air; the chapter's 12 m radio is missions/paper_70x70.yaml's plane
    range_m: Annotated[float, _f(ge=0.1, le=10_000.0)] = 30.0  # 10 km: beyond any relay radio
    max_cost: Annotated[float, _f(gt=0, le=MAX_COST)] = 10.0
    obstacle_penalty: Cost = 2.0
    penalty_radius_m: NonNegLength = 3.0
    # what "obstacles within penalty_radius_m of the link" is measured from
    penalty_reference: Literal["segment", "midpoint"] = "segment"
    # 3d: every planned link holds between the radios' real positions, layers and base antenna
    # included, with link_margin_m to spare (see link_reach); horizontal: links as the chapter
    # draws them, on the map plane, which breaks in the air when the layers are high
    link_model: LinkModel = "3d"
    base_antenna_m: Annotated[float, _f(ge=0, le=1_000.0)] = 0.0  # above the launch ground
    # default: 2 x (flight.arrive_tolerance_m + link_reach.TRACKING_M + link_reach.MOTION_M)
    link_margin_m: Annotated[float, _f(ge=0, le=1_000.0)] | None = None


RETIRED_DEFAULT = ("`default` is no longer a policy name: swarmctl's quick one-round lookahead, called `default` "
                   "before, is `lookahead`; the default (planner.policy left out) is `reach-cheap` "
                   "(see docs/policies.md)")


class Planner(_Model):
    policy: Policy = "reach-cheap"  # docs/policies.md: the best on the family bench and the demo
    solver: Solver = "dual-ascent"
    seed: Seed = 0
    max_rounds: Rounds = 5000
    # The offline simulator has no clock: a target's task_s becomes ceil(task_s / sim_round_s) rounds.
    sim_round_s: Annotated[float, _f(ge=0.1, le=DAY_S)] = 10.0

    @field_validator("policy", mode="before")
    @classmethod
    def _retired_name(cls, v: Any) -> Any:
        # `default` named the lookahead policy until the default became another one: a file that
        # says it meant either, and flying the other without a word would be wrong either way
        if v == "default":
            raise ValueError(RETIRED_DEFAULT)
        return v


_URL_RE = re.compile(r"^(udpin|udp|udpout|tcpin|tcpout|tcp|serial)://.+$")


class Uav(_Model):
    id: Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")]
    sysid: Annotated[int, Field(strict=True, ge=1, le=250)]  # PX4's MAV_SYS_ID range
    url: Annotated[str, Field(pattern=_URL_RE.pattern)]
    endurance_s: PositiveDuration | None = None  # this UAV's hover time on a full battery (fleet.endurance_s)


class Flight(_Model):
    altitude_m: Altitude = 10.0
    layer_spacing_m: Annotated[float, _f(ge=0, le=1_000.0)] = 2.0
    speed_m_s: Annotated[float, _f(gt=0, le=100.0)] = 5.0  # 100 m/s: beyond any multicopter
    arrive_tolerance_m: Annotated[float, _f(gt=0, le=1_000.0)] = 1.0
    round_timeout_s: PositiveDuration = 30.0
    geofence_margin_m: Annotated[float, _f(ge=0, le=10_000.0)] = 10.0
    max_altitude_m: Altitude = 120.0
    connect_timeout_s: PositiveDuration = 20.0
    quorum: Annotated[int, Field(strict=True, ge=1)] | None = None  # default: every mission UAV
    battery_leave_percent: Percent = 25.0
    battery_rejoin_percent: Percent = 80.0
    end_action: Literal["rtl", "land"] = "rtl"
    # when the log or checkpoint cannot be written: fly on without it, or bring everyone home
    on_record_loss: Literal["continue", "return"] = "continue"
    # mission seconds to wait for UAVs to come back when too few are left to reach every target
    unreachable_wait_s: Duration = 600.0
    launch_radius_m: Length = 30.0  # every vehicle's home within this of the base station
    home_spread_m: NonNegLength = 5.0  # homes whose altitudes differ by more are reported ...
    on_home_spread: Literal["warn", "refuse"] = "warn"  # ... and flown anyway, or refused
    min_separation_m: Annotated[float, _f(ge=0, le=1_000.0)] = 1.5  # 3D, between any two UAVs
    obstacle_clearance_m: NonNegLength = 2.0  # a layer flies over a box only this far above its top


class Safety(_Model):
    """What each vehicle is told to do on its own, set in preflight and read back."""

    fence: StrictBool = True  # upload an inclusion fence (area + margin), no-fly exclusions and GF_MAX_VER_DIST
    fence_action: Literal["warn", "hold", "rtl", "land"] = "rtl"  # GF_ACTION on a breach
    link_loss_action: Literal["hold", "rtl", "land"] = "rtl"  # NAV_DLL_ACT when the controller is gone
    link_loss_timeout_s: Annotated[float, _f(ge=5.0, le=300.0)] = 10.0  # COM_DL_LOSS_T (PX4: >= 5 s)
    # MAVLink 2 signing: a file holding the swarm's 32-byte key as 64 hex digits (path relative
    # to the working directory); the controller then signs everything it sends and drops
    # whatever the vehicles did not sign with it
    signing_key_file: Annotated[str, Field(min_length=1, max_length=4096)] | None = None
    # safe landing points (a .plan file's rally points, kept for export-plan; not uploaded yet)
    rally_points: Annotated[tuple[RallyPoint, ...], Field(max_length=MAX_TARGETS)] = ()


class Event(_Model):
    round: Annotated[int, Field(strict=True, ge=0, le=MAX_ROUNDS)]
    uav: str
    kind: Literal["busy", "free", "missing", "rejoin", "leave"]  # a RequestKind a mission may schedule
    rounds: Rounds | None = None  # busy only: how long; absent = until "free"


class Fault(_Model):
    uav: str
    at_s: Duration
    kind: Literal["link_loss", "crash", "freeze", "battery", "refuse_commands", "gps_loss"]
    duration_s: Duration | None = None
    percent: Percent | None = None
    direction: Literal["both", "uplink", "downlink"] = "both"
    mode: Literal["nack", "no_ack"] = "nack"

    @model_validator(mode="after")
    def _percent(self) -> Fault:
        if self.kind == "battery" and self.percent is None:
            raise ValueError("a battery fault needs percent (0-100)")
        return self


class Sitl(_Model):
    speed_factor: Annotated[float, _f(ge=0.01, le=1_000.0)] = 1.0
    faults: Annotated[tuple[Fault, ...], Field(max_length=MAX_FAULTS)] = ()
    gps_noise_m: Annotated[float, _f(ge=0, le=1_000.0)] = 0.0


class Mission(_Model):
    name: Annotated[str, Field(min_length=1)]
    origin: Origin
    area: Area
    grid: Grid = Grid()
    base: Point
    obstacles: Obstacles = Obstacles()
    targets: Annotated[tuple[Target, ...], Field(max_length=MAX_TARGETS)] = ()
    comm: Comm = Comm()
    coverage: Coverage = Coverage()
    planner: Planner = Planner()
    uavs: Annotated[tuple[Uav, ...], Field(min_length=1, max_length=MAX_UAVS)]
    fleet: Fleet = Fleet()
    flight: Flight = Flight()
    safety: Safety = Safety()
    events: Annotated[tuple[Event, ...], Field(max_length=MAX_EVENTS)] = ()
    sitl: Sitl = Sitl()
    gcs: Gcs | None = None  # mission_gcs.py

    def uav(self, uav_id: str) -> Uav:
        for u in self.uavs:
            if u.id == uav_id:
                return u
        raise KeyError(uav_id)

    @model_validator(mode="before")
    @classmethod
    def _origin_auto(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("origin") == "auto":
            return {**data, "origin": {**PX4_SITL_HOME.model_dump(), "auto": True}}
        return data

    @model_validator(mode="before")
    @classmethod
    def _default_policy_for_the_mode(cls, data: Any) -> Any:
        # the default is the best policy for what the mission does: reach-cheap covers soonest
        # on cheap chains, but a patrol's worst idleness is lowest with lookahead's rounds
        # (patrol_70x70 in the simulator: 1544 s against 1728 s; docs/policies.md); anything
        # malformed is left for the fields' own checks
        if not isinstance(data, dict) or not isinstance(data.get("coverage"), dict) \
                or data["coverage"].get("mode") != "patrol":
            return data
        planner = data.get("planner", {})
        if isinstance(planner, dict) and "policy" not in planner:
            return {**data, "planner": {**planner, "policy": "lookahead"}}
        return data

    @property
    def uav_ids(self) -> tuple[str, ...]:
        return tuple(u.id for u in self.uavs)


def _cross_checks(m: Mission) -> list[Problem]:
    """Rules that span several sections; each returns (field path, message (allowed))."""
    problems: list[Problem] = []
    ids = [u.id for u in m.uavs]
    seen: dict[str, int] = {}
    for i, uid in enumerate(ids):
        if uid in seen:
            problems.append((("uavs", i, "id"), f"duplicate UAV id {uid!r} (ids must be unique)"))
        seen.setdefault(uid, i)
    sysids: dict[int, str] = {}
    for i, u in enumerate(m.uavs):
        if u.sysid in sysids:
            problems.append(
                (("uavs", i, "sysid"),
                 f"sysid {u.sysid} is already used by {sysids[u.sysid]!r} "
                 "(MAVSDK merges vehicles with equal sysids; give each UAV its own)")
            )
        sysids.setdefault(u.sysid, u.id)
    ports: dict[int, str] = {}
    for i, u in enumerate(m.uavs):
        port, wrong = url_port(u.url)
        if wrong:
            problems.append((("uavs", i, "url"), wrong))
        elif port is not None and u.url.startswith(("udpin://", "udp://")):
            if port in ports:  # as numbers: :014540 is :14540
                problems.append(
                    (("uavs", i, "url"),
                     f"port {port} is already used by {ports[port]!r} "
                     "(a second bind of a UDP port steals the traffic; one port per UAV)")
                )
            ports.setdefault(port, u.id)
    if m.gcs is not None and (why := gcs_problem(m.gcs.url, ports)) is not None:
        problems.append((("gcs", "url"), why))
    min_x, min_y, max_x, max_y = m.area.bounds_m
    # one polygon test for the base and every target: a call per point would cost
    # targets x vertices Python iterations (a million at the caps)
    inside = _inside(m.area, [(m.base.x_m, m.base.y_m)] + [(t.x_m, t.y_m) for t in m.targets])
    if not inside[0]:
        where = ("inside the polygon" if m.area.polygon is not None
                 else f"x_m in [{min_x}, {max_x}], y_m in [{min_y}, {max_y}]")
        problems.append((("base",), f"base ({m.base.x_m}, {m.base.y_m}) lies outside the area ({where})"))
    for i in range(len(m.targets)):
        if not inside[i + 1]:
            problems.append(((("targets", i)), "target lies outside the area (inside the area)"))
    known = set(ids)
    for i, e in enumerate(m.events):
        if e.uav not in known:
            problems.append((("events", i, "uav"), f"unknown UAV {e.uav!r} (one of {sorted(known)})"))
        if e.rounds is not None and e.kind != "busy":
            problems.append((("events", i, "rounds"), "only busy events take rounds (remove it)"))
    for i, f in enumerate(m.sitl.faults):
        if f.uav not in known:
            problems.append(
                (("sitl", "faults", i, "uav"), f"unknown UAV {f.uav!r} (one of {sorted(known)})")
            )
    if m.flight.quorum is not None and m.flight.quorum > len(m.uavs):
        problems.append(
            (("flight", "quorum"), f"quorum {m.flight.quorum} exceeds the {len(m.uavs)} mission UAVs "
             f"(1..{len(m.uavs)})")
        )
    top = m.flight.altitude_m + (len(m.uavs) - 1) * m.flight.layer_spacing_m
    if top > m.flight.max_altitude_m:
        problems.append(
            (("flight", "max_altitude_m"),
             f"the top altitude layer is {top} m, above max_altitude_m {m.flight.max_altitude_m} "
             "(raise max_altitude_m or lower altitude_m / layer_spacing_m)")
        )
    short = reach_problem(radios(m), m.grid.spacing_m)
    if short is not None:
        problems.append((("comm", "range_m"), short))
    if m.safety.signing_key_file is not None:
        why = signing_key_problem(m.safety.signing_key_file)
        if why is not None:
            problems.append((("safety", "signing_key_file"), why))
    return problems


def _inside(area: Area, xy_m: Sequence[tuple[float, float]]) -> list[bool]:
    """Whether each point lies in the area: the rectangle, or the polygon itself (not its bounds)."""
    min_x, min_y, max_x, max_y = area.bounds_m
    flags = [min_x <= x <= max_x and min_y <= y <= max_y for x, y in xy_m]
    if area.polygon is None:
        return flags
    from ..core.geometry import points_in_polygon

    in_poly = points_in_polygon(list(xy_m), area.polygon)
    return [f and bool(p) for f, p in zip(flags, in_poly, strict=True)]


@dataclass(frozen=True)
class LocatedMission:
    """A mission that passed the schema and cross checks, with the line of every field, so that
    later checks (the map's, in world.py) report problems the same way."""

    mission: Mission
    file: str
    lines: LineMap

    def error(self, problems: Sequence[Problem]) -> MissionError:
        return mission_error(self.file, self.lines, problems)


def parse_located(text: str, file: str = "<mission>") -> LocatedMission:
    """Parse YAML text into a Mission with its line map, or raise MissionError listing every problem.

    Checks the schema and the rules across sections, not the map: `world.parse_world` does all."""
    loaded = load_yaml(text, file)
    data, lines = loaded.data, loaded.lines
    if not isinstance(data, dict):
        raise MissionError([MissionProblem(file, 1, "(top level)", "not a mapping (a YAML mapping of sections)")])
    uavs = data.get("uavs")
    if isinstance(uavs, list) and len(uavs) > MAX_UAVS:  # one line, not one per sysid out of range
        raise MissionError([MissionProblem(
            file, line_for(lines, ("uavs",)), "uavs",
            f"{len(uavs)} UAVs; one controller flies at most {MAX_UAVS} (a MAVLink sysid each, 1..{MAX_UAVS}; "
            f"{GROUND_SYSID} is its own): split the fleet into missions of at most {MAX_UAVS} UAVs, each flown "
            "by its own controller on its own ports")])
    try:
        mission = Mission.model_validate(data)
    except ValidationError as exc:
        problems = []
        for err in exc.errors():
            loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and p.startswith("function-")))
            allowed = allowed_for(Mission, dict(err), loc)
            problems.append(
                MissionProblem(file, line_for(lines, loc), dotted(loc), f"{clean_message(err['msg'])} ({allowed})")
            )
        raise MissionError(problems) from None
    cross = _cross_checks(mission)
    if cross:
        raise mission_error(file, lines, cross)
    return LocatedMission(mission, file, lines)


def parse_mission(text: str, file: str = "<mission>") -> Mission:
    """Parse YAML text into a Mission, or raise MissionError listing every problem.

    The map is not built here; `world.parse_world` also checks that it can be."""
    return parse_located(text, file).mission


def radios(m: Mission) -> Radios:
    c, f = m.comm, m.flight
    margin = c.link_margin_m if c.link_margin_m is not None else default_margin_m(f.arrive_tolerance_m)
    return Radios(c.range_m, c.link_model, c.base_antenna_m, f.altitude_m, f.layer_spacing_m, len(m.uavs), margin)


def read_mission_text(path: str | Path) -> str:
    """The file's text; MissionError (never a traceback) when it cannot be read as UTF-8."""
    p = Path(path)
    try:
        with p.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)  # never more: a huge file is refused, not read
    except OSError as exc:
        raise MissionError([MissionProblem(str(p), 1, "(file)",
                                           f"cannot read: {exc.strerror} (a readable YAML file)")]) from None
    if len(raw) > MAX_FILE_BYTES:
        raise MissionError([MissionProblem(str(p), 1, "(file)", f"the file is larger than {MAX_FILE_BYTES} bytes "
                                           f"(at most {MAX_FILE_BYTES} bytes)")])
    try:
        # newline="" semantics: keep \r as written, so that line numbers are YAML's own
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise MissionError([MissionProblem(str(p), 1, "(file)", "not UTF-8 text (a UTF-8 YAML file)")]) from None


def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission file; raise MissionError (never a traceback) on any problem.

    The map is not built here; `world.load_world` also checks that it can be."""
    return parse_mission(read_mission_text(path), str(Path(path)))
