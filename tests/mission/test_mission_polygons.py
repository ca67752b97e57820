"""Polygon obstacles and rally points in the mission file: validated at the boundary (one
line per problem, naming file, line and field, exit 2) and built into the map."""

from __future__ import annotations

import numpy as np

from swarmctl.cli import main
from swarmctl.core.polygons import points_in_polygons, segments_cross_polygons
from swarmctl.world import parse_world

MISSION = """\
name: poly
origin: {lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}
area: {polygon: [[0, 0], [40, 0], [40, 30], [20, 40], [0, 30]]}
grid: {spacing_m: 5}
base: {x_m: 2.5, y_m: 2.5}
obstacles:
  polygons:
    - vertices: [[12, 12], [22, 10], [24, 20], [15, 24]]
    - {vertices: [[5, 20], [9, 20], [7, 27]], top_m: 5}
safety:
  rally_points: [{x_m: 2, y_m: 3, alt_m: 0}]
uavs:
  - {id: uav1, sysid: 1, url: "udpin://0.0.0.0:14540"}
  - {id: uav2, sysid: 2, url: "udpin://0.0.0.0:14541"}
  - {id: uav3, sysid: 3, url: "udpin://0.0.0.0:14542"}
"""


def test_polygon_obstacles_shape_the_map():
    w = parse_world(MISSION, "m.yaml")
    g = w.graph
    assert len(g.polygons) == 2 and g.polygons[1].top_m == 5.0
    assert not points_in_polygons(g.xy_m, g.polygons).any()
    assert not segments_cross_polygons(g.xy_m[g.tails], g.xy_m[g.indices], g.polygons).any()
    assert w.mission.safety.rally_points[0].x_m == 2.0
    assert np.all(g.c_comm > 0)


def _validate(tmp_path, text, capsys):
    path = tmp_path / "m.yaml"
    path.write_text(text)
    code = main(["validate", str(path)])
    return code, path, capsys.readouterr()


def test_a_crossing_polygon_is_one_line_with_file_line_and_field(tmp_path, capsys):
    text = MISSION.replace("[[12, 12], [22, 10], [24, 20], [15, 24]]", "[[12, 12], [24, 20], [22, 10], [15, 24]]")
    code, path, out = _validate(tmp_path, text, capsys)
    assert code == 2
    assert out.err.splitlines() == [
        f"{path}:8: obstacles.polygons[0]: edges 1 and 3 cross or touch: give a simple polygon, whose edges meet "
        "only at shared vertices (edge k runs from vertex k to k+1) (see docs/mission-reference.md)"]


def test_polygon_fields_are_checked_like_every_other(tmp_path, capsys):
    text = MISSION.replace("top_m: 5}", "top_m: -5, height: 3}")
    text = text.replace("[[5, 20], [9, 20], [7, 27]]", "[[5, 20], [9, 20]]")
    text = text.replace("alt_m: 0}", "alt_m: x}")
    code, path, out = _validate(tmp_path, text, capsys)
    assert code == 2
    lines = out.err.splitlines()
    assert f"{path}:9: obstacles.polygons[1].vertices: Tuple should have at least 3 items after validation, not 2 " \
        "(at least 3 items)" in lines
    assert any(line.startswith(f"{path}:9: obstacles.polygons[1].top_m: Input should be greater than 0")
               for line in lines)
    assert f"{path}:9: obstacles.polygons[1].height: Extra inputs are not permitted (allowed keys: vertices, top_m)" \
        in lines
    assert any(line.startswith(f"{path}:11: safety.rally_points[0].alt_m: Input should be a valid number")
               for line in lines)


def test_an_area_polygon_that_crosses_itself_is_refused(tmp_path, capsys):
    text = MISSION.replace("[[0, 0], [40, 0], [40, 30], [20, 40], [0, 30]]", "[[0, 0], [40, 30], [40, 0], [0, 30]]")
    code, path, out = _validate(tmp_path, text, capsys)
    assert code == 2
    assert out.err.startswith(f"{path}:3: area: edges 1 and 3 cross or touch")
