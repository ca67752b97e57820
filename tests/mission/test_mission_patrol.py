"""The coverage mode, revisit periods and the fleet's batteries in the mission file: good values
load, bad ones are one line each naming file, line, field and fix (exit 2)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from swarmctl.cli import main
from swarmctl.mission import model as mission_mod
from swarmctl.mission import patrol as mission_patrol
from swarmctl.world import load_world

REPO = Path(__file__).resolve().parents[2]
PAPER = (REPO / "missions" / "paper_70x70.yaml").read_text()
COV = "coverage: {beta: 1.0, min_visits: 1}"


def with_(coverage: str = "", fleet: str = "", uav1: str = "") -> str:
    text = PAPER.replace(COV, "coverage: {beta: 1.0, min_visits: 1" + (", " + coverage if coverage else "") + "}")
    if uav1:
        text = text.replace('url: "udpin://0.0.0.0:14540"}', f'url: "udpin://0.0.0.0:14540", {uav1}}}')
    return text + (f"fleet: {fleet}\n" if fleet else "")


def validate(tmp_path: Path, text: str, capsys) -> tuple[int, list[str]]:
    path = tmp_path / "m.yaml"
    path.write_text(text)
    code = main(["validate", str(path)])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, [line.removeprefix(f"{path}:") for line in err.splitlines() if line.startswith(str(path))]


def test_the_constants_are_the_missions():
    assert (mission_patrol.DAY_S, mission_patrol.MAP_M) == (mission_mod.DAY_S, mission_mod.MAP_M)


def test_patrol_keys_load_into_frozen_models_with_node_periods(tmp_path):
    hot = "[[0, 25], [70, 25], [70, 45], [0, 45]]"
    text = with_(f"mode: patrol, duration_s: 7200, revisit_s: [{{polygon: {hot}, revisit_s: 60}}, {{revisit_s: 600}}]",
                 "{endurance_s: 1200, swap_s: 90}", "endurance_s: 900")
    (tmp_path / "m.yaml").write_text(text)
    w = load_world(tmp_path / "m.yaml")
    m = w.mission
    assert (m.coverage.mode, m.coverage.duration_s) == ("patrol", 7200.0)
    assert (m.fleet.endurance_s, m.fleet.swap_s, m.fleet.charge_s, m.uavs[0].endurance_s) == (1200, 90, None, 900)
    periods = dict(zip(map(tuple, w.graph.xy_m.tolist()), w.planner.revisit_s, strict=True))
    assert {p for (x, y), p in periods.items() if 25 < y < 45} == {60.0}
    assert {p for (x, y), p in periods.items() if not 25 < y < 45} == {600.0}
    assert w.planner.mode == "patrol"


def test_one_number_is_the_whole_areas_period_and_defaults_change_nothing(tmp_path):
    (tmp_path / "m.yaml").write_text(with_("revisit_s: 300"))
    w = load_world(tmp_path / "m.yaml")
    assert set(w.planner.revisit_s) == {300.0}
    (tmp_path / "m.yaml").write_text(PAPER)
    w = load_world(tmp_path / "m.yaml")
    assert (w.mission.coverage.mode, w.planner.revisit_s, w.mission.fleet.endurance_s) == ("visits", (), None)


def test_a_polygon_region_without_the_rest_leaves_other_nodes_without_a_period(tmp_path):
    (tmp_path / "m.yaml").write_text(with_("revisit_s: [{polygon: [[0, 0], [70, 0], [70, 20]], revisit_s: 60}]"))
    periods = load_world(tmp_path / "m.yaml").planner.revisit_s
    assert 60.0 in periods and math.inf in periods


LINE = 11  # the coverage line of paper_70x70.yaml
FLEET = PAPER.count("\n") + 1  # the fleet line with_ appends
BAD = [
    ("mode", with_("mode: forever"),
     [f"{LINE}: coverage.mode: Input should be 'visits' or 'patrol' (one of 'visits' or 'patrol')"]),
    ("duration", with_("duration_s: 0"),
     [f"{LINE}: coverage.duration_s: Input should be greater than 0 (> 0 and <= 86400)"]),
    ("revisit-text", with_("revisit_s: often"),
     [f"{LINE}: coverage.revisit_s: must be seconds, or a list of regions [{{polygon: [[x_m, y_m], ...], "
      "revisit_s: S}] (see docs/mission-reference.md)"]),
    ("revisit-negative", with_("revisit_s: -5"),
     [f"{LINE}: coverage.revisit_s: -5 s is no revisit period: seconds > 0 and <= 86400 "
      "(see docs/mission-reference.md)"]),
    ("region-two-vertices", with_("revisit_s: [{polygon: [[0, 0], [9, 9]], revisit_s: 5}]"),
     [f"{LINE}: coverage.revisit_s[0]: a polygon needs at least 3 [x_m, y_m] vertices "
      "(see docs/mission-reference.md)"]),
    ("two-rests", with_("revisit_s: [{revisit_s: 5}, {revisit_s: 6}]"),
     [f"{LINE}: coverage.revisit_s: more than one region without a polygon (at most one: it is the rest of "
      "the area) (see docs/mission-reference.md)"]),
    ("region-period-missing", with_("revisit_s: [{polygon: [[0, 0], [9, 0], [0, 9]]}]"),
     [f"{LINE}: coverage.revisit_s[0].revisit_s: Field required (required)"]),
    ("polygon-off-the-map", with_("revisit_s: [{polygon: [[200, 200], [210, 200], [200, 210]], revisit_s: 5}]"),
     [f"{LINE}: coverage.revisit_s[0].polygon: holds no node of the map (a polygon round at least one grid node)"]),
    ("swap-and-charge", with_(fleet="{swap_s: 5, charge_s: 100}"),
     [f"{FLEET}: fleet: give swap_s (a battery swap) or charge_s (a charger), not both "
      "(see docs/mission-reference.md)"]),
    ("fleet-typo", with_(fleet="{endurance: 5}"),
     [f"{FLEET}: fleet.endurance: Extra inputs are not permitted "
      "(did you mean endurance_s? allowed keys: endurance_s, swap_s, charge_s, rotation)"]),
    ("uav-endurance", with_(uav1="endurance_s: -1"),
     ["14: uavs[0].endurance_s: Input should be greater than 0 (> 0 and <= 86400)"]),
]


@pytest.mark.parametrize("case", BAD, ids=[c[0] for c in BAD])
def test_bad_patrol_keys_exit_2_with_one_line_each(case, tmp_path, capsys):
    _, text, expected = case
    code, lines = validate(tmp_path, text, capsys)
    assert code == 2
    assert lines == expected


def test_a_battery_too_small_to_come_home_names_the_fix(tmp_path, capsys):
    code, lines = validate(tmp_path, with_(fleet="{endurance_s: 300}"), capsys)
    assert code == 2 and len(lines) == 5  # every UAV, each on the fleet's line
    assert lines[0].startswith(
        f"{FLEET}: fleet.endurance_s: uav1 sent home at flight.battery_leave_percent 25% may land at ")
    assert "below the 15% reserve (PX4's BAT_LOW_THR)" in lines[0]
    assert "(raise battery_leave_percent to " in lines[0]
    code, lines = validate(tmp_path, with_(fleet="{endurance_s: 1200}", uav1="endurance_s: 200"), capsys)
    assert code == 2 and [line.split(":")[1] for line in lines] == [" uavs[0].endurance_s"]


def test_validate_warns_when_the_base_cannot_keep_anyone_up_with_the_numbers_and_the_fixes(tmp_path, capsys):
    """Issue 27: a 900 s swap against 5-minute batteries: five UAVs cannot cover one trip."""
    text = with_("mode: patrol", "{endurance_s: 300, swap_s: 900}").replace(
        "round_timeout_s: 30}", "round_timeout_s: 30, battery_leave_percent: 40}")
    code, lines = validate(tmp_path, text, capsys)
    assert code == 0  # a warning, not a refusal: the run waits for its UAVs
    (warn,) = [line for line in lines if "fleet:" in line]
    assert warn.startswith(" warning: fleet: the base cannot keep anyone up: a battery trip takes about ")
    nums = [float(x) for x in re.findall(r"about (\d+) s .*flies (\d+) s", warn)[0]]
    trip_s, flight_s = nums
    assert trip_s > 4 * flight_s  # the claim itself: four others cannot cover one trip
    need = math.ceil(trip_s / flight_s) + 1
    assert f"at least {need} UAVs" in warn and "fleet.swap_s at most " in warn and "a longer endurance" in warn
    found = re.search(r"fleet.swap_s at most (\d+)", warn)
    assert found is not None
    swap_max = int(found.group(1))
    # the fix holds: with that swap the check is quiet about the base
    fixed = text.replace("swap_s: 900", f"swap_s: {swap_max}")
    _, lines = validate(tmp_path, fixed, capsys)
    assert not any("cannot keep anyone up" in line for line in lines)


def test_validate_says_when_the_whole_fleet_rotates_together(tmp_path, capsys):
    text = with_("mode: patrol", "{endurance_s: 600, swap_s: 120}").replace(
        "round_timeout_s: 30}", "round_timeout_s: 30, battery_leave_percent: 30}")
    code, lines = validate(tmp_path, text, capsys)
    assert code == 0
    (warn,) = [line for line in lines if "fleet:" in line]
    assert "all 5 batteries rotate together" in warn and "fewer than the 5 the farthest ring needs" in warn
    assert "the run waits for them" in warn and "7 UAVs or more" in warn
    _, lines = validate(tmp_path, with_("mode: patrol"), capsys)  # no batteries: nothing to say
    assert not any("fleet:" in line for line in lines)
