"""The docs site's build hook (mkdocs.yml, `hooks:`): fills the pages whose first line is a marker.

    <!-- generated: mission-reference -->   the mission file reference, from the pydantic models
    <!-- generated: cli-reference -->       the command-line reference, from the argparse parser
    <!-- include: BENCHMARKS.md -->         a file kept elsewhere in the repository, links fixed

The committed pages hold only the marker and a line for readers of the repository, so nothing
generated or copied is committed, and nothing can drift from the code or from the file it shows.
This is the one module of the docs that imports swarmctl: a module that moves is fixed here.
"""

from __future__ import annotations

import posixpath
import re
from pathlib import Path
from typing import Any

import yaml
from mkdocs.exceptions import PluginError
from reference_cli import cli_reference
from reference_mission import ReferenceError, mission_reference

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
MEANINGS = DOCS / "mission_fields.yaml"
# repository files shown as pages of the site: the page's name for each
INCLUDED = {"BENCHMARKS.md": "benchmarks.md", "RELIABILITY.md": "reliability.md",
            "sitl_stub/README.md": "sitl-stub.md"}
MARKER = re.compile(r"\A<!-- (generated|include): (\S+) -->\n")
LINK = re.compile(r"(?<!!)\[([^\]]*)\]\(([^)\s]+)\)")


def mission_page() -> str:
    from swarmctl.mission import Mission

    meanings = yaml.safe_load(MEANINGS.read_text(encoding="utf-8"))
    try:
        return mission_reference(Mission.model_json_schema(), meanings, "swarmctl.mission.Mission")
    except ReferenceError as exc:  # one line for the reader of the build, not a traceback
        raise PluginError(str(exc)) from None


def cli_page() -> str:
    from swarmctl.cli.app import _parser

    return cli_reference(_parser(), "swarmctl.cli.app")


GENERATED = {"mission-reference": mission_page, "cli-reference": cli_page}


def site_link(target: str, source: str) -> str | None:
    """Where a link in the repository file `source` points on the site (a page, with its anchor),
    or None when it points at a file the site does not have (code, data)."""
    if "://" in target or target.startswith(("#", "mailto:")):
        return target
    path, _, fragment = target.partition("#")
    repo_path = posixpath.normpath(posixpath.join(posixpath.dirname(source), path))
    if repo_path in INCLUDED:
        page = INCLUDED[repo_path]
    elif repo_path == "README.md":  # the front door is not on the site: its home page is
        page = "index.md"
    elif repo_path.startswith("docs/") and repo_path.endswith(".md"):
        page = repo_path.removeprefix("docs/")
    else:
        return None
    return page + (f"#{fragment}" if fragment else "")


def included(source: str) -> str:
    """The repository file's text with its links pointed at the site; a link to a file the site
    does not have becomes its repository path in code (the site never links into the code)."""
    text = (REPO / source).read_text(encoding="utf-8")

    def relink(m: re.Match[str]) -> str:
        label, target = m.group(1), m.group(2)
        where = site_link(target, source)
        if where is not None:
            return f"[{label}]({where})"
        path = posixpath.normpath(posixpath.join(posixpath.dirname(source), target.partition("#")[0]))
        return f"`{path}`" if label.strip("`") == path else f"{label} (`{path}`)"

    return LINK.sub(relink, text)


def fill(markdown: str) -> str:
    """A page's Markdown with its marker filled in (a page without a marker as it is)."""
    m = MARKER.match(markdown)
    if m is None:
        return markdown
    kind, name = m.groups()
    if kind == "generated":
        return GENERATED[name]()
    return included(name)


def on_page_markdown(markdown: str, **_: Any) -> str:
    return fill(markdown)


def on_config(config: Any, **_: Any) -> Any:
    # `mkdocs serve` rebuilds when a shown file or the prose changes, not only docs/
    config.watch.extend(str(REPO / source) for source in INCLUDED)
    return config
