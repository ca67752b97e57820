"""Read PX4's own parameter definitions from a PX4-Autopilot checkout and print what a SITL
gz_x500 vehicle (SYS_AUTOSTART 4001) reports: name, type, default, min, max, as JSON lines.

    python -m sitl_stub.tools.px4_params /path/to/PX4-Autopilot [NAME_GLOB ...] > params.jsonl

Sources, as PX4's build reads them (Tools/px4params): every `*.yaml` with a `parameters:` list
(`module.yaml`, `*_params.yaml`; `${i}` names expanded over `num_instances` from
`instance_start`, a list default taken per instance) and every `PARAM_DEFINE_FLOAT / _INT32` in
`*.c` files (`@min` / `@max` from the comment above it); then the SITL start-up scripts'
`param set-default NAME VALUE` lines, in the order the vehicle runs them (init.d-posix/rcS,
init.d/rc.mc_defaults, the 4001_gz_x500 airframe), the last one winning. The stub's table
(`param_table.py`) is checked against such values in tests/stub/test_param_defaults.py; this tool
is how a new PX4 release's values are read. It copies no PX4 code: it parses PX4's files.
"""

from __future__ import annotations

import fnmatch
import json
import re
import sys
from collections.abc import Iterable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import yaml

SITL_SCRIPTS = (
    "ROMFS/px4fmu_common/init.d-posix/rcS",
    "ROMFS/px4fmu_common/init.d/rc.mc_defaults",
    "ROMFS/px4fmu_common/init.d-posix/airframes/4001_gz_x500",
)
_C_DEFINE = re.compile(r"/\*\*(?P<doc>(?:(?!\*/).)*)\*/\s*PARAM_DEFINE_(?P<kind>FLOAT|INT32)\(\s*(?P<name>\w+)\s*,"
                       r"\s*(?P<default>[^)]+?)\s*\)", re.S)
_SET_DEFAULT = re.compile(r"^\s*param\s+set-default\s+(\w+)\s+(\S+)", re.M)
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
                yield Px4Param(name, kind, _number(default),
                               _number(d["min"]) if "min" in d else None, _number(d["max"]) if "max" in d else None)


def from_c(text: str) -> Iterator[Px4Param]:
    for m in _C_DEFINE.finditer(text):
        doc = m.group("doc")
        lo = re.search(r"@min\s+(\S+)", doc)
        hi = re.search(r"@max\s+(\S+)", doc)
        yield Px4Param(m.group("name"), "REAL32" if m.group("kind") == "FLOAT" else "INT32",
                       _number(m.group("default")), _number(lo.group(1)) if lo else None,
                       _number(hi.group(1)) if hi else None)


def sitl_overrides(texts: Iterable[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for text in texts:
        for name, value in _SET_DEFAULT.findall(text):
            try:
                out[name] = _number(value)
            except ValueError:
                continue  # a shell variable ($...): not a literal default
    return out


def read_tree(root: Path) -> dict[str, Px4Param]:
    params: dict[str, Px4Param] = {}
    for path in sorted((root / "src").rglob("*.yaml")):
        try:
            data = yaml.safe_load(path.read_text())
        except yaml.YAMLError:
            continue
        if isinstance(data, dict) and "parameters" in data:
            params.update((p.name, p) for p in from_yaml(data))
    for path in sorted((root / "src").rglob("*.c")):
        text = path.read_text(errors="replace")
        if "PARAM_DEFINE_" in text:
            params.update((p.name, p) for p in from_c(text))
    scripts = [(root / s).read_text() for s in SITL_SCRIPTS if (root / s).exists()]
    for name, value in sitl_overrides(scripts).items():
        if name in params:
            p = params[name]
            params[name] = Px4Param(p.name, p.type, value, p.min, p.max)
    return params


def main(argv: list[str]) -> int:
    if not argv or not (Path(argv[0]) / "src").is_dir():
        print("usage: python -m sitl_stub.tools.px4_params PX4_AUTOPILOT_DIR [NAME_GLOB ...]"
              " (the directory must hold PX4's src/)", file=sys.stderr)
        return 2
    globs = argv[1:] or ["*"]
    for name, p in sorted(read_tree(Path(argv[0])).items()):
        if any(fnmatch.fnmatchcase(name, g) for g in globs):
            print(json.dumps(asdict(p)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
