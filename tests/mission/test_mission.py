"""Mission files: the bundled missions load; every bad input gives exit 2 and exact file:line lines.

Each bad case edits one line of a block-style mission (one key per line), so the expected line
number is the line of the edited text, found by search, never a hard-coded number.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from swarmctl.cli import main
from swarmctl.core.link_reach import planning_range_m
from swarmctl.mission import MissionError, load_mission, parse_mission, radios
from swarmctl.world import load_world, parse_world

REPO = Path(__file__).resolve().parents[2]
MISSIONS = sorted((REPO / "missions").glob("*.yaml"))

GOOD = """\
# a small mission, one key per line so every error has its own line
name: t
origin:
  lat_deg: 44.4
  lon_deg: 8.9
  alt_amsl_m: 50.0
area:
  width_m: 30
  height_m: 30
grid:
  spacing_m: 5
base:
  x_m: 2.5
  y_m: 2.5
obstacles:
  boxes:
    - {x_m: 14, y_m: 14, width_m: 4, height_m: 4}
  random:
    count: 1
    min_size_m: 2
    max_size_m: 3
    seed: 0
targets:
  - {x_m: 27.5, y_m: 27.5, task_s: 10}
comm:
  range_m: 12
  link_model: horizontal  # parsing is tested here, not the radios (test_link_reach)
  max_cost: 10
coverage:
  beta: 1.0
  min_visits: 1
planner:
  policy: chapter
  seed: 0
uavs:
  - {id: uav1, sysid: 1, url: "udpin://0.0.0.0:14540"}
  - {id: uav2, sysid: 2, url: "udpin://0.0.0.0:14541"}
  - {id: uav3, sysid: 3, url: "udpin://0.0.0.0:14542"}
events:
  - {round: 2, uav: uav2, kind: busy, rounds: 3}
"""


def line_of(text: str, needle: str) -> int:
    hits = [i for i, line in enumerate(text.splitlines(), 1) if needle in line]
    assert len(hits) == 1, f"{needle!r} is not on exactly one line"
    return hits[0]


def edit(old: str, new: str, text: str = GOOD) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def run_validate(tmp_path: Path, text: str | bytes | None, capsys, name: str = "m.yaml"):
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    elif text is not None:
        path.write_text(text)
    code = main(["validate", str(path)])
    out = capsys.readouterr()
    assert "Traceback" not in out.err + out.out
    return code, path, out


# --- the good missions -----------------------------------------------------------------------


@pytest.mark.parametrize("path", MISSIONS, ids=lambda p: p.name)
def test_bundled_missions_load_and_validate_without_a_warning(path, capsys):
    m = load_mission(path)
    # the chapter's five; the two-hour patrol flies a sixth so that its batteries can rotate apart
    assert len(m.uavs) == (6 if path.name == "patrol_70x70.yaml" else 5)
    assert main(["validate", str(path)]) == 0
    out, err = capsys.readouterr()
    assert out.startswith(f"{path}: ok: {m.name}:")
    assert err == ""


def test_reference_mission_is_the_issue_scenario():
    m = load_mission(REPO / "missions" / "paper_70x70.yaml")
    assert (m.area.width_m, m.area.height_m, m.grid.spacing_m) == (70, 70, 5)
    assert (m.base.x_m, m.base.y_m) == (32.5, 32.5)
    assert m.obstacles.boxes == ()
    r = m.obstacles.random
    assert (r.count, r.min_size_m, r.max_size_m, r.seed) == (6, 5, 15, 0)
    c = m.comm
    assert (c.range_m, c.max_cost, c.obstacle_penalty, c.penalty_radius_m) == (19, 10, 2, 3)
    # the chapter's 12 m reach on the map, held in the air (test_link_reach)
    assert (c.link_model, c.base_antenna_m, planning_range_m(radios(m))) == ("3d", 9, 12.0)
    assert m.coverage.beta == 1.0


def test_good_template_loads_with_defaults(tmp_path, capsys):
    code, _, _ = run_validate(tmp_path, GOOD, capsys)
    assert code == 0
    m = parse_mission(GOOD)
    assert m.comm.obstacle_penalty == 2.0  # default
    assert m.flight.altitude_m == 10.0
    assert m.events[0].rounds == 3
    with pytest.raises(ValidationError):  # frozen
        m.name = "x"  # type: ignore[misc]


# --- bad inputs: exit 2 and exactly these lines ----------------------------------------------

# (id, old text, new text, [(needle on the expected line, "field.path: message (allowed)"), ...])
BAD = [
    ("wrong-type-float", "spacing_m: 5", "spacing_m: abc",
     [("spacing_m: abc", "grid.spacing_m: Input should be a valid number (a finite number)")]),
    ("quoted-number", "spacing_m: 5", 'spacing_m: "5"',
     [("spacing_m: \"5\"", "grid.spacing_m: Input should be a valid number (a finite number)")]),
    ("bool-for-number", "beta: 1.0", "beta: true",
     [("beta: true", "coverage.beta: Input should be a valid number (a finite number)")]),
    ("bool-for-int", "sysid: 2,", "sysid: yes,",
     [("sysid: yes", "uavs[1].sysid: Input should be a valid integer (a whole number)")]),
    ("fraction-for-int", "min_visits: 1", "min_visits: 1.5",
     [("min_visits: 1.5", "coverage.min_visits: Input should be a valid integer (a whole number)")]),
    ("number-for-string", "name: t", "name: 123",
     [("name: 123", "name: Input should be a valid string (a string)")]),
    ("list-for-mapping", "  x_m: 2.5\n  y_m: 2.5\n", "  - 2.5\n",
     [("base:", "base: Input should be a valid dictionary or instance of Point (a mapping of keys)")]),
    ("unknown-key", "  spacing_m: 5\n", "  spacing_m: 5\n  spaceing_m: 4\n",
     [("spaceing_m",
       "grid.spaceing_m: Extra inputs are not permitted (did you mean spacing_m? allowed keys: spacing_m)")]),
    ("unknown-top-key", "name: t\n", "name: t\nnmae: u\n",
     [("nmae", "nmae: Extra inputs are not permitted (did you mean name? allowed keys: name, origin, area, grid, base, "
               "obstacles, targets, comm, coverage, planner, uavs, fleet, flight, safety, events, sitl, gcs)")]),
    ("missing-required-nested", "  lon_deg: 8.9\n", "",
     [("origin:", "origin.lon_deg: Field required (required)")]),
    ("missing-uav-url", '{id: uav3, sysid: 3, url: "udpin://0.0.0.0:14542"}', "{id: uav3, sysid: 3}",
     [("id: uav3", "uavs[2].url: Field required (required)")]),
    ("out-of-range-negative", "range_m: 12", "range_m: -1",
     [("range_m: -1", "comm.range_m: Input should be greater than or equal to 0.1 (>= 0.1 and <= 10000)")]),
    ("out-of-range-lat", "lat_deg: 44.4", "lat_deg: 91",
     [("lat_deg: 91", "origin.lat_deg: Input should be less than or equal to 90 (>= -90 and <= 90)")]),
    ("out-of-range-sysid", "sysid: 3,", "sysid: 300,",
     [("sysid: 300", "uavs[2].sysid: Input should be less than or equal to 250 (>= 1 and <= 250)")]),
    ("infinite", "beta: 1.0", "beta: .inf",
     [("beta: .inf", "coverage.beta: Input should be a finite number (a finite number)")]),
    ("bad-literal", "policy: chapter", "policy: greedy",
     [("policy: greedy", "planner.policy: Input should be 'lookahead', 'chapter', 'reach', 'reach-ahead' or "
                         "'reach-cheap' (one of 'lookahead', 'chapter', 'reach', 'reach-ahead' or 'reach-cheap')")]),
    ("retired-default", "policy: chapter", "policy: default",
     [("policy: default", "planner.policy: `default` is no longer a policy name: swarmctl's quick one-round "
                          "lookahead, called `default` before, is `lookahead`; the default (planner.policy left "
                          "out) is `reach-cheap` (see docs/policies.md) (see docs/mission-reference.md)")]),
    ("negative-seed", "  seed: 0\nuavs", "  seed: -1\nuavs",
     [("seed: -1\nuavs", "planner.seed: Input should be greater than or equal to 0 (>= 0 and <= 4294967295)")]),
    ("min-above-max", "min_size_m: 2", "min_size_m: 4",
     [("random:", "obstacles.random: min_size_m must not exceed max_size_m "
                  "(see docs/mission-reference.md)")]),
    ("duplicate-sysid", "sysid: 3,", "sysid: 1,",
     [("id: uav3", "uavs[2].sysid: sysid 1 is already used by 'uav1' (MAVSDK merges vehicles with equal "
                   "sysids; give each UAV its own)")]),
    ("duplicate-port", "0.0.0.0:14542", "0.0.0.0:14540",
     [("id: uav3", "uavs[2].url: port 14540 is already used by 'uav1' (a second bind of a UDP port "
                   "steals the traffic; one port per UAV)")]),
    ("duplicate-id", "id: uav3,", "id: uav1,",
     [("sysid: 3,", "uavs[2].id: duplicate UAV id 'uav1' (ids must be unique)")]),
    ("base-outside", "  x_m: 2.5\n  y_m: 2.5\n", "  x_m: 31\n  y_m: 2.5\n",
     [("base:", "base: base (31.0, 2.5) lies outside the area (x_m in [0.0, 30.0], y_m in [0.0, 30.0])")]),
    ("target-outside", "{x_m: 27.5, y_m: 27.5, task_s: 10}", "{x_m: 27.5, y_m: -1, task_s: 10}",
     [("task_s", "targets[0]: target lies outside the area (inside the area)")]),
    ("unknown-event-uav", "uav: uav2, kind: busy", "uav: uav9, kind: busy",
     [("uav9", "events[0].uav: unknown UAV 'uav9' (one of ['uav1', 'uav2', 'uav3'])")]),
    ("rounds-on-non-busy", "kind: busy, rounds: 3", "kind: missing, rounds: 3",
     [("kind: missing", "events[0].rounds: only busy events take rounds (remove it)")]),
    ("duplicate-yaml-key", "  spacing_m: 5\n", "  spacing_m: 5\n  spacing_m: 6\n",
     [("spacing_m: 6", "grid.spacing_m: duplicate key (each key once)")]),
    ("no-grid-node", "spacing_m: 5", "spacing_m: 70",
     [("spacing_m: 70", "grid.spacing_m: no grid node (at spacing_m/2 + i * spacing_m) lies inside "
                       "the area (a spacing_m that fits the area)")]),
    ("all-blocked", "{x_m: 14, y_m: 14, width_m: 4, height_m: 4}", "{x_m: -1, y_m: -1, width_m: 40, height_m: 40}",
     [("obstacles:", "obstacles: cannot build the map: no free grid node in the area (a grid node inside "
                     "the area and clear of obstacles)")]),
    ("grid-too-fine", "spacing_m: 5", "spacing_m: 0.1",
     [("spacing_m: 0.1", "grid.spacing_m: about 91204 grid nodes and 4195024477 links (at "
                         "most 200000 nodes and 20000000 links: raise spacing_m)")]),
]


@pytest.mark.parametrize("case", BAD, ids=[c[0] for c in BAD])
def test_bad_mission_exit_2_with_exact_lines(case, tmp_path, capsys):
    _, old, new, expected = case
    text = edit(old, new)
    code, path, out = run_validate(tmp_path, text, capsys)
    assert code == 2
    want = [f"{path}:{line_of(text, needle.split(chr(10))[0])}: {msg}" for needle, msg in expected]
    assert out.err.splitlines() == want
    assert out.out == ""


def test_every_problem_is_reported_not_just_the_first(tmp_path, capsys):
    text = edit("spacing_m: 5", "spacing_m: -5", edit("beta: 1.0", "beta: x", edit("name: t\n", "")))
    code, path, out = run_validate(tmp_path, text, capsys)
    assert code == 2
    assert out.err.splitlines() == [
        f"{path}:2: name: Field required (required)",  # the top-level mapping starts on line 2
        f"{path}:{line_of(text, 'spacing_m: -5')}: grid.spacing_m: Input should be greater than or equal to 0.1 "
        "(>= 0.1 and <= 100000)",
        f"{path}:{line_of(text, 'beta: x')}: coverage.beta: Input should be a valid number (a finite number)",
    ]


def test_bad_polygon_base_outside_the_polygon_but_inside_its_bounds(tmp_path, capsys):
    text = edit("  width_m: 30\n  height_m: 30\n", "  polygon: [[0, 0], [30, 0], [0, 30]]\n",
                edit("  x_m: 2.5\n  y_m: 2.5\n", "  x_m: 25\n  y_m: 25\n",
                     edit("{x_m: 27.5, y_m: 27.5, task_s: 10}", "{x_m: 5, y_m: 5, task_s: 10}")))
    code, path, out = run_validate(tmp_path, text, capsys)
    assert code == 2
    assert out.err.splitlines() == [
        f"{path}:{line_of(text, 'base:')}: base: base (25.0, 25.0) lies outside the area (inside the polygon)"]


def test_yaml_syntax_error(tmp_path, capsys):
    text = edit("  spacing_m: 5\n", "  spacing_m: [5\n")
    code, path, out = run_validate(tmp_path, text, capsys)
    assert code == 2
    lines = out.err.splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"{path}:{line_of(text, 'base:')}: (yaml): ")
    assert lines[0].endswith("(valid YAML)")


@pytest.mark.parametrize("content, message", [
    ("", "(top level): the file is empty (a YAML mapping of sections)"),
    ("# only a comment\n", "(top level): the file is empty (a YAML mapping of sections)"),
    ("- a\n- b\n", "(top level): not a mapping (a YAML mapping of sections)"),
    (b"\xff\xfe\x00", "(file): not UTF-8 text (a UTF-8 YAML file)"),
])
def test_empty_or_not_a_mapping(content, message, tmp_path, capsys):
    code, path, out = run_validate(tmp_path, content, capsys)
    assert code == 2
    assert out.err.splitlines() == [f"{path}:1: {message}"]


def test_missing_file(tmp_path, capsys):
    code, path, out = run_validate(tmp_path, None, capsys, name="nope.yaml")
    assert code == 2
    assert out.err.splitlines() == [f"{path}:1: (file): cannot read: No such file or directory (a readable YAML file)"]


def test_unsafe_yaml_tag_is_a_yaml_error_not_code(tmp_path, capsys):
    code, path, out = run_validate(tmp_path, edit("name: t", "name: !!python/object/apply:os.getcwd []"), capsys)
    assert code == 2
    assert "(yaml): could not determine a constructor" in out.err


def test_simulate_reports_mission_errors_the_same_way(tmp_path, capsys):
    path = tmp_path / "m.yaml"
    path.write_text(edit("spacing_m: 5", "spacing_m: abc"))
    assert main(["simulate", str(path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [f"{path}:{line_of(path.read_text(), 'spacing_m')}: grid.spacing_m: Input should be a valid "
                   "number (a finite number)"]


# --- property: no input text ever escapes as a traceback --------------------------------------

_lines = GOOD.splitlines(keepends=True)


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_mangled_missions_never_raise_anything_but_mission_error(data):
    """Drop, duplicate or garble lines of a good mission: parse_world either succeeds or raises
    MissionError whose every line has a line number inside the file."""
    lines = list(_lines)
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(lines) - 1))
        op = data.draw(st.sampled_from(["drop", "dup", "garble", "value"]))
        if op == "drop":
            del lines[i]
        elif op == "dup":
            lines.insert(i, lines[i])
        elif op == "garble":
            lines[i] = data.draw(st.text(alphabet="ab:{}[]-, \"'#!&*0123.\t", max_size=12)) + "\n"
        else:
            key, _, _ = lines[i].partition(":")
            value = data.draw(st.sampled_from(["-1", "0", "1e400", "true", "null", "[]", "{}", "x", "''"]))
            lines[i] = f"{key}: {value}\n"
        if not lines:
            break
    text = "".join(lines)
    try:
        parse_world(text, "f.yaml")
    except MissionError as exc:
        n_lines = max(1, text.count("\n") + 1)
        assert exc.problems
        for p in exc.problems:
            assert 1 <= p.line <= n_lines, p
            assert str(p).startswith(f"f.yaml:{p.line}: ")
            assert p.message.endswith(")"), p  # every message says what is allowed


# --- mission.py parses, world.py builds: no import circle, one map per file ------------------


def _imports(module: str) -> set[str]:
    """swarmctl modules `module` imports anywhere in its source (late imports too)."""
    path = REPO / (module.replace(".", "/") + ".py")
    if not path.exists():
        path = REPO / module.replace(".", "/") / "__init__.py"
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package
            for _ in range(node.level - 1):
                base = base.rpartition(".")[0]
            target = (base + ("." + node.module if node.module else "")) if node.level else node.module
            out.add(target)
            out.update(f"{target}.{a.name}" for a in node.names)  # `from . import chain`
    return {m for m in out if m == "swarmctl" or m.startswith("swarmctl.")}


def test_mission_does_not_import_world_even_indirectly():
    seen, todo = set(), ["swarmctl.mission"]
    while todo:
        module = todo.pop()
        if module in seen or not (REPO / (module.replace(".", "/") + ".py")).exists() and \
                not (REPO / module.replace(".", "/") / "__init__.py").exists():
            continue
        seen.add(module)
        todo.extend(_imports(module))
    assert "swarmctl.world" not in seen, sorted(seen)
    assert "swarmctl.core.geometry" in seen  # the walker sees mission's late import of the geometry
    assert "swarmctl.mission" in _imports("swarmctl.world")


def test_load_world_builds_the_map_once_and_returns_that_world(monkeypatch, tmp_path):
    import swarmctl.world as world

    built = []
    real = world.build_map_graph

    def counting(*args, **kwargs):
        built.append(real(*args, **kwargs))
        return built[-1]

    monkeypatch.setattr(world, "build_map_graph", counting)
    path = tmp_path / "m.yaml"
    path.write_text(GOOD)
    w = load_world(path)
    assert len(built) == 1 and w.graph is built[0]
    assert w.mission == parse_mission(GOOD)
    assert parse_world(GOOD).graph is built[1] and len(built) == 2


def test_map_problems_come_from_parse_world_not_parse_mission():
    text = edit("spacing_m: 5", "spacing_m: 70")
    assert parse_mission(text, "f.yaml").grid.spacing_m == 70  # schema and cross checks pass
    with pytest.raises(MissionError) as exc:
        parse_world(text, "f.yaml")
    assert [str(p) for p in exc.value.problems] == [
        f"f.yaml:{line_of(text, 'spacing_m: 70')}: grid.spacing_m: no grid node (at spacing_m/2 + i * "
        "spacing_m) lies inside the area (a spacing_m that fits the area)"]


def test_target_specs_carry_task_s_the_first_target_on_a_node_wins():
    text = edit("  - {x_m: 27.5, y_m: 27.5, task_s: 10}\n",
                "  - {x_m: 27.5, y_m: 27.5, task_s: 10}\n  - {x_m: 7.5, y_m: 27.5, task_s: 45}\n"
                "  - {x_m: 27.4, y_m: 27.6, task_s: 99}\n")
    w = parse_world(text)
    specs = w.planner.targets
    assert [(s.task_rounds, s.task_s) for s in specs] == [(1, 10), (5, 45), (10, 10)]
    assert specs[0].node == specs[2].node == w.graph.nearest_node(27.5, 27.5)
    from swarmctl.control.swarm import flight_world

    assert [(s.task_rounds, s.task_s) for s in flight_world(w).planner.targets] == [
        (None, 10), (None, 45), (None, 10)]


def test_the_default_policy_is_the_best_for_the_missions_mode() -> None:
    # reach-cheap covers soonest on cheap chains; a patrol's worst idleness is lowest with
    # lookahead's rounds (docs/policies.md): a file that names a policy gets that one
    bare = GOOD.replace("planner:\n  policy: chapter\n  seed: 0\n", "")
    assert bare != GOOD
    patrol = bare.replace("  min_visits: 1\n", "  mode: patrol\n  duration_s: 600\n")
    assert patrol != bare
    assert parse_mission(bare, "m.yaml").planner.policy == "reach-cheap"
    assert parse_mission(patrol, "m.yaml").planner.policy == "lookahead"
    named = patrol + "planner: {policy: reach-cheap}\n"
    assert parse_mission(named, "m.yaml").planner.policy == "reach-cheap"
