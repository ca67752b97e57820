"""QGroundControl .plan files in and out: what is read from where, what QGC needs to open the
file, and that import -> export -> import gives the mission it started from."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import event, given, settings
from hypothesis import strategies as st

from swarmctl.cli import main
from swarmctl.core.geo import LocalFrame
from swarmctl.core.polygons import segment_polygon_distance_m
from swarmctl.exchange.planfile import export_plan, import_plan, json_pointer, mission_yaml
from swarmctl.mission import MissionError
from swarmctl.runlog import RunLog, read_log
from swarmctl.sim import simulate
from swarmctl.world import load_world, parse_world

REPO = Path(__file__).resolve().parents[2]
FIELD = REPO / "missions" / "genoa_field.plan"


def plan_of(frame: LocalFrame, area, *, holes=(), circles=(), rally=(), survey=None, home=True) -> dict:
    def ll(x, y):
        lat, lon, _ = frame.to_global(x, y, 0.0)
        return [lat, lon]
    polygons = ([{"inclusion": True, "polygon": [ll(*p) for p in area], "version": 1}] if area else []) + [
        {"inclusion": False, "polygon": [ll(*p) for p in h], "version": 1} for h in holes]
    items = [] if survey is None else [{"type": "ComplexItem", "complexItemType": "survey", "version": 5,
                                         "polygon": [ll(*p) for p in survey], "TransectStyleComplexItem": {}}]
    mission = {"version": 2, "firmwareType": 12, "vehicleType": 2, "cruiseSpeed": 15, "hoverSpeed": 5, "items": items}
    if home:
        mission["plannedHomePosition"] = [frame.lat_deg, frame.lon_deg, frame.alt_amsl_m]
    return {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl", "mission": mission,
            "geoFence": {"version": 2, "polygons": polygons,
                         "circles": [{"circle": {"center": ll(x, y), "radius": r}, "inclusion": inc, "version": 1}
                                     for x, y, r, inc in circles]},
            "rallyPoints": {"version": 2, "points": [ll(x, y) + [a] for x, y, a in rally]}}


def imported(plan: dict, **kw) -> dict:
    return yaml.safe_load(mission_yaml(import_plan(plan, file="t.plan", name="t", **kw), "t.plan"))


# --- import ----------------------------------------------------------------------------------


def test_the_bundled_plan_imports_with_its_area_holes_circle_and_rally_point(tmp_path, capsys):
    out = tmp_path / "field.yaml"
    assert main(["import-plan", str(FIELD), "--out", str(out), "--uavs", "4", "--spacing-m", "4"]) == 0
    w = load_world(out)
    m = w.mission
    plan = json.loads(FIELD.read_text())
    home = plan["mission"]["plannedHomePosition"]
    assert (m.origin.lat_deg, m.origin.lon_deg, m.origin.alt_amsl_m) == tuple(home)
    assert (m.base.x_m, m.base.y_m) == (0.0, 0.0) and len(m.uavs) == 4 and m.grid.spacing_m == 4
    frame = LocalFrame(*home)
    fence = plan["geoFence"]["polygons"]
    want = {tuple(round(c, 3) for c in frame.to_local(lat, lon, home[2])[:2]) for lat, lon in fence[0]["polygon"]}
    assert set(m.area.polygon) == want  # every vertex, within a millimetre
    assert len(m.obstacles.polygons) == 2
    # the circle's polygon covers the whole circle: no point of the circle is outside it
    circ = plan["geoFence"]["circles"][0]
    cx, cy, _ = frame.to_local(*circ["circle"]["center"], home[2])
    poly = w.graph.polygons[1]
    assert len(poly.vertices) == 32
    v = poly.array
    edge_gaps = segment_polygon_distance_m(v, np.roll(v, -1, axis=0), poly)
    assert np.all(edge_gaps == 0)
    centre = np.array([cx, cy])
    mids = (v + np.roll(v, -1, axis=0)) / 2
    assert np.hypot(*(mids - centre).T).min() >= circ["circle"]["radius"] - 1e-3
    (rp,) = m.safety.rally_points
    lat, lon, alt = plan["rallyPoints"]["points"][0]
    assert (rp.x_m, rp.y_m) == pytest.approx(frame.to_local(lat, lon, home[2])[:2], abs=1e-3)
    assert capsys.readouterr().out.startswith(f"{out}: genoa_field: area of 5 vertices, 2 obstacles, 1 rally points")


def test_a_survey_polygon_is_the_area_when_there_is_no_fence():
    frame = LocalFrame(-33.9, 151.2, 10.0)
    data = imported(plan_of(frame, None, survey=[(-5, -5), (20, -5), (20, 20), (-5, 20)]))
    assert data["area"]["polygon"] == [[-5.0, -5.0], [20.0, -5.0], [20.0, 20.0], [-5.0, 20.0]]


def test_an_inclusion_circle_is_an_area_inside_the_circle():
    frame = LocalFrame(10.0, 20.0, 0.0)
    data = imported(plan_of(frame, None, circles=[(0, 0, 30.0, True)]))
    r = np.hypot(*np.array(data["area"]["polygon"]).T)
    assert np.all(np.abs(r - 30.0) <= 1e-3)


def test_rally_points_of_version_3_and_the_home_one(tmp_path):
    frame = LocalFrame(47.0, 8.0, 400.0)
    plan = plan_of(frame, [(-10, -10), (10, -10), (10, 10), (-10, 10)], rally=[(0, 0, 0)])
    lat, lon, _ = frame.to_global(5, 5, 0)
    plan["rallyPoints"] = {"version": 3, "points": [{"coordinate": [lat, lon, 412.0], "frame": 0},
                                                    {"coordinate": [frame.lat_deg, frame.lon_deg, 0], "frame": 3}]}
    data = imported(plan)
    assert data["safety"]["rally_points"] == [{"x_m": 5.0, "y_m": 5.0, "alt_m": 12.0}]  # AMSL made relative


def _line_of(plan: dict, keys: list) -> int:
    """Oracle: the line where the value at `keys` starts in json.dumps(plan, indent=4) (as QGC
    writes), found by putting a marker in its place (an indented dump starts every value there)."""
    marked = json.loads(json.dumps(plan))
    node = marked
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = "@@here@@"
    return next(i for i, line in enumerate(json.dumps(marked, indent=4).splitlines(), 1) if "@@here@@" in line)


@pytest.mark.parametrize("change, message, keys", [
    (lambda p: p.update(fileType="Mission"), "t.plan: fileType: not a QGroundControl plan", ["fileType"]),
    (lambda p: p["mission"].pop("plannedHomePosition"), "t.plan: mission.plannedHomePosition: missing",
     ["mission"]),  # a missing field: the line of the object it belongs in
    (lambda p: p["geoFence"].update(polygons=[]), "t.plan: geoFence.polygons: no area", ["geoFence", "polygons"]),
    (lambda p: p["geoFence"]["polygons"].append(dict(p["geoFence"]["polygons"][0])),
     "t.plan: geoFence.polygons[1]: a second inclusion zone", ["geoFence", "polygons", 1]),
    (lambda p: p["geoFence"]["polygons"][0]["polygon"][2].__setitem__(0, "x"),
     "t.plan: geoFence.polygons[0].polygon[2][0]: 'x' is not a finite number",
     ["geoFence", "polygons", 0, "polygon", 2, 0]),
    (lambda p: p["geoFence"]["circles"].append({"circle": {"center": [1, 2], "radius": -3}}),
     "t.plan: geoFence.circles[0].circle.radius: -3.0 (a radius > 0 m)",
     ["geoFence", "circles", 0, "circle", "radius"]),
])
def test_bad_plans_are_one_line_naming_file_line_and_field_and_exit_2(change, message, keys, tmp_path, capsys):
    plan = plan_of(LocalFrame(44.0, 9.0, 0.0), [(-10, -10), (10, -10), (10, 10), (-10, 10)])
    change(plan)
    path = tmp_path / "t.plan"
    path.write_text(json.dumps(plan, indent=4))
    assert main(["import-plan", str(path), "--out", str(tmp_path / "m.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    line = _line_of(plan, keys)
    assert line > 1 and err.startswith(message.replace("t.plan:", f"{path}:{line}:")) and "\n" not in err, err


def test_json_pointers_escape_as_rfc_6901_says() -> None:
    assert json_pointer("geoFence.polygons[0].polygon[2][0]") == "/geoFence/polygons/0/polygon/2/0"
    assert json_pointer("a~b.c/d") == "/a~0b/c~1d"


def test_not_json_names_the_line(tmp_path, capsys):
    path = tmp_path / "t.plan"
    path.write_text('{\n "fileType": "Plan",\n oops\n}')
    assert main(["import-plan", str(path), "--out", str(tmp_path / "m.yaml")]) == 2
    assert capsys.readouterr().err.startswith(f"{path}: line 3: not JSON")


def test_a_home_outside_the_area_is_the_mission_check_with_its_line(tmp_path, capsys):
    plan = plan_of(LocalFrame(44.0, 9.0, 0.0), [(10, 10), (30, 10), (30, 30), (10, 30)])
    path = tmp_path / "t.plan"
    path.write_text(json.dumps(plan))
    out = tmp_path / "m.yaml"
    assert main(["import-plan", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    line = next(i for i, t in enumerate(out.read_text().splitlines(), 1) if t.startswith("base:"))
    assert err.startswith(f"{out}:{line}: base: base (0.0, 0.0) lies outside the area")


# --- export ----------------------------------------------------------------------------------


def test_export_writes_what_qgc_reads(tmp_path):
    out = tmp_path / "demo.plan"
    assert main(["export-plan", str(REPO / "missions" / "demo.yaml"), "--out", str(out)]) == 0
    plan = json.loads(out.read_text())
    assert (plan["fileType"], plan["version"], plan["groundStation"]) == ("Plan", 1, "QGroundControl")
    mission = plan["mission"]
    assert (mission["version"], mission["firmwareType"], mission["vehicleType"]) == (2, 12, 2)
    assert {"cruiseSpeed", "hoverSpeed", "items", "plannedHomePosition"} <= set(mission)
    assert plan["geoFence"]["version"] == 2 and plan["rallyPoints"]["version"] == 2
    w = load_world(REPO / "missions" / "demo.yaml")
    frame = w.frame
    fence = plan["geoFence"]["polygons"]
    assert [p["inclusion"] for p in fence] == [True, False] and all(p["version"] == 1 for p in fence)
    for poly, want in ((fence[0], [(0, 0), (30, 0), (30, 30), (0, 30)]), (fence[1], [(14, 14), (18, 14), (18, 18),
                                                                                     (14, 18)])):
        local = [frame.to_local(lat, lon, frame.alt_amsl_m)[:2] for lat, lon in poly["polygon"]]
        assert sorted((round(x, 6), round(y, 6)) for x, y in local) == sorted(want)
        ring = np.array(local)
        signed = np.sum(ring[:, 0] * np.roll(ring[:, 1], -1) - np.roll(ring[:, 0], -1) * ring[:, 1])
        assert signed < 0  # clockwise, as QGC's docs ask
    home = mission["plannedHomePosition"]
    assert frame.to_local(*home) == pytest.approx((2.5, 2.5, 0.0), abs=1e-6)
    assert plan["rallyPoints"]["points"] == [[home[0], home[1], 0.0]]


def test_export_with_a_uav_writes_its_rounds_as_waypoints(tmp_path):
    mission = REPO / "missions" / "demo.yaml"
    out = tmp_path / "demo.plan"
    assert main(["export-plan", str(mission), "--out", str(out), "--uav", "uav3", "--rounds", "4"]) == 0
    items = json.loads(out.read_text())["mission"]["items"]
    w = load_world(mission)
    with RunLog(tmp_path / "r.jsonl") as log:
        simulate(w, max_rounds=4, log=log)
    nodes = [r["assignment"]["uav3"] for r in read_log(tmp_path / "r.jsonl") if r["type"] == "round"]
    nodes = [n for i, n in enumerate(nodes) if i == 0 or nodes[i - 1] != n]
    assert [i["command"] for i in items] == [22] + [16] * len(nodes) + [20]
    assert [i["doJumpId"] for i in items] == list(range(1, len(items) + 1))
    layer = 10 + 2 * 2  # uav3 is third: altitude_m + 2 * layer_spacing_m
    for item, n in zip(items[1:-1], nodes, strict=True):
        assert item["frame"] == 3 and item["Altitude"] == layer and item["params"][6] == layer
        x, y, _ = w.frame.to_local(item["params"][4], item["params"][5], w.frame.alt_amsl_m)
        assert (x, y) == pytest.approx(tuple(w.graph.xy_m[n]), abs=1e-6)


def test_export_refuses_an_unknown_uav_and_an_auto_origin(tmp_path, capsys):
    out = tmp_path / "x.plan"
    assert main(["export-plan", str(REPO / "missions" / "demo.yaml"), "--out", str(out), "--uav", "nobody"]) == 2
    assert "--uav: unknown UAV 'nobody'" in capsys.readouterr().err
    assert main(["export-plan", str(REPO / "missions" / "px4_sitl.yaml"), "--out", str(out)]) == 2
    assert "origin: auto" in capsys.readouterr().err and not out.exists()


# --- the round trip --------------------------------------------------------------------------


def round_trip(data: dict) -> dict:
    w = parse_world(mission_yaml(data, "t.plan"), "t.yaml")
    plan = json.loads(json.dumps(export_plan(w)))  # as written to and read from the file
    return imported(plan, uavs=len(data["uavs"]), spacing_m=data["grid"]["spacing_m"])


def test_the_bundled_plan_round_trips_exactly():
    first = imported(json.loads(FIELD.read_text()))
    assert round_trip(first) == first


def _star(n_min: int, r_lo: float, r_hi: float):
    return st.lists(st.tuples(st.floats(0, 1), st.floats(r_lo, r_hi)), min_size=n_min, max_size=8).map(
        lambda vs: [(r * math.cos(2 * math.pi * (k + 0.8 * a) / len(vs)), r * math.sin(2 * math.pi * (k + 0.8 * a)
                                                                                      / len(vs)))
                    for k, (a, r) in enumerate(vs)])


@settings(max_examples=40, deadline=None)
@given(st.floats(-75, 75), st.floats(-179, 179), st.floats(-100, 3000), _star(3, 25, 60),
       st.lists(st.tuples(st.floats(-15, 15), st.floats(-15, 15), st.floats(0, 30)), max_size=3),
       st.floats(1.5, 3), st.booleans())
def test_import_export_import_is_stable(lat, lon, alt, area, rally, r_hole, with_circle):
    frame = LocalFrame(lat, lon, alt)
    hole = [(14 + r_hole * math.cos(a), 14 + r_hole * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 6)[:-1]]
    circles = [(-12.0, 10.0, r_hole, False)] if with_circle else []
    first = imported(plan_of(frame, area, holes=[hole], circles=circles, rally=rally))
    try:
        parse_world(mission_yaml(first, "t.plan"), "t.yaml")
    except MissionError:  # a random area may leave no map (a hole over the home's node): not this test's case
        event("no map")
        return
    event("a map")
    second = round_trip(first)
    assert second.keys() == first.keys()
    # equal, but for a coordinate at a half millimetre that rounds the other way after the WGS84 trip
    _close(first, second)


def _close(x, y):
    if isinstance(x, dict):
        assert x.keys() == y.keys()
        for k in x:
            _close(x[k], y[k])
    elif isinstance(x, list):
        assert len(x) == len(y)
        for u, v in zip(x, y, strict=True):
            _close(u, v)
    elif isinstance(x, float):
        assert abs(x - y) <= 1.0001e-3
    else:
        assert x == y
