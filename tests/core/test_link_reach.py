"""comm.link_model 3d (the default): every link the planner may use holds between the radios' real
heights, with the margin for arrival and tracking to spare; horizontal is the chapter's plane."""

from __future__ import annotations

import itertools
import math

import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.cli import main
from swarmctl.core.link_reach import planning_range_m, vertical_gap_m
from swarmctl.mission import Mission, MissionError, parse_mission, radios
from swarmctl.world import build_world


def mission(n_uavs: int = 3, **comm_flight: float | str) -> Mission:
    comm = {"range_m": 12.0, "max_cost": 10, "obstacle_penalty": 2, "penalty_radius_m": 3}
    flight = {"altitude_m": 10.0, "layer_spacing_m": 2.0}
    for k, v in comm_flight.items():
        (flight if k in ("altitude_m", "layer_spacing_m", "arrive_tolerance_m") else comm)[k] = v
    data = {
        "name": "reach", "origin": {"lat_deg": 44.4, "lon_deg": 8.9, "alt_amsl_m": 50.0},
        "area": {"width_m": 40, "height_m": 40}, "grid": {"spacing_m": 4},
        "base": {"x_m": 2, "y_m": 2}, "comm": comm, "flight": {**flight, "max_altitude_m": 1000},
        "uavs": [{"id": f"u{i}", "sysid": i + 1, "url": f"udpin://0.0.0.0:{15000 + i}"} for i in range(n_uavs)],
    }
    return parse_mission(yaml.safe_dump(data), "<test>")


def heights_m(m: Mission) -> list[float]:
    f = m.flight
    return [m.comm.base_antenna_m] + [f.altitude_m + i * f.layer_spacing_m for i in range(len(m.uavs))]


def test_horizontal_is_the_chapter_plane() -> None:
    m = mission(range_m=12.0, link_model="horizontal")
    assert planning_range_m(radios(m)) == 12.0


def test_3d_is_the_default_with_a_margin_for_arrival_and_tracking() -> None:
    m = mission(range_m=24.0, base_antenna_m=2.0)  # nothing names a link model
    assert m.comm.link_model == "3d" and radios(m).margin_m == 2 * (1.0 + 0.5 + 0.5)
    assert radios(mission(range_m=24.0, base_antenna_m=2.0, arrive_tolerance_m=2.0)).margin_m == 6.0
    assert radios(mission(range_m=24.0, base_antenna_m=2.0, link_margin_m=0.5)).margin_m == 0.5


def test_3d_reach_is_pythagoras_over_the_largest_height_gap() -> None:
    # layers 10, 12, 14 m; antenna 2 m: the gap is 12 m; 24 m less 4 m of margin is 20 m
    m = mission(range_m=24.0, link_model="3d", base_antenna_m=2.0)
    assert vertical_gap_m(radios(m)) == 12.0
    assert math.isclose(planning_range_m(radios(m)), 16.0)
    # an antenna above the layers: the gap is to the bottom layer
    high = mission(range_m=24.0, link_model="3d", base_antenna_m=18.0)
    assert vertical_gap_m(radios(high)) == 8.0 and math.isclose(planning_range_m(radios(high)), math.sqrt(400 - 64))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(reach_m=st.floats(4.0, 50.0), antenna_m=st.floats(0.0, 30.0), n_uavs=st.integers(1, 8))
def test_range_for_reach_gives_that_reach(reach_m: float, antenna_m: float, n_uavs: int) -> None:
    from dataclasses import replace

    from swarmctl.core.link_reach import range_for_reach_m

    r = radios(mission(n_uavs, range_m=100.0, base_antenna_m=antenna_m))
    assert math.isclose(planning_range_m(replace(r, range_m=range_for_reach_m(r, reach_m))), reach_m)


def test_the_bundled_missions_plan_the_chapters_map_in_the_air() -> None:
    # a 19 m radio on a 9 m mast under layers 10-18 m: (19 - 4)^2 - 9^2 = 12^2, the chapter's reach
    for name in ("demo", "paper_70x70", "patrol_70x70", "px4_sitl"):
        m = parse_mission(open(f"missions/{name}.yaml").read(), name)
        assert m.comm.link_model == "3d" and planning_range_m(radios(m)) == 12.0, name


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    range_m=st.floats(8.0, 40.0), altitude_m=st.floats(1.0, 20.0), spacing_m=st.floats(0.0, 4.0),
    antenna_m=st.floats(0.0, 10.0), n_uavs=st.integers(1, 5), margin_m=st.floats(0.0, 4.0),
)
def test_every_planned_link_holds_in_3d_between_any_two_heights(
        range_m: float, altitude_m: float, spacing_m: float, antenna_m: float, n_uavs: int, margin_m: float) -> None:
    try:
        m = mission(n_uavs, range_m=range_m, base_antenna_m=antenna_m, altitude_m=altitude_m,
                    layer_spacing_m=spacing_m, link_margin_m=margin_m)
    except MissionError as exc:  # refused: less reach than one grid step (the oracle agrees)
        gaps = [abs(a - b) for a, b in itertools.product(
            [antenna_m] + [altitude_m + i * spacing_m for i in range(n_uavs)], repeat=2)]
        usable = range_m - margin_m
        assert max(gaps) >= usable or math.sqrt(usable**2 - max(gaps) ** 2) < 4.0, exc
        assert "comm.range_m" in str(exc) and "raise range_m to at least" in str(exc), exc
        return
    g = build_world(m).graph
    xy = g.xy_m
    longest = max(math.dist(xy[u], xy[v]) for u, v in zip(g.tails, g.indices, strict=True))
    # brute force over every pair of radio heights the mission can put at the two ends of a link
    worst = max(math.hypot(longest, a - b) for a, b in itertools.product(heights_m(m), repeat=2))
    assert worst <= (range_m - margin_m) * (1 + 1e-9), (longest, worst)


def test_horizontal_plans_links_that_break_in_3d() -> None:
    # the same radio in the chapter's plane: a 12 m link is planned, and from the antenna on the
    # ground to the 14 m layer it is 18 m long
    m = mission(range_m=12.0, link_model="horizontal")
    g = build_world(m).graph
    longest = max(math.dist(g.xy_m[u], g.xy_m[v]) for u, v in zip(g.tails, g.indices, strict=True))
    assert math.hypot(longest, 14.0) > 12.0


def test_a_range_too_short_for_the_layers_is_refused(tmp_path, capsys) -> None:
    plane = mission(range_m=12.0, link_model="horizontal")  # layers up to 14 m over a ground antenna
    data = plane.model_dump(mode="json", exclude_none=True)
    del data["comm"]["link_model"]  # the default, 3d: 12 - 4 m of margin never reaches 14 m up
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"{path}:"), err
    assert ": comm.range_m: link_model 3d: a 12 m radio less a 4 m margin" in err[0], err
    assert "raise range_m to at least 18.6" in err[0], err
    # the fix it names is enough: hypot(4 m grid step, 14 m of height) + 4 m = 18.56 m
    data["comm"]["range_m"] = 18.6
    path.write_text(yaml.safe_dump(data))
    assert main(["validate", str(path)]) == 0


def test_the_bundled_3d_mission_validates(capsys) -> None:
    assert main(["validate", "missions/relay_3d.yaml"]) == 0


def test_validate_warns_when_planned_links_break_in_the_air(tmp_path, capsys) -> None:
    # the demo as it was: a 12 m radio, a ground antenna, layers 10-18 m, links on the plane
    text = open("missions/demo.yaml").read().replace("comm: {range_m: 19, base_antenna_m: 9,",
                                                      "comm: {range_m: 12, link_model: horizontal,")
    (tmp_path / "plane.yaml").write_text(text)
    assert main(["validate", str(tmp_path / "plane.yaml")]) == 0
    err = capsys.readouterr().err
    assert "warning: comm.link_model horizontal: a planned 12 m link is 21.6 m long" in err, err
    for name in ("demo", "relay_3d"):
        assert main(["validate", f"missions/{name}.yaml"]) == 0
        assert "link_model" not in capsys.readouterr().err


def test_no_warning_when_the_layers_are_small_beside_the_range() -> None:
    from swarmctl.core.link_reach import Radios, plane_shortfall_m, plane_warning

    long_radio = Radios(2000.0, "horizontal", 0.0, 10.0, 2.0, 5)  # 18 m of height on 2 km: 0.08 m
    assert plane_warning(long_radio) is None and 0 < plane_shortfall_m(long_radio) < 0.1
    assert plane_shortfall_m(Radios(30.0, "3d", 2.0, 10.0, 2.0, 5)) == 0.0
