"""Mutation fuzzer over the bundled missions (issue #10): whatever is done to a mission file,
`parse_world` returns a World or raises MissionError whose every problem has a line inside the
file, a path and a message; never another exception, and never unbounded work: the YAML values
composed and the map built are checked against the caps, not against a wall clock.

`mutate` takes any source of choices (hypothesis here; random.Random for the RELIABILITY.md
tally, see `tally` at the bottom) so both exercise the same mutations.
"""

from __future__ import annotations

import random
import re
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol
from unittest import mock

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmctl import world
from swarmctl.mission import MissionError, yamlsafe

REPO = Path(__file__).resolve().parents[2]
SOURCES = [p.read_text() for p in sorted((REPO / "missions").glob("*.yaml"))]

EXTREME = ["1.0e+308", "-1.0e+308", "1.0e-308", "1e308", ".nan", ".inf", "-.inf", "0", "-0.0", "-1",
           "99999999999999999999", "1" * 300, "0x7fffffffffffffff", "true", "null", "~", "''", '""',
           "2001-13-45", "[]", "{}", "!!binary AAAA", "!!python/name:os.system", "*undefined", "&a x",
           "'" + "x" * 10_000 + "'", "udpin://0.0.0.0:abc", "udpin://0.0.0.0:99999", "udpin://0.0.0.0:014540"]
CONTROL = ["\x00", "\x07", "\x1b", "\x7f", "\x85", "\u2028", "\ufeff", "\r", "\t", "\ud800", "\x0c"]
CLASSES = ["delete", "duplicate", "swap", "extreme", "huge-list", "alias", "nesting", "control", "truncate"]


class Chooser(Protocol):
    def randint(self, a: int, b: int) -> int: ...
    def choice(self, seq: Sequence[Any]) -> Any: ...


def _value_line(lines: list[str], rnd: Chooser) -> int:
    """A line with a `key: value` on it (most lines of the bundled missions)."""
    candidates = [i for i, line in enumerate(lines) if ":" in line and not line.lstrip().startswith("#")]
    return rnd.choice(candidates) if candidates else 0


def mutate(text: str, kind: str, rnd: Chooser) -> str:
    lines = text.splitlines(keepends=True) or [""]  # a truncation may have left nothing
    i = rnd.randint(0, len(lines) - 1)
    if kind == "delete":
        del lines[i]
    elif kind == "duplicate":
        lines.insert(i, lines[i] * rnd.randint(1, 3))
    elif kind == "swap":
        j = rnd.randint(0, len(lines) - 1)
        lines[i], lines[j] = lines[j], lines[i]
    elif kind == "extreme":  # one scalar (a whole line's value, or one number inside a flow map)
        i = _value_line(lines, rnd)
        numbers = list(re.finditer(r"(?<=[:,\[] )[-0-9.]+", lines[i]))
        new = rnd.choice(EXTREME)
        if numbers:
            m = rnd.choice(numbers)
            lines[i] = lines[i][:m.start()] + new + lines[i][m.end():]
        else:
            key = lines[i].partition(":")[0]
            lines[i] = f"{key}: {new}\n"
    elif kind == "huge-list":
        item = rnd.choice(["{x_m: 1, y_m: 1, width_m: 1, height_m: 1}", "{round: 1, uav: uav1, kind: free}",
                           "{x_m: 1, y_m: 1}", "[1, 2]", "1"])
        key = rnd.choice(["obstacles:\n  boxes", "targets", "events", "uavs", "area:\n  polygon", "junk"])
        n = rnd.choice([10, 1_001, 2_001, 12_000])  # 12,000 boxes pass the node cap
        lines.append(f"{key}: [" + ", ".join([item] * n) + "]\n")
    elif kind == "alias":
        levels, width = rnd.randint(1, 12), rnd.randint(1, 10)
        bomb = ["a0: &a0 [x, x]\n"] + [f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * width) + "]\n"
                                       for k in range(1, levels)]
        if rnd.randint(0, 1):
            bomb.append("self: &s [*s]\n" if rnd.randint(0, 1) else "grid: &g {spacing_m: *g}\n")
        lines[i:i] = bomb
    elif kind == "nesting":
        depth = rnd.choice([5, 31, 33, 500, 5_000])
        opener, closer = rnd.choice([("[", "]"), ("{a: ", "}")])
        key = lines[_value_line(lines, rnd)].partition(":")[0]
        lines.append(f"{key.strip() or 'x'}: " + opener * depth + "1" + closer * rnd.choice([0, depth]) + "\n")
    elif kind == "control":
        line = lines[i]
        at = rnd.randint(0, len(line))
        lines[i] = line[:at] + rnd.choice(CONTROL) + line[at:]
    elif kind == "truncate":
        joined = "".join(lines)
        return joined[:rnd.randint(0, len(joined))]
    return "".join(lines)


def check(text: str) -> str:
    """The invariant; returns "ok" or "refused" for the tally."""
    composed: list[int] = []
    real_load, real_build = yamlsafe.load_yaml, world.build_map_graph

    def counting_load(t: str, f: str) -> yamlsafe.LoadedYaml:
        loaded = real_load(t, f)
        composed.append(loaded.n_nodes)
        return loaded

    def bounded_build(area: Any, spacing_m: float, base: Any, boxes: Sequence[Any], model: Any,
                      polygons: Sequence[Any] = ()) -> Any:
        graph = real_build(area, spacing_m, base, boxes, model, polygons)
        assert graph.n_nodes <= world.MAX_GRID_NODES and graph.n_edges <= 2 * world.MAX_GRID_EDGES
        work = len(boxes) + sum(len(p.vertices) for p in polygons)  # a polygon costs a box per vertex
        assert graph.n_edges * work <= 2 * world.MAX_LINK_BOX_CHECKS  # directed: two per link
        return graph

    with mock.patch("swarmctl.mission.model.load_yaml", counting_load), \
            mock.patch.object(world, "build_map_graph", bounded_build):
        try:
            world.parse_world(text, "f.yaml")
            outcome = "ok"
        except MissionError as exc:
            n_lines = yamlsafe.yaml_line_count(text)
            assert exc.problems
            for p in exc.problems:
                assert 1 <= p.line <= n_lines, (p, n_lines)
                assert p.path and p.message.strip() and "\n" not in p.message, p
            outcome = "refused"
    assert all(n <= yamlsafe.MAX_NODES for n in composed), composed
    assert len(text.encode("utf-8", "surrogatepass")) <= yamlsafe.MAX_FILE_BYTES or not composed
    return outcome


class _Draw:
    def __init__(self, data: st.DataObject):
        self.data = data

    def randint(self, a: int, b: int) -> int:
        return self.data.draw(st.integers(a, b))

    def choice(self, seq: Sequence[Any]) -> Any:
        return self.data.draw(st.sampled_from(list(seq)))


# ~200 examples, each at most a few tenths of a second: the caps bound the slowest (a 60,000-item
# list refused at the node cap); derandomized so CI runs the same inputs every time.
@settings(max_examples=200, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_mutated_missions_give_a_world_or_located_problems(data):
    rnd = _Draw(data)
    text = rnd.choice(SOURCES)
    for _ in range(rnd.randint(1, 3)):
        text = mutate(text, rnd.choice(CLASSES), rnd)
    check(text)


def tally(per_class: int = 200, seed: int = 0) -> dict[str, Counter[str]]:
    """Outcomes per mutation class (one mutation each), for RELIABILITY.md:
    python3 -c "from tests.test_fuzz_missions import tally; print(tally())" """
    rnd = random.Random(seed)
    out: dict[str, Counter[str]] = {}
    for kind in CLASSES:
        out[kind] = Counter(check(mutate(rnd.choice(SOURCES), kind, rnd)) for _ in range(per_class))
    return out
