"""Reading a mission file's YAML with bounded time and memory, whatever the text holds.

PyYAML alone is not safe for untrusted text: an alias bomb (a few hundred bytes whose aliases
expand to billions of nodes) costs nothing to compose, since an alias is a shared node, but
everything that walks the result afterwards (the line map, pydantic) walks it expanded; an
alias inside its own anchor (`&a [*a]`) makes a cyclic structure that recurses forever; and
a few thousand nested brackets exhaust Python's recursion limit in the composer. So, before any
of that runs:

- the text is at most MAX_FILE_BYTES (read_mission_text never reads more than that);
- a character YAML does not allow (NUL, other control characters) is reported at its own line,
  one line per problem, instead of PyYAML's two-line message on line 1;
- the composer counts every node as it is built, an alias counting as the size of what it
  refers to, and stops at MAX_NODES; it stops at MAX_DEPTH levels of nesting; and it refuses
  an alias used inside its own anchor. Aliases are otherwise allowed (merge keys `<<: *a` are
  handy for UAV lists), since their expanded size is what is bounded. libyaml's scanner reads a
  flow collection ahead of the events, so since PyYAML 6.0.5 its own cap (1,000 levels) can
  stop the text first; that is reported as the same MAX_DEPTH line, at the same place.

libyaml (when PyYAML has it) produces the events, which is several times faster; composing
stays in Python so that the counts above are kept while the tree is built.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import yaml
from yaml.composer import Composer
from yaml.constructor import ConstructorError, SafeConstructor
from yaml.events import AliasEvent, CollectionEndEvent, CollectionStartEvent, ScalarEvent
from yaml.nodes import Node
from yaml.parser import Parser
from yaml.reader import Reader
from yaml.resolver import Resolver
from yaml.scanner import Scanner

from .problems import Loc, MissionError, MissionProblem, dotted, line_map

__all__ = ["MAX_FILE_BYTES", "MAX_DEPTH", "MAX_NODES", "LoadedYaml", "load_yaml", "yaml_line_count"]

# A mission is a few kB; the list caps in mission.py (boxes, targets, events, ...) all fit in
# well under this. 1 MiB of YAML composes in about a second.
MAX_FILE_BYTES = 1_048_576
# The deepest a mission goes is 5 (sitl.faults[i].kind, area.polygon[i][0]); the rest is margin.
MAX_DEPTH = 32
# Every node of the document, aliases expanded. The largest mission the list caps allow has
# about 60,000; validating 100,000 nodes takes well under a second.
MAX_NODES = 100_000
# Problems of one kind reported per file (a binary file would otherwise print thousands).
_MAX_REPORTED = 10

# The characters the YAML reader refuses (PyYAML's own set), plus a byte-order mark after the
# start of the text, which libyaml refuses too.
_BAD_CHAR = re.compile(Reader.NON_PRINTABLE.pattern + "|(?<!^)\ufeff")
# What YAML counts as a line break (so that our line numbers agree with the parser's marks).
_BREAK = re.compile("\r\n|[\n\r\x85\u2028\u2029]")


def yaml_line_count(text: str) -> int:
    """Lines of `text` as YAML numbers them: one more than its line breaks."""
    return len(_BREAK.findall(text)) + 1


class _Limit(Exception):
    """A size limit hit while composing: (line, message) for one MissionProblem."""

    def __init__(self, line: int, message: str):
        super().__init__(message)
        self.line, self.message = line, message


class _BoundedComposer(Composer):
    """PyYAML's composer, counting nodes (aliases expanded) and depth as it goes."""

    if TYPE_CHECKING:  # the event source (libyaml's or PyYAML's parser) is the mixin beside this one
        def check_event(self, *choices: Any) -> bool: ...
        def peek_event(self) -> Any: ...

    def __init__(self) -> None:
        super().__init__()
        self._total = 0
        self._depth = 0
        self._sizes: dict[int, int] = {}  # id(node) -> its expanded size, once it is complete

    def _count(self, n: int, line: int) -> None:
        self._total += n
        if self._total > MAX_NODES:
            raise _Limit(line, f"more than {MAX_NODES} YAML values, aliases expanded "
                               f"(at most {MAX_NODES}; a mission needs a few hundred)")

    def compose_node(self, parent: Node | None, index: Any) -> Node | None:
        if self.check_event(AliasEvent):
            event = self.peek_event()
            line = event.start_mark.line + 1
            target = self.anchors.get(event.anchor)
            if target is not None:
                size = self._sizes.get(id(target))
                if size is None:  # the anchored node is still being composed: it would contain itself
                    raise _Limit(line, f"alias *{event.anchor} is used inside its own anchor "
                                       "(an alias may only repeat a finished value)")
                self._count(size, line)
            return super().compose_node(parent, index)  # PyYAML reports an undefined alias
        line = self.peek_event().start_mark.line + 1
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise _Limit(line, _too_deep())
        before = self._total
        self._count(1, line)
        node = super().compose_node(parent, index)
        self._depth -= 1
        self._sizes[id(node)] = self._total - before
        return node


def _too_deep() -> str:
    return f"nested more than {MAX_DEPTH} levels deep (at most {MAX_DEPTH})"


def _is_nesting_limit(exc: yaml.YAMLError) -> bool:
    """libyaml's own nesting cap (PyYAML >= 6.0.5 bundles a libyaml that stops at 1,000 levels in
    its scanner, which reads a flow collection ahead of the events the composer counts)."""
    return "maximum nesting depth" in (getattr(exc, "problem", None) or "")


def _depth_line(text: str) -> int | None:
    """The line of the first value deeper than MAX_DEPTH (the composer's count: a value one level
    below the collections around it), read by PyYAML's pure-Python parser, which has no nesting
    cap of its own, keeps its states on a stack rather than recursing, and stops reading there.
    None when the text has a YAML error before it goes that deep."""
    depth = 0
    try:
        for event in yaml.parse(text, Loader=yaml.SafeLoader):
            if isinstance(event, (CollectionStartEvent, ScalarEvent)) and depth + 1 > MAX_DEPTH:
                return event.start_mark.line + 1 if event.start_mark is not None else None
            if isinstance(event, CollectionStartEvent):
                depth += 1
            elif isinstance(event, CollectionEndEvent):
                depth -= 1
    except yaml.YAMLError:
        return None
    return None


class _Constructing(SafeConstructor):
    def construct_object(self, node: Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep)
        except (ValueError, OverflowError) as exc:
            # e.g. `2001-13-45` (a timestamp with month 13) or an integer of 5,000 digits:
            # PyYAML lets Python's own error through, without the position
            text = node.value if isinstance(node.value, str) else ""
            raise ConstructorError(None, None, f"cannot read {text[:40]!r}: {exc}", node.start_mark) from None


if yaml.__with_libyaml__:
    from yaml._yaml import CParser

    class _Loader(_BoundedComposer, CParser, _Constructing, Resolver):
        def __init__(self, text: str):
            CParser.__init__(self, text)
            _BoundedComposer.__init__(self)
            _Constructing.__init__(self)
            Resolver.__init__(self)
else:  # pragma: no cover - PyYAML built without libyaml

    class _Loader(_BoundedComposer, Reader, Scanner, Parser, _Constructing, Resolver):  # type: ignore[no-redef]
        def __init__(self, text: str):
            Reader.__init__(self, text)
            Scanner.__init__(self)
            Parser.__init__(self)
            _BoundedComposer.__init__(self)
            _Constructing.__init__(self)
            Resolver.__init__(self)


@dataclass(frozen=True)
class LoadedYaml:
    data: Any  # the document as Python values
    lines: dict[Loc, int]  # field path -> line
    n_nodes: int  # YAML values composed, aliases expanded (<= MAX_NODES)


def _problem(file: str, line: int, message: str, path: str = "(yaml)") -> MissionError:
    return MissionError([MissionProblem(file, line, path, message)])


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _char_problems(text: str, file: str) -> list[MissionProblem]:
    problems: list[MissionProblem] = []
    last_line = 0
    for match in _BAD_CHAR.finditer(text):
        line = len(_BREAK.findall(text, 0, match.start())) + 1
        if line == last_line:
            continue  # one problem per line
        last_line = line
        column = match.start() - max(text.rfind(ch, 0, match.start()) for ch in "\n\r\x85\u2028\u2029")
        problems.append(MissionProblem(
            file, line, "(yaml)",
            f"character U+{ord(match.group()):04X} at column {column} is not allowed in YAML "
            "(printable text; tab and line breaks are the only control characters)"))
        if len(problems) == _MAX_REPORTED:
            break
    return problems


def load_yaml(text: str, file: str) -> LoadedYaml:
    """The document in `text` with its line map, or MissionError (one line per problem) when the
    text is too large, not YAML, has duplicate keys or passes a limit above."""
    if len(text) > MAX_FILE_BYTES or len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        raise _problem(file, 1, f"the file is larger than {MAX_FILE_BYTES} bytes (at most {MAX_FILE_BYTES} bytes)",
                       "(file)")
    bad = _char_problems(text, file)
    if bad:
        raise MissionError(bad)
    loader = _Loader(text)
    try:
        try:
            root = loader.get_single_node()
        except _Limit as exc:
            raise _problem(file, exc.line, exc.message) from None
        except yaml.YAMLError as exc:
            if _is_nesting_limit(exc):  # the product's own line, at the level where it is passed
                raise _problem(file, _depth_line(text) or _mark_line(exc, text), _too_deep()) from None
            raise _yaml_error(file, exc, text) from None
        if root is None:
            raise _problem(file, 1, "the file is empty (a YAML mapping of sections)", "(top level)")
        lines: dict[Loc, int] = {}
        duplicates: list[tuple[Loc, int]] = []
        # before construction: PyYAML's merge keys rewrite the mapping nodes while constructing
        line_map(root, (), lines, duplicates)
        if duplicates:
            raise MissionError([MissionProblem(file, line, dotted(loc), "duplicate key (each key once)")
                                for loc, line in duplicates[:_MAX_REPORTED]])
        try:
            data = loader.construct_document(root)
        except yaml.YAMLError as exc:
            raise _yaml_error(file, exc, text) from None
        return LoadedYaml(data, lines, loader._total)
    finally:
        loader.dispose()


def _mark_line(exc: yaml.YAMLError, text: str) -> int:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    # libyaml puts "end of stream" one line past a last line without a line break: that is
    # still the last line of the file
    return min(mark.line + 1, yaml_line_count(text)) if mark is not None else 1


def _yaml_error(file: str, exc: yaml.YAMLError, text: str) -> MissionError:
    problem = getattr(exc, "problem", None) or str(exc)
    return _problem(file, _mark_line(exc, text), f"{_one_line(problem)} (valid YAML)")
