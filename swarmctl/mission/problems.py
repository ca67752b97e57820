"""Problems in a mission file, each tied to the line where its field is written.

`MissionError` carries one `MissionProblem` per problem, printed as `FILE:LINE: field.path: what
is wrong (what is allowed)`. The line map comes from PyYAML's node tree, so a problem found by
any later check (the schema, the cross checks, the map) still names the right line.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import yaml

from ..errors import ExitCode, SwarmctlError

__all__ = ["Loc", "LineMap", "Problem", "MissionProblem", "MissionError", "line_map", "line_for", "dotted",
           "mission_error"]

Loc = tuple[Any, ...]  # a field path: ("uavs", 2, "sysid")
LineMap = Mapping[Loc, int]  # field path -> line of the file where it is written
Problem = tuple[Loc, str]  # (field path, "what is wrong (what is allowed)")


@dataclass(frozen=True)
class MissionProblem:
    file: str
    line: int
    path: str
    message: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}: {self.path}: {self.message}"


class MissionError(SwarmctlError):
    """A mission file that cannot be used; `problems` holds one entry per problem (each names
    its file and line: printed bare)."""

    exit_code = ExitCode.INPUT
    prefixed = False

    def __init__(self, problems: list[MissionProblem]):
        self.problems = problems
        super().__init__("\n".join(str(p) for p in problems))


def line_map(node: yaml.Node, path: tuple[Any, ...], out: dict[tuple[Any, ...], int],
              duplicates: list[tuple[tuple[Any, ...], int]]) -> None:
    out[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        seen: set[Any] = set()
        for key_node, value_node in node.value:
            # a list or mapping as a key cannot be hashed (construction then refuses it)
            key = (key_node.value if isinstance(key_node, yaml.ScalarNode)
                   else f"<key at line {key_node.start_mark.line + 1}>")
            # PyYAML keeps the last of two equal keys without a word; a silently dropped
            # setting is worse than an error
            if key in seen:
                duplicates.append((path + (key,), key_node.start_mark.line + 1))
                continue
            seen.add(key)
            out[path + (key,)] = key_node.start_mark.line + 1
            line_map(value_node, path + (key,), out, duplicates)
            # the key's own line wins for the key path (a value may start on the next line)
            out[path + (key,)] = key_node.start_mark.line + 1
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            line_map(item, path + (i,), out, duplicates)


def line_for(lines: LineMap, loc: Loc) -> int:
    for cut in range(len(loc), -1, -1):
        if loc[:cut] in lines:
            return lines[loc[:cut]]
    return 1


def dotted(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


def mission_error(file: str, lines: LineMap, problems: Sequence[Problem]) -> MissionError:
    """One MissionError for checks run on a parsed mission: each problem gets its field's line."""
    return MissionError([MissionProblem(file, line_for(lines, loc), dotted(loc), msg) for loc, msg in problems])
