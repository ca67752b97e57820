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

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .problems import LineMap, Loc, MissionError, MissionProblem, Problem, dotted, line_for, line_map, mission_error

__all__ = [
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
]

PositiveFloat = Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(strict=True, ge=0, allow_inf_nan=False)]
FiniteFloat = Annotated[float, Field(strict=True, allow_inf_nan=False)]
# Strict: YAML `true` or a quoted "5" is a typing mistake, not a number (ints still pass as floats).
Seed = Annotated[int, Field(strict=True, ge=0)]  # numpy's generators take no negative seeds
StrictBool = Annotated[bool, Field(strict=True)]


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class Origin(_Model):
    lat_deg: Annotated[float, Field(strict=True, ge=-90, le=90, allow_inf_nan=False)]
    lon_deg: Annotated[float, Field(strict=True, ge=-180, le=180, allow_inf_nan=False)]
    alt_amsl_m: FiniteFloat = 0.0


class Area(_Model):
    width_m: PositiveFloat | None = None
    height_m: PositiveFloat | None = None
    polygon: tuple[tuple[FiniteFloat, FiniteFloat], ...] | None = None

    @model_validator(mode="after")
    def _one_shape(self) -> Area:
        rect = self.width_m is not None or self.height_m is not None
        if rect and self.polygon is not None:
            raise ValueError("give either width_m/height_m or polygon, not both")
        if self.polygon is None and (self.width_m is None or self.height_m is None):
            raise ValueError("needs width_m and height_m (or a polygon)")
        if self.polygon is not None and len(self.polygon) < 3:
            raise ValueError("a polygon needs at least 3 [x_m, y_m] vertices")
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
    spacing_m: PositiveFloat = 5.0


class Point(_Model):
    x_m: FiniteFloat
    y_m: FiniteFloat


class BoxSpec(_Model):
    x_m: FiniteFloat
    y_m: FiniteFloat
    width_m: PositiveFloat
    height_m: PositiveFloat


class RandomObstacles(_Model):
    count: Annotated[int, Field(strict=True, ge=0, le=10_000)] = 0
    min_size_m: PositiveFloat = 5.0
    max_size_m: PositiveFloat = 15.0
    seed: Seed = 0

    @model_validator(mode="after")
    def _sizes(self) -> RandomObstacles:
        if self.min_size_m > self.max_size_m:
            raise ValueError("min_size_m must not exceed max_size_m")
        return self


class Obstacles(_Model):
    boxes: tuple[BoxSpec, ...] = ()
    random: RandomObstacles | None = None


class Target(_Model):
    x_m: FiniteFloat
    y_m: FiniteFloat
    task_s: NonNegFloat = 30.0


class Comm(_Model):
    range_m: PositiveFloat = 12.0
    max_cost: PositiveFloat = 10.0
    obstacle_penalty: NonNegFloat = 2.0
    penalty_radius_m: NonNegFloat = 3.0
    # what "obstacles within penalty_radius_m of the link" is measured from
    penalty_reference: Literal["segment", "midpoint"] = "segment"


class Coverage(_Model):
    beta: NonNegFloat = 1.0
    min_visits: Annotated[int, Field(strict=True, ge=1, le=1_000_000)] = 1
    normalise: StrictBool = False
    window_rounds: Annotated[int, Field(strict=True, ge=1)] | None = None


class Planner(_Model):
    policy: Literal["default", "chapter"] = "default"
    solver: Literal["dual-ascent", "exact"] = "dual-ascent"
    seed: Seed = 0
    max_rounds: Annotated[int, Field(strict=True, ge=1)] = 5000
    # The offline simulator has no clock: a target's task_s becomes ceil(task_s / sim_round_s) rounds.
    sim_round_s: PositiveFloat = 10.0


_URL_RE = re.compile(r"^(udpin|udp|udpout|tcpin|tcpout|tcp|serial)://.+$")


class Uav(_Model):
    id: Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")]
    sysid: Annotated[int, Field(strict=True, ge=1, le=254)]
    url: Annotated[str, Field(pattern=_URL_RE.pattern)]


class Flight(_Model):
    altitude_m: PositiveFloat = 10.0
    layer_spacing_m: NonNegFloat = 2.0
    speed_m_s: PositiveFloat = 5.0
    arrive_tolerance_m: PositiveFloat = 1.0
    round_timeout_s: PositiveFloat = 30.0
    geofence_margin_m: NonNegFloat = 10.0
    max_altitude_m: PositiveFloat = 120.0
    connect_timeout_s: PositiveFloat = 20.0
    quorum: Annotated[int, Field(strict=True, ge=1)] | None = None  # default: every mission UAV
    battery_leave_percent: Annotated[float, Field(strict=True, ge=0, le=100)] = 25.0
    battery_rejoin_percent: Annotated[float, Field(strict=True, ge=0, le=100)] = 80.0
    end_action: Literal["rtl", "land"] = "rtl"
    # when the log or checkpoint cannot be written: fly on without it, or bring everyone home
    on_record_loss: Literal["continue", "return"] = "continue"
    # mission seconds to wait for UAVs to come back when too few are left to reach every target
    unreachable_wait_s: NonNegFloat = 600.0


class Event(_Model):
    round: Annotated[int, Field(strict=True, ge=0)]
    uav: str
    kind: Literal["busy", "free", "missing", "rejoin", "leave"]
    rounds: Annotated[int, Field(strict=True, ge=1)] | None = None  # busy only: how long; absent = until "free"


class Fault(_Model):
    uav: str
    at_s: NonNegFloat
    kind: Literal["link_loss", "crash", "freeze", "battery", "refuse_commands", "gps_loss"]
    duration_s: NonNegFloat | None = None
    percent: Annotated[float, Field(strict=True, ge=0, le=100)] | None = None
    direction: Literal["both", "uplink", "downlink"] = "both"
    mode: Literal["nack", "no_ack"] = "nack"

    @model_validator(mode="after")
    def _percent(self) -> Fault:
        if self.kind == "battery" and self.percent is None:
            raise ValueError("a battery fault needs percent (0-100)")
        return self


class Sitl(_Model):
    speed_factor: PositiveFloat = 1.0
    faults: tuple[Fault, ...] = ()
    gps_noise_m: NonNegFloat = 0.0


class Mission(_Model):
    name: Annotated[str, Field(min_length=1)]
    origin: Origin
    area: Area
    grid: Grid = Grid()
    base: Point
    obstacles: Obstacles = Obstacles()
    targets: tuple[Target, ...] = ()
    comm: Comm = Comm()
    coverage: Coverage = Coverage()
    planner: Planner = Planner()
    uavs: Annotated[tuple[Uav, ...], Field(min_length=1)]
    flight: Flight = Flight()
    events: tuple[Event, ...] = ()
    sitl: Sitl = Sitl()

    def uav(self, uav_id: str) -> Uav:
        for u in self.uavs:
            if u.id == uav_id:
                return u
        raise KeyError(uav_id)

    @property
    def uav_ids(self) -> tuple[str, ...]:
        return tuple(u.id for u in self.uavs)


def _allowed(error: dict[str, Any], model_fields: list[str] | None) -> str:
    kind: str = error["type"]
    ctx = error.get("ctx") or {}
    if kind == "missing":
        return "required"
    if kind == "extra_forbidden":
        return f"allowed keys: {', '.join(model_fields)}" if model_fields else "remove it"
    if kind in ("float_parsing", "float_type", "finite_number"):
        return "a finite number"
    if kind in ("int_parsing", "int_type", "int_from_float"):
        return "a whole number"
    if kind in ("string_type",):
        return "a string"
    if kind in ("bool_parsing", "bool_type"):
        return "true or false"
    if kind == "greater_than":
        return f"> {ctx.get('gt')}"
    if kind == "greater_than_equal":
        return f">= {ctx.get('ge')}"
    if kind == "less_than_equal":
        return f"<= {ctx.get('le')}"
    if kind == "literal_error":
        return f"one of {ctx.get('expected')}"
    if kind == "string_pattern_mismatch":
        return f"must match {ctx.get('pattern')}"
    if kind in ("too_short", "string_too_short"):
        return "must not be empty"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return "a mapping of keys"
    if kind in ("tuple_type", "list_type"):
        return "a list"
    if kind == "value_error":
        return "see the mission file reference in README"
    return kind


def _fields_at(loc: tuple[Any, ...]) -> list[str] | None:
    """The keys a model accepts at `loc`'s parent (for extra_forbidden hints)."""
    model: Any = Mission
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        field = model.model_fields.get(part)
        if field is None:
            return None
        model = _model_of(field.annotation)
        if model is None:
            return None
    return list(model.model_fields)


def _model_of(annotation: Any) -> Any:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()) or ():
        found = _model_of(arg)
        if found is not None:
            return found
    return None


def _clean_message(msg: str) -> str:
    return msg.removeprefix("Value error, ")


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
    ports: dict[str, str] = {}
    for i, u in enumerate(m.uavs):
        port = u.url.rsplit(":", 1)[-1]
        if u.url.startswith("udpin://") or u.url.startswith("udp://"):
            if port in ports:
                problems.append(
                    (("uavs", i, "url"),
                     f"port {port} is already used by {ports[port]!r} "
                     "(a second bind of a UDP port steals the traffic; one port per UAV)")
                )
            ports.setdefault(port, u.id)
    min_x, min_y, max_x, max_y = m.area.bounds_m
    if not _inside(m.area, m.base.x_m, m.base.y_m):
        where = ("inside the polygon" if m.area.polygon is not None
                 else f"x_m in [{min_x}, {max_x}], y_m in [{min_y}, {max_y}]")
        problems.append((("base",), f"base ({m.base.x_m}, {m.base.y_m}) lies outside the area ({where})"))
    for i, t in enumerate(m.targets):
        if not _inside(m.area, t.x_m, t.y_m):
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
    return problems


def _inside(area: Area, x_m: float, y_m: float) -> bool:
    """Whether (x_m, y_m) lies in the area: the rectangle, or the polygon itself (not its bounds)."""
    min_x, min_y, max_x, max_y = area.bounds_m
    if not (min_x <= x_m <= max_x and min_y <= y_m <= max_y):
        return False
    if area.polygon is None:
        return True
    from .core.geometry import points_in_polygon

    return bool(points_in_polygon([[x_m, y_m]], area.polygon)[0])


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
    try:
        root = yaml.compose(text)
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        line = mark.line + 1 if mark is not None else 1
        problem = getattr(exc, "problem", None) or str(exc)
        raise MissionError([MissionProblem(file, line, "(yaml)", f"{problem} (valid YAML)")]) from None
    if root is None:
        raise MissionError([MissionProblem(file, 1, "(top level)", "the file is empty (a YAML mapping of sections)")])
    if not isinstance(data, dict):
        raise MissionError([MissionProblem(file, 1, "(top level)", "not a mapping (a YAML mapping of sections)")])
    lines: dict[Loc, int] = {}
    duplicates: list[tuple[Loc, int]] = []
    line_map(root, (), lines, duplicates)
    if duplicates:
        raise MissionError([MissionProblem(file, line, dotted(loc), "duplicate key (each key once)")
                            for loc, line in duplicates])
    try:
        mission = Mission.model_validate(data)
    except ValidationError as exc:
        problems = []
        for err in exc.errors():
            loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and p.startswith("function-")))
            allowed = _allowed(dict(err), _fields_at(loc) if err["type"] == "extra_forbidden" else None)
            problems.append(
                MissionProblem(file, line_for(lines, loc), dotted(loc), f"{_clean_message(err['msg'])} ({allowed})")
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


def read_mission_text(path: str | Path) -> str:
    """The file's text; MissionError (never a traceback) when it cannot be read as UTF-8."""
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except OSError as exc:
        raise MissionError([MissionProblem(str(p), 1, "(file)",
                                           f"cannot read: {exc.strerror} (a readable YAML file)")]) from None
    except UnicodeDecodeError:
        raise MissionError([MissionProblem(str(p), 1, "(file)", "not UTF-8 text (a UTF-8 YAML file)")]) from None


def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission file; raise MissionError (never a traceback) on any problem.

    The map is not built here; `world.load_world` also checks that it can be."""
    return parse_mission(read_mission_text(path), str(Path(path)))
