"""QGroundControl `.plan` files in and out (QGC's Plan File Format, JSON).

In: the area is the geofence's inclusion polygon (or inclusion circle), else a survey complex
item's polygon; exclusion polygons and circles become polygon obstacles; the planned home
position is the base station and the mission origin; rally points are kept under
`safety.rally_points` (a rally point at the home is the base itself and is not kept).
Out: the area as an inclusion polygon, every box and polygon obstacle as an exclusion polygon,
the base as the planned home and a rally point, and optionally one UAV's first rounds as a
mission (take-off, one waypoint per round at its layer, return), so the plan opens in QGC.

What QGC writes and reads (its docs and sources): file `version` 1, `fileType` "Plan"; mission
`version` 2 with `firmwareType` (MAV_AUTOPILOT, 12 = PX4), `vehicleType` (MAV_TYPE, 2 =
quadrotor), `cruiseSpeed`, `hoverSpeed`, `items` and `plannedHomePosition` [lat, lon, AMSL];
`geoFence` version 2 with `polygons` [{inclusion, polygon: [[lat, lon], ...], version 1}] wound
clockwise and `circles` [{circle: {center, radius}, inclusion, version 1}]; `rallyPoints`
version 2 with points [lat, lon, alt above home] (version 3 objects are read too).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import json_source_map
import yaml

from ..core.geo import LocalFrame
from ..errors import ExitCode, SwarmctlError
from ..world import World

__all__ = ["PlanError", "import_plan", "mission_yaml", "export_plan", "read_plan", "circle_polygon", "with_line",
           "json_pointer"]

MAX_PLAN_BYTES = 16 * 1024 * 1024  # a survey of thousands of items is a few MB
MAV_AUTOPILOT_PX4 = 12
MAV_TYPE_QUADROTOR = 2
MAV_FRAME_GLOBAL = 0
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_TAKEOFF = 22
CIRCLE_SIDES = 32  # a circle becomes a polygon of this many sides
XY = tuple[float, float]


class PlanError(SwarmctlError, ValueError):
    """A .plan file we cannot use: `str()` is one line `FILE: field.path: what is wrong (fix)`;
    `path`: the field's path in the JSON (None for the file as a whole), see `with_line`."""

    exit_code = ExitCode.INPUT
    prefixed = False  # its line names its file

    def __init__(self, message: str, path: str | None = None):
        super().__init__(message)
        self.path = path


def json_pointer(path: str) -> str:
    """`geoFence.polygons[0].polygon` -> `/geoFence/polygons/0/polygon` (RFC 6901)."""
    parts = path.replace("[", ".").replace("]", "").split(".")
    return "".join("/" + p.replace("~", "~0").replace("/", "~1") for p in parts if p)


def with_line(error: PlanError, text: str) -> str:
    """The error's line with the line of its field in `text` (the plan's JSON) after the file:
    the map of the JSON's positions is made only here, when a file is refused."""
    message = str(error)
    if error.path is None:
        return message
    try:
        entries = json_source_map.calculate(text)
    except Exception:  # a map of a file json itself read: should not fail, and must not hide the error
        return message
    pointer = json_pointer(error.path)
    while pointer and pointer not in entries:  # a missing field: the line of the object it belongs in
        pointer = pointer.rsplit("/", 1)[0]
    entry = entries.get(pointer)
    if entry is None:
        return message
    file, _, rest = message.partition(": ")
    return f"{file}:{entry.value_start.line + 1}: {rest}"


def _mm(v: float) -> float:
    """Millimetres are below any GPS's accuracy, and keep the mission file readable."""
    r = round(v, 3)
    return r + 0.0 if r != 0 else 0.0  # never -0.0 in the file


def circle_polygon(cx_m: float, cy_m: float, radius_m: float, *, outside: bool) -> list[XY]:
    """A regular polygon for a circle, counter-clockwise from east: circumscribed when `outside`
    (an exclusion zone: the polygon covers the whole circle), else inscribed (an inclusion
    area: the polygon lies inside the circle)."""
    r = radius_m / math.cos(math.pi / CIRCLE_SIDES) if outside else radius_m
    return [(_mm(cx_m + r * math.cos(2 * math.pi * k / CIRCLE_SIDES)),
             _mm(cy_m + r * math.sin(2 * math.pi * k / CIRCLE_SIDES))) for k in range(CIRCLE_SIDES)]


def _winding(pts: Sequence[XY]) -> float:
    """Twice the signed area: > 0 counter-clockwise (seen from above, north up)."""
    return sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(pts, [*pts[1:], pts[0]], strict=True))


def _counter_clockwise(pts: Sequence[XY]) -> list[XY]:
    """Mission polygons are written counter-clockwise (mathematics' winding), so a plan wound
    either way imports to the same file and import -> export -> import changes nothing."""
    return list(pts) if _winding(pts) >= 0 else list(reversed(pts))


def _clockwise(pts: Sequence[XY]) -> list[XY]:
    """QGC wants fence polygons wound clockwise."""
    return list(pts) if _winding(pts) < 0 else list(reversed(pts))


class _Reader:
    """Typed access to the JSON with the path of every value, for one-line errors."""

    def __init__(self, file: str):
        self.file = file

    def fail(self, path: str, what: str) -> PlanError:
        return PlanError(f"{self.file}: {path}: {what}", path)

    def number(self, value: Any, path: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.fail(path, f"{value!r} is not a finite number (a number)")
        return float(value)

    def latlon(self, value: Any, path: str) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) < 2:
            raise self.fail(path, "not a [latitude, longitude] pair (a list of two numbers)")
        lat, lon = self.number(value[0], f"{path}[0]"), self.number(value[1], f"{path}[1]")
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise self.fail(path, f"({lat}, {lon}) is not a position (latitude -90..90, longitude -180..180)")
        return lat, lon

    def items(self, value: Any, path: str) -> list[Any]:
        if value is None:
            return []
        if not isinstance(value, list):
            raise self.fail(path, "not a list (a JSON array)")
        return value

    def obj(self, value: Any, path: str) -> dict[str, Any]:
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise self.fail(path, "not an object (a JSON object)")
        return value


def read_plan(path: str | Path) -> dict[str, Any]:
    """The plan's JSON object; PlanError when it is not a readable Plan file."""
    p = Path(path)
    try:
        with p.open("rb") as f:
            raw = f.read(MAX_PLAN_BYTES + 1)
    except OSError as exc:
        raise PlanError(f"{p}: (file): cannot read: {exc.strerror} (a readable .plan file)") from None
    if len(raw) > MAX_PLAN_BYTES:
        raise PlanError(f"{p}: (file): larger than {MAX_PLAN_BYTES} bytes (at most {MAX_PLAN_BYTES} bytes)")
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        where = f"line {exc.lineno}" if isinstance(exc, json.JSONDecodeError) else "(file)"
        raise PlanError(f"{p}: {where}: not JSON: {exc} (a .plan file as QGroundControl saves it)") from None
    if not isinstance(data, dict) or data.get("fileType") != "Plan":
        raise PlanError(f"{p}: fileType: not a QGroundControl plan (\"fileType\": \"Plan\")", "fileType")
    return data


def import_plan(data: dict[str, Any], *, file: str, name: str, uavs: int = 5,
                spacing_m: float = 5.0) -> dict[str, Any]:
    """The mission (as the YAML's data) that a plan describes; PlanError when it has no home or
    no area. The result still goes through the mission checks (`mission_yaml` + `parse_world`)."""
    r = _Reader(file)
    mission = r.obj(data.get("mission"), "mission")
    home = mission.get("plannedHomePosition")
    if not isinstance(home, list) or len(home) < 3:
        raise r.fail("mission.plannedHomePosition", "missing (set the planned home in QGC's Plan view: it is the "
                     "base station and the mission origin)")
    lat0, lon0 = r.latlon(home, "mission.plannedHomePosition")
    alt0 = r.number(home[2], "mission.plannedHomePosition[2]")
    frame = LocalFrame(lat0, lon0, alt0)

    def local(latlon: tuple[float, float]) -> XY:
        x, y, _ = frame.to_local(latlon[0], latlon[1], alt0)
        return _mm(x), _mm(y)

    fence = r.obj(data.get("geoFence"), "geoFence")
    areas: list[tuple[str, list[XY]]] = []
    obstacles: list[list[XY]] = []
    for i, poly in enumerate(r.items(fence.get("polygons"), "geoFence.polygons")):
        where = f"geoFence.polygons[{i}]"
        poly = r.obj(poly, where)
        pts = [local(r.latlon(v, f"{where}.polygon[{k}]"))
               for k, v in enumerate(r.items(poly.get("polygon"), f"{where}.polygon"))]
        if len(pts) < 3:
            raise r.fail(f"{where}.polygon", f"{len(pts)} vertices (a polygon has at least 3)")
        (areas.append((where, pts)) if poly.get("inclusion", True) is not False else obstacles.append(pts))
    for i, circ in enumerate(r.items(fence.get("circles"), "geoFence.circles")):
        where = f"geoFence.circles[{i}]"
        c = r.obj(r.obj(circ, where).get("circle"), f"{where}.circle")
        cx, cy = local(r.latlon(c.get("center"), f"{where}.circle.center"))
        radius_m = r.number(c.get("radius"), f"{where}.circle.radius")
        if radius_m <= 0:
            raise r.fail(f"{where}.circle.radius", f"{radius_m} (a radius > 0 m)")
        inclusion = circ.get("inclusion", True) is not False
        pts = circle_polygon(cx, cy, radius_m, outside=not inclusion)
        (areas.append((where, pts)) if inclusion else obstacles.append(pts))
    if not areas:
        for i, item in enumerate(r.items(mission.get("items"), "mission.items")):
            if isinstance(item, dict) and item.get("type") == "ComplexItem" and \
                    str(item.get("complexItemType", "")).lower() == "survey":
                where = f"mission.items[{i}].polygon"
                areas.append((where, [local(r.latlon(v, f"{where}[{k}]"))
                                      for k, v in enumerate(r.items(item.get("polygon"), where))]))
                break
    if not areas:
        raise r.fail("geoFence.polygons", "no area: draw an inclusion polygon (or circle) in QGC's GeoFence "
                     "editor, or a survey over the area")
    if len(areas) > 1:
        raise r.fail(areas[1][0], f"a second inclusion zone (the first is {areas[0][0]}; one area per mission)")
    rally: list[dict[str, float]] = []
    rp = r.obj(data.get("rallyPoints"), "rallyPoints")
    for i, point in enumerate(r.items(rp.get("points"), "rallyPoints.points")):
        where = f"rallyPoints.points[{i}]"
        coord: Any
        if isinstance(point, list):  # version 2: [lat, lon, alt above home]
            coord, rel = point, True
        else:  # version 3: {coordinate, frame}
            obj = r.obj(point, where)
            coord, rel = obj.get("coordinate"), obj.get("frame", MAV_FRAME_GLOBAL_RELATIVE_ALT) != MAV_FRAME_GLOBAL
        lat, lon = r.latlon(coord, where)
        alt = r.number(coord[2], f"{where}[2]") if isinstance(coord, list) and len(coord) > 2 else 0.0
        x, y = local((lat, lon))
        if math.hypot(x, y) < 0.01:
            continue  # the base itself: export-plan writes it back
        rally.append({"x_m": x, "y_m": y, "alt_m": _mm(alt if rel else alt - alt0)})
    if uavs < 1 or uavs > 250:
        raise PlanError(f"{file}: --uavs: {uavs} (1 to 250)")
    return {
        "name": name,
        "origin": {"lat_deg": lat0, "lon_deg": lon0, "alt_amsl_m": _mm(alt0)},
        "area": {"polygon": [list(p) for p in _counter_clockwise(areas[0][1])]},
        "grid": {"spacing_m": spacing_m},
        "base": {"x_m": 0.0, "y_m": 0.0},
        "obstacles": {"polygons": [{"vertices": [list(p) for p in _counter_clockwise(pts)]} for pts in obstacles]},
        "uavs": [{"id": f"uav{i + 1}", "sysid": i + 1, "url": f"udpin://0.0.0.0:{14540 + i}"} for i in range(uavs)],
        "safety": {"rally_points": rally},
    }


def mission_yaml(data: dict[str, Any], source: str) -> str:
    """The mission file's text: a comment naming its source, then one section per line group."""
    head = (f"# Made by `swarmctl import-plan` from {source}. The origin and the base station are the\n"
            "# plan's planned home; x_m east and y_m north of it, in metres.\n")
    # PyYAML writes short lists inline (flow style), so each vertex stays one [x, y] pair
    return head + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)




def _fence_polygon(frame: LocalFrame, pts: Sequence[XY], inclusion: bool) -> dict[str, Any]:
    ring = [list(frame.to_global(x, y, 0.0)[:2]) for x, y in _clockwise(pts)]
    return {"inclusion": inclusion, "polygon": ring, "version": 1}


def _item(seq: int, command: int, lat: float, lon: float, alt_m: float,
          params: Sequence[float | None]) -> dict[str, Any]:
    return {"AMSLAltAboveTerrain": None, "Altitude": alt_m, "AltitudeMode": 1, "autoContinue": True,
            "command": command, "doJumpId": seq, "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
            "params": [*params, lat, lon, alt_m], "type": "SimpleItem"}


def mission_items(world: World, nodes: Sequence[int], layer_alt_m: float) -> list[dict[str, Any]]:
    """Take off at the base, a waypoint at each node (its layer, relative to home), return."""
    frame, xy = world.frame, world.graph.xy_m
    m = world.mission
    lat, lon, _ = frame.to_global(m.base.x_m, m.base.y_m, 0.0)
    items = [_item(1, MAV_CMD_NAV_TAKEOFF, lat, lon, layer_alt_m, [0, 0, 0, None])]
    for n in nodes:
        lat, lon, _ = frame.to_global(float(xy[n, 0]), float(xy[n, 1]), 0.0)
        items.append(_item(len(items) + 1, MAV_CMD_NAV_WAYPOINT, lat, lon, layer_alt_m, [0, 0, 0, None]))
    rtl = _item(len(items) + 1, MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, [0, 0, 0, 0])
    rtl["params"] = [0, 0, 0, 0, 0, 0, 0]
    items.append(rtl)
    return items


def export_plan(world: World, *, items: Sequence[dict[str, Any]] = ()) -> dict[str, Any]:
    """The plan QGC opens: the mission's area, obstacles, base and rally points (and `items`)."""
    m = world.mission
    frame = world.frame
    x0, y0, x1, y1 = m.area.bounds_m
    area = list(m.area.polygon) if m.area.polygon is not None else [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    polygons = [_fence_polygon(frame, area, True)]
    for b in world.graph.boxes:
        polygons.append(_fence_polygon(frame, [(b.x_m, b.y_m), (b.x_max_m, b.y_m), (b.x_max_m, b.y_max_m),
                                               (b.x_m, b.y_max_m)], False))
    for p in world.graph.polygons:
        polygons.append(_fence_polygon(frame, p.vertices, False))
    home = list(frame.to_global(m.base.x_m, m.base.y_m, 0.0))
    rally = [[home[0], home[1], 0.0]]
    for rp in m.safety.rally_points:
        if math.hypot(rp.x_m - m.base.x_m, rp.y_m - m.base.y_m) >= 0.01:
            lat, lon, _ = frame.to_global(rp.x_m, rp.y_m, 0.0)
            rally.append([lat, lon, rp.alt_m])
    speed = m.flight.speed_m_s
    return {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": polygons, "version": 2},
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": speed, "firmwareType": MAV_AUTOPILOT_PX4, "globalPlanAltitudeMode": 1,
            "hoverSpeed": speed, "items": list(items), "plannedHomePosition": home,
            "vehicleType": MAV_TYPE_QUADROTOR, "version": 2,
        },
        "rallyPoints": {"points": rally, "version": 2},
        "version": 1,
    }
