"""The command-line reference as Markdown, from the argparse parser itself: every subcommand's
`--help` text as the program prints it, so the page cannot say an option the code lacks."""

from __future__ import annotations

import argparse
import os
from collections.abc import Iterator
from contextlib import contextmanager

# argparse wraps help to the terminal's width; a fixed one makes the page the same on any machine
WIDTH_COLUMNS = "100"


@contextmanager
def _columns(width: str) -> Iterator[None]:
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = width
    try:
        yield
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old


def subcommands(parser: argparse.ArgumentParser) -> Iterator[tuple[str, argparse.ArgumentParser, str]]:
    """(prog, parser, one-line help) of every subcommand and sub-subcommand, in the order `--help`
    lists them."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            for name, sub in action.choices.items():
                yield sub.prog, sub, helps.get(name, "")
                yield from subcommands(sub)


def cli_reference(parser: argparse.ArgumentParser, source: str) -> str:
    with _columns(WIDTH_COLUMNS):
        lines = [
            "# Command-line reference",
            "",
            f"Generated when the site is built, from the argparse parser (`{source}`): each",
            "section is what that command's `--help` prints. A mistyped subcommand or option gets",
            "`did you mean ...?`; the exit codes are in the first section.",
            "",
            f"## `{parser.prog}`",
            "",
            "```text",
            parser.format_help().rstrip(),
            "```",
        ]
        for prog, sub, summary in subcommands(parser):
            lines += ["", f"## `{prog}`", ""]
            if summary:
                lines += [summary, ""]
            lines += ["```text", sub.format_help().rstrip(), "```"]
    return "\n".join(lines) + "\n"
