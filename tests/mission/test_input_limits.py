"""Issue #10 items 7-9: hostile or extreme mission files get exact one-line problems and exit 2,
with bounded work: sizes are checked before anything is built or walked."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from swarmctl.cli import main
from swarmctl.mission import MissionError, yamlsafe
from swarmctl.world import parse_world

REPO = Path(__file__).resolve().parents[2]
DEMO = (REPO / "missions" / "demo.yaml").read_text()


def edit(old: str, new: str, text: str = DEMO) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def line_of(text: str, needle: str) -> int:
    hits = [i for i, line in enumerate(text.splitlines(), 1) if needle in line]
    assert len(hits) == 1, needle
    return hits[0]


def problems(text: str) -> list[str]:
    with pytest.raises(MissionError) as exc:
        parse_world(text, "f.yaml")
    return [str(p) for p in exc.value.problems]


def validate(tmp_path: Path, text: str, capsys: pytest.CaptureFixture[str], command: str = "validate") -> list[str]:
    path = tmp_path / "m.yaml"
    path.write_text(text, newline="")
    assert main([command, str(path)]) == 2
    out = capsys.readouterr()
    assert out.out == "" and "Traceback" not in out.err and "Warning" not in out.err
    return [line.replace(f"{path}:", "f.yaml:", 1) for line in out.err.splitlines()]


# --- item 7: numbers that overflowed later, nesting that overflowed the stack -------------------

OVERFLOW = [
    ("range_m: 19", "range_m: 1.0e+300", "range_m",
     "comm.range_m: Input should be less than or equal to 10000 (>= 0.1 and <= 10000)"),
    ("spacing_m: 5", "spacing_m: 1.0e-300", "spacing_m: 1",
     "grid.spacing_m: Input should be greater than or equal to 0.1 (>= 0.1 and <= 100000)"),
    ("max_cost: 10", "max_cost: 1.0e+308", "max_cost",
     "comm.max_cost: Input should be less than or equal to 1000000 (> 0 and <= 1000000)"),
]


@pytest.mark.parametrize("old, new, needle, message", OVERFLOW, ids=[c[2] for c in OVERFLOW])
def test_extreme_numbers_are_out_of_range_not_overflow(old, new, needle, message, tmp_path, capsys):
    text = edit(old, new)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow warning before the problem line
        assert validate(tmp_path, text, capsys) == [f"f.yaml:{line_of(text, needle)}: {message}"]


def test_huge_polygon_vertices_are_out_of_range(tmp_path, capsys):
    text = edit("area: {width_m: 30, height_m: 30}",
                "area: {polygon: [[-1.0e+308, 0], [1.0e+308, 0], [0, 30]]}")
    line = line_of(text, "polygon")
    allowed = "(>= -100000 and <= 100000)"
    assert validate(tmp_path, text, capsys) == [
        f"f.yaml:{line}: area.polygon[0][0]: Input should be greater than or equal to -100000 {allowed}",
        f"f.yaml:{line}: area.polygon[1][0]: Input should be less than or equal to 100000 {allowed}",
    ]


@pytest.mark.parametrize("command", ["validate", "simulate"])
def test_huge_task_over_tiny_sim_round_is_out_of_range(command, tmp_path, capsys):
    text = edit("task_s: 10}", "task_s: 1.0e+308}",
                edit("planner: {solver: dual-ascent", "planner: {sim_round_s: 1.0e-300, solver: dual-ascent"))
    assert validate(tmp_path, text, capsys, command) == [
        f"f.yaml:{line_of(text, 'task_s')}: targets[0].task_s: Input should be less than or equal to 86400 "
        "(>= 0 and <= 86400)",
        f"f.yaml:{line_of(text, 'sim_round_s')}: planner.sim_round_s: Input should be greater than or equal to "
        "0.1 (>= 0.1 and <= 86400)",
    ]


def test_exponent_without_a_dot_is_explained():
    text = edit("task_s: 10}", "task_s: 1e5}")
    assert problems(text) == [
        f"f.yaml:{line_of(text, 'task_s')}: targets[0].task_s: Input should be a valid number (a finite number; "
        "YAML reads an exponent without a dot as text: write 1.0e+5, not 1e5)"]


@pytest.mark.parametrize("text, line", [
    ("a: " + "[" * 5000, 1),
    ("a: " + "{b: " * 3000, 1),
    ("name: x\nlist:\n" + "".join("  " * i + "- \n" for i in range(1, 40)), 34),  # the top mapping is level 1
    # 1,100 levels, one a line: libyaml (PyYAML >= 6.0.5) stops its scanner at level 1,000 by
    # itself, hundreds of lines below the level the product refuses
    ("a:\n" + "  [\n" * 1100, 33),
])
def test_deep_nesting_is_refused_at_the_limit(text, line):
    assert problems(text) == [f"f.yaml:{line}: (yaml): nested more than {yamlsafe.MAX_DEPTH} levels deep "
                              f"(at most {yamlsafe.MAX_DEPTH})"]


def test_alias_inside_its_own_anchor_is_refused(tmp_path, capsys):
    text = edit("grid: {spacing_m: 5}", "grid: &a [*a]")
    assert validate(tmp_path, text, capsys) == [
        f"f.yaml:{line_of(text, '&a')}: (yaml): alias *a is used inside its own anchor "
        "(an alias may only repeat a finished value)"]


# --- item 8: small files that expand, and big files -------------------------------------------

def _bomb(levels: int, width: int) -> str:
    lines = ["l0: &l0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, levels):
        lines.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * width) + "]")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("text", [_bomb(9, 10), _bomb(30, 2)], ids=["billion-laughs", "doubling"])
def test_alias_bombs_stop_at_the_node_cap(text, monkeypatch):
    walked = []
    real = yamlsafe.line_map
    monkeypatch.setattr(yamlsafe, "line_map", lambda *a: walked.append(1) or real(*a))
    out = problems(text)
    assert len(out) == 1 and out[0].startswith("f.yaml:")
    assert out[0].endswith(f": (yaml): more than {yamlsafe.MAX_NODES} YAML values, aliases expanded "
                           f"(at most {yamlsafe.MAX_NODES}; a mission needs a few hundred)")
    assert walked == []  # refused while composing: nothing walked the expansion


def test_moderate_aliases_and_merge_keys_still_work():
    text = edit("uavs:\n", "defaults: &d {sysid: 9}\nuavs:\n")  # a stray key is still an unknown key
    assert problems(text)[0].endswith("defaults: Extra inputs are not permitted (allowed keys: name, origin, area, "
                                      "grid, base, obstacles, targets, comm, coverage, planner, uavs, fleet, flight, "
                                      "safety, events, sitl, gcs)")
    text = edit('  - {id: uav5, sysid: 5, url: "udpin://0.0.0.0:14544"}',
                '  - &five {id: uav5, sysid: 5, url: "udpin://0.0.0.0:14544"}\n'
                '  - {<<: *five, id: uav6, sysid: 6, url: "udpin://0.0.0.0:14545"}')
    w = parse_world(text)
    assert [u.id for u in w.mission.uavs][-2:] == ["uav5", "uav6"]


def test_a_file_over_the_size_cap_is_refused_before_reading(tmp_path, capsys):
    path = tmp_path / "m.yaml"
    path.write_text(DEMO + "events:\n" + "  - {round: 1, uav: uav1, kind: busy}\n" * 40_000)
    assert path.stat().st_size > yamlsafe.MAX_FILE_BYTES
    assert main(["validate", str(path)]) == 2
    assert capsys.readouterr().err.splitlines() == [
        f"{path}:1: (file): the file is larger than 1048576 bytes (at most 1048576 bytes)"]
    with pytest.raises(MissionError):  # text handed in directly is capped the same way
        parse_world(path.read_text())


@pytest.mark.parametrize("key, item, cap", [
    ("events", "{round: 1, uav: uav1, kind: free}", 2000),
    ("targets", "{x_m: 1, y_m: 1}", 1000),
])
def test_long_lists_are_capped(key, item, cap):
    text = DEMO.replace("targets: [{x_m: 27.5, y_m: 27.5, task_s: 10}]\n", "")
    text += f"{key}:\n" + f"  - {item}\n" * (cap + 1)
    out = problems(text)
    assert out == [f"f.yaml:{line_of(text, key + ':')}: {key}: Tuple should have at most {cap} items after "
                   f"validation, not {cap + 1} (at most {cap} items)"]


def test_fixed_boxes_are_capped():
    text = edit("  boxes: [{x_m: 14, y_m: 14, width_m: 4, height_m: 4}]",
                "  boxes:\n" + "    - {x_m: 1, y_m: 1, width_m: 1, height_m: 1}\n" * 12_000)  # 550 kB
    out = problems(text)
    assert len(out) == 1 and out[0].endswith(f"more than {yamlsafe.MAX_NODES} YAML values, aliases expanded "
                                             f"(at most {yamlsafe.MAX_NODES}; a mission needs a few hundred)")
    text = edit("  boxes: [{x_m: 14, y_m: 14, width_m: 4, height_m: 4}]",
                "  boxes:\n" + "    - {x_m: 14, y_m: 14, width_m: 1, height_m: 1}\n" * 1001)
    assert problems(text) == [f"f.yaml:{line_of(text, 'boxes:')}: obstacles.boxes: Tuple should have at most "
                              "1000 items after validation, not 1001 (at most 1000 items)"]


def test_obstacle_link_work_is_capped_before_building(monkeypatch):
    import swarmctl.world as world

    monkeypatch.setattr(world, "build_map_graph", lambda *a: pytest.fail("built a map over the work cap"))
    text = edit("area: {width_m: 30, height_m: 30}", "area: {width_m: 2000, height_m: 2000}",
                edit("obstacles:\n  boxes: [{x_m: 14, y_m: 14, width_m: 4, height_m: 4}]",
                     "obstacles:\n  random: {count: 100, min_size_m: 1, max_size_m: 2}"))
    assert problems(text) == [
        f"f.yaml:{line_of(text, 'obstacles:')}: obstacles: 100 obstacles on about 5868941 links are 586894100 "
        "obstacle-link tests (at most 200000000: fewer obstacles, a larger spacing_m or a shorter range_m)"]


# --- item 9: values that validated and then crashed the flight --------------------------------

@pytest.mark.parametrize("url, message", [
    ("udpin://0.0.0.0:abc", "'udpin://0.0.0.0:abc' has no valid port 'abc' (scheme://host:port, port 1..65535)"),
    ("udpin://0.0.0.0:99999", "'udpin://0.0.0.0:99999' has no valid port '99999' (scheme://host:port, port 1..65535)"),
    ("udpin://0.0.0.0", "'udpin://0.0.0.0' has no port (scheme://host:port, port 1..65535)"),
    ("tcpout://[::1:5760", "'tcpout://[::1:5760' has no valid port '5760' (scheme://host:port, port 1..65535)"),
])
def test_urls_the_flight_cannot_open_are_refused(url, message, tmp_path, capsys):
    text = edit("udpin://0.0.0.0:14540", url)
    assert validate(tmp_path, text, capsys) == [f"f.yaml:{line_of(text, 'uav1')}: uavs[0].url: {message}"]


def test_a_port_with_a_leading_zero_is_the_same_port(tmp_path, capsys):
    text = edit("udpin://0.0.0.0:14541", "udpin://0.0.0.0:014540")
    assert validate(tmp_path, text, capsys) == [
        f"f.yaml:{line_of(text, 'uav2')}: uavs[1].url: port 14540 is already used by 'uav1' (a second bind of a "
        "UDP port steals the traffic; one port per UAV)"]


@pytest.mark.parametrize("sysid", [251, 254])
def test_sysids_above_px4s_range_are_refused(sysid, tmp_path, capsys):
    text = edit("sysid: 5,", f"sysid: {sysid},")
    assert validate(tmp_path, text, capsys) == [
        f"f.yaml:{line_of(text, 'uav5')}: uavs[4].sysid: Input should be less than or equal to 250 "
        "(>= 1 and <= 250)"]
    from swarmctl.control.sitl import fleet_for_mission

    fleet_for_mission(parse_world(edit("sysid: 5,", "sysid: 250,")).mission)  # the stub takes the top sysid


def test_more_uavs_than_sysids_is_one_line_naming_the_split(tmp_path, capsys):
    uavs = "".join(f'  - {{id: u{i}, sysid: {i}, url: "udpin://0.0.0.0:{20000 + i}"}}\n' for i in range(1, 252))
    head, _, rest = DEMO.partition("uavs:\n")
    tail = rest[rest.index("\nflight:") + 1:]  # the demo's own five UAVs out, the sections after them kept
    text = head + "uavs:\n" + uavs + tail
    assert validate(tmp_path, text, capsys) == [
        f"f.yaml:{line_of(text, 'uavs:')}: uavs: 251 UAVs; one controller flies at most 250 (a MAVLink sysid each, "
        "1..250; 254 is its own): split the fleet into missions of at most 250 UAVs, each flown by its own "
        "controller on its own ports"]


@pytest.mark.parametrize("char", ["\x00", "\x07", "\x1b", "\ud800"])
def test_control_characters_are_one_line_at_their_own_line(char):
    text = edit("name: demo-30x30", f"name: demo{char}30x30")
    assert problems(text) == [
        f"f.yaml:{line_of(text, 'name:')}: (yaml): character U+{ord(char):04X} at column 11 is not allowed in YAML "
        "(printable text; tab and line breaks are the only control characters)"]


def test_yaml_errors_are_one_line():
    text = edit("grid: {spacing_m: 5}", "grid: {spacing_m: 5")
    out = problems(text)
    assert len(out) == 1 and "\n" not in out[0] and out[0].endswith("(valid YAML)")


@pytest.mark.parametrize("value, shown", [("2001-13-45", "'2001-13-45'"), ("1" * 5000, "'" + "1" * 40 + "'")])
def test_scalars_python_cannot_convert_are_yaml_problems(value, shown):
    text = edit("name: demo-30x30", f"name: {value}")
    out = problems(text)
    assert len(out) == 1 and out[0].startswith(f"f.yaml:{line_of(text, 'name:')}: (yaml): cannot read {shown}: ")
