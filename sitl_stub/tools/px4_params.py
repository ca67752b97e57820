"""Read PX4's own parameter definitions from a PX4-Autopilot checkout and print what a SITL
gz_x500 vehicle (SYS_AUTOSTART 4001) reports: name, type, default, min, max, as JSON lines, or
write them as the stub's parameter data file.

    python -m sitl_stub.tools.px4_params /path/to/PX4-Autopilot [NAME_GLOB ...] > params.jsonl
    python -m sitl_stub.tools.px4_params --data /path/to/PX4-Autopilot PX4_COMMIT

Sources, as PX4's build reads them (src/lib/parameters/CMakeLists.txt, px4params/srcscanner.py):
every `*.yaml` with a `parameters:` list (`module.yaml`, `*_params.yaml`; `${i}` names expanded
over `num_instances` from `instance_start`, a list default taken per instance) and every
`PARAM_DEFINE_FLOAT / _INT32` in `*.c` / `*.h` files (`@min` / `@max` from the comment above
it), each directory on its own. The JSON-lines output reads all of src/; the data file only the
directories of a SITL gz_x500 (`sitl_scope`: what the px4_sitl board builds and its multicopter
start-up scripts start, as PX4 lists only the parameters its running modules use). Then the SITL
start-up scripts' literal `param set-default` / `param set` lines, in the order the vehicle runs
them (`SITL_SCRIPTS`), the last one winning. It copies no PX4 code: it parses PX4's files.
"""

from __future__ import annotations

import fnmatch
import gzip
import json
import re
import sys
from collections.abc import Iterable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import yaml

_ROMFS = "ROMFS/px4fmu_common/"
# The order a gz_x500 vehicle runs them: rcS's own defaults, then the airframe (which sources
# rc.mc_defaults first), the simulator's, the multicopter apps', MAVLink's and the logger's.
SITL_SCRIPTS = tuple(_ROMFS + s for s in (
    "init.d-posix/rcS",
    "init.d/rc.mc_defaults",
    "init.d-posix/airframes/4001_gz_x500",
    "init.d-posix/px4-rc.simulator",
    "init.d-posix/px4-rc.gzsim",
    "init.d/rc.vehicle_setup",
    "init.d/rc.mc_apps",
    "init.d-posix/px4-rc.mavlink",
    "init.d/rc.logging",
))
SITL_STARTUP = SITL_SCRIPTS
SITL_AIRFRAME_ID = 4001.0
SITL_BOARD = "boards/px4/sitl/default.px4board"
_KCONFIG_SYMBOL = re.compile(r"\s*(?:menu)?config\s+(\w+)")
_KCONFIG_SELECT = re.compile(r"\s*select\s+(\w+)")
_ADD_MODULE_MAIN = re.compile(r"px4_add_module\s*\((?:(?!\)).)*?\bMAIN\s+(\w+)", re.S)
_ADD_LIBRARY = re.compile(r"px4_add_library\s*\(\s*([\w-]+)")
# px4_add_module links these into every module (cmake/px4_add_module.cmake).
_LINKED_BY_EVERY_MODULE = ("systemlib", "perf")
_START = re.compile(r"\b(\w+)\s+start\b")
_C_DEFINE = re.compile(r"/\*\*(?P<doc>(?:(?!\*/).)*)\*/\s*PARAM_DEFINE_(?P<kind>FLOAT|INT32)\(\s*(?P<name>\w+)\s*,"
                       r"\s*(?P<default>[^)]+?)\s*\)", re.S)
# `param set-default [-s] NAME VALUE`, and the `param set NAME VALUE` lines rcS runs on a first
# boot (CAL_ACC0_ID 1310988, ...): a fresh SITL instance reports those values too.
_SET_DEFAULT = re.compile(r"^\s*param\s+set(?:-default)?\s+(?:-s\s+)?(\w+)\s+(\S+)")
_RESET_ALL = re.compile(r"^\s*param\s+reset_all\b(.*)")
_INT_TYPES = ("int32", "enum", "boolean", "bitmask")


@dataclass(frozen=True)
class Px4Param:
    name: str
    type: str  # "INT32" or "REAL32", as MAVLink names them
    default: float
    min: float | None = None
    max: float | None = None


def _number(text: Any) -> float:
    return float(str(text).rstrip("fF")) if not isinstance(text, bool) else float(text)


def from_yaml(data: dict[str, Any]) -> Iterator[Px4Param]:
    for group in data.get("parameters") or []:
        for raw_name, d in (group.get("definitions") or {}).items():
            count, start = int(d.get("num_instances", 1)), int(d.get("instance_start", 0))
            kind = "INT32" if d.get("type") in _INT_TYPES else "REAL32"
            for k in range(count):
                i = start + k
                default = d.get("default", 0)
                if isinstance(default, list):
                    default = default[k] if k < len(default) else default[-1]
                name = raw_name.replace("${i}", str(i))
                lo, hi = _yaml_range(d)
                yield Px4Param(name, kind, _number(default), lo, hi)


def _yaml_range(d: dict[str, Any]) -> tuple[float | None, float | None]:
    """min / max as defined; an enum without them spans its values, a boolean 0..1."""
    lo = _number(d["min"]) if "min" in d else None
    hi = _number(d["max"]) if "max" in d else None
    values = d.get("values")
    if d.get("type") == "enum" and isinstance(values, dict) and values:
        keys = [_number(k) for k in values]
        lo = min(keys) if lo is None else lo
        hi = max(keys) if hi is None else hi
    if d.get("type") == "boolean":
        lo, hi = (0.0 if lo is None else lo), (1.0 if hi is None else hi)
    return lo, hi


def from_c(text: str) -> Iterator[Px4Param]:
    for m in _C_DEFINE.finditer(text):
        doc = m.group("doc")
        lo = re.search(r"@min\s+(\S+)", doc)
        hi = re.search(r"@max\s+(\S+)", doc)
        yield Px4Param(m.group("name"), "REAL32" if m.group("kind") == "FLOAT" else "INT32",
                       _number(m.group("default")), _number(lo.group(1)) if lo else None,
                       _number(hi.group(1)) if hi else None)


def sitl_overrides(texts: Iterable[str]) -> dict[str, float]:
    """The literal values the scripts set, in order; rcS's `param reset_all KEEP...` (a first
    boot of an airframe) drops what was set before it except the names its globs keep."""
    out: dict[str, float] = {}
    for text in texts:
        for line in text.splitlines():
            if m := _RESET_ALL.match(line):
                keep = m.group(1).split()
                out = {n: v for n, v in out.items() if any(fnmatch.fnmatchcase(n, g) for g in keep)}
            elif m := _SET_DEFAULT.match(line):
                try:
                    out[m.group(1)] = _number(m.group(2))
                except ValueError:
                    continue  # a shell variable ($...): not a literal default
    return out


def _kconfig_dirs(root: Path) -> tuple[dict[str, Path], dict[str, list[str]]]:
    """Each Kconfig symbol's directory and what it `select`s."""
    where: dict[str, Path] = {}
    selects: dict[str, list[str]] = {}
    for path in (root / "src").rglob("Kconfig"):
        symbol = None
        for line in path.read_text(errors="replace").splitlines():
            if m := _KCONFIG_SYMBOL.match(line):
                symbol = m.group(1)
                where.setdefault(symbol, path.parent)
            elif (m := _KCONFIG_SELECT.match(line)) and symbol:
                selects.setdefault(symbol, []).append(m.group(1))
    return where, selects


def board_symbols(root: Path, board: str = SITL_BOARD) -> set[str]:
    """The board's CONFIG_*=y symbols with what they select, transitively."""
    on = set(re.findall(r"^CONFIG_(\w+)=y", (root / board).read_text(), re.M))
    _, selects = _kconfig_dirs(root)
    todo = list(on)
    while todo:
        for picked in selects.get(todo.pop(), []):
            if picked not in on:
                on.add(picked)
                todo.append(picked)
    return on


def started_modules(root: Path) -> set[str]:
    """Every `NAME start` the SITL multicopter start-up scripts contain (branches not evaluated)."""
    names: set[str] = set()
    for script in SITL_STARTUP:
        path = root / script
        if path.exists():
            for line in path.read_text().splitlines():
                if not line.lstrip().startswith("#"):
                    names.update(_START.findall(line))
    return names


def sitl_scope(root: Path) -> list[Path]:
    """The directories whose parameters a SITL gz_x500 vehicle has: the modules the px4_sitl
    board builds (Kconfig) and its multicopter start-up scripts start, their sub-libraries, and
    the libraries (src/lib) their CMakeLists name, transitively."""
    where, _ = _kconfig_dirs(root)
    built = {where[s] for s in board_symbols(root) if s in where}
    started = started_modules(root)
    libs: dict[str, Path] = {}
    mains: dict[Path, str] = {}
    for cmake in (root / "src").rglob("CMakeLists.txt"):
        text = cmake.read_text(errors="replace")
        if m := _ADD_MODULE_MAIN.search(text):
            mains[cmake.parent] = m.group(1)
        for lib in _ADD_LIBRARY.findall(text):
            libs.setdefault(lib, cmake.parent)
    kept = [d for d, main in mains.items() if d in built and main in started]
    scope: set[Path] = set()
    for module in kept:
        scope.update(c.parent for c in module.rglob("CMakeLists.txt"))
    todo = list(scope)
    while todo:
        words = set(re.findall(r"[\w-]+", (todo.pop() / "CMakeLists.txt").read_text(errors="replace")))
        words.update(_LINKED_BY_EVERY_MODULE)
        for lib in words & libs.keys():
            d = libs[lib]
            if d not in scope and not (d in mains and d not in kept):
                scope.add(d)
                todo.append(d)
    return sorted(scope)


def read_tree(root: Path, scope: Iterable[Path] | None = None) -> dict[str, Px4Param]:
    """Every parameter under src/ (or only those of `scope`'s directories, each on its own, as
    PX4's srcscanner reads a module path) with the SITL start-up scripts' defaults applied."""
    dirs = list(scope) if scope is not None else None
    yamls = sorted((root / "src").rglob("*.yaml")) if dirs is None else sorted(
        p for d in dirs for p in d.glob("*.yaml"))
    sources = sorted((root / "src").rglob("*.c")) if dirs is None else sorted(
        p for d in dirs for p in (*d.glob("*.c"), *d.glob("*.h")))
    params: dict[str, Px4Param] = {}
    for path in yamls:
        try:
            data = yaml.safe_load(path.read_text())
        except yaml.YAMLError:
            continue
        if isinstance(data, dict) and "parameters" in data:
            params.update((p.name, p) for p in from_yaml(data))
    for path in sources:
        text = path.read_text(errors="replace")
        if "PARAM_DEFINE_" in text:
            params.update((p.name, p) for p in from_c(text))
    scripts = [(root / s).read_text() for s in SITL_SCRIPTS if (root / s).exists()]
    # rcS sets SYS_AUTOSTART from the airframe file's number ($SYS_AUTOSTART, not a literal).
    for name, value in {**sitl_overrides(scripts), "SYS_AUTOSTART": SITL_AIRFRAME_ID}.items():
        if name in params:
            p = params[name]
            params[name] = Px4Param(p.name, p.type, value, p.min, p.max)
    return params


DATA_FILE = Path(__file__).resolve().parent.parent / "vehicle" / "px4_sitl_params.json.gz"
REGENERATE = ("python -m sitl_stub.tools.px4_params --data PX4_AUTOPILOT_DIR PX4_COMMIT"
              "  # writes sitl_stub/vehicle/px4_sitl_params.json.gz")


def write_data(root: Path, commit: str, out: Path = DATA_FILE) -> int:
    """The parameters of a SITL gz_x500 vehicle (sitl_scope), name-sorted as PX4 indexes them,
    gzip'd JSON with the PX4 commit they were read from; the stub's param table loads it."""
    params = read_tree(root, sitl_scope(root))
    doc = {
        "px4_commit": commit,
        "airframe": "4001_gz_x500",
        "board": SITL_BOARD,
        "regenerate": REGENERATE,
        "columns": ["name", "type", "default", "min", "max"],
        "params": [[p.name, p.type, p.default, p.min, p.max] for _, p in sorted(params.items())],
    }
    out.write_bytes(gzip.compress(json.dumps(doc, separators=(",", ":")).encode(), mtime=0))
    return len(params)


def main(argv: list[str]) -> int:
    if len(argv) == 3 and argv[0] == "--data" and (Path(argv[1]) / "src").is_dir():
        print(f"{write_data(Path(argv[1]), argv[2])} parameters -> {DATA_FILE}", file=sys.stderr)
        return 0
    if not argv or not (Path(argv[0]) / "src").is_dir():
        print("usage: python -m sitl_stub.tools.px4_params PX4_AUTOPILOT_DIR [NAME_GLOB ...]"
              " (the directory must hold PX4's src/)\n       " + REGENERATE, file=sys.stderr)
        return 2
    globs = argv[1:] or ["*"]
    for name, p in sorted(read_tree(Path(argv[0])).items()):
        if any(fnmatch.fnmatchcase(name, g) for g in globs):
            print(json.dumps(asdict(p)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
