"""The manual's gates: the generated mission reference names every field of the models, the CLI
reference every subcommand, and `mkdocs build --strict` (as CI runs it) fails on a broken link."""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import sys
import typing
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import pytest
import yaml
from pydantic import BaseModel

from swarmctl.cli.app import COMMANDS
from swarmctl.mission import Mission

REPO = Path(__file__).resolve().parents[2]
DOCS = REPO / "docs"


def _docs_module(name: str) -> ModuleType:
    """A module of docs/ (they import each other by bare name, as mkdocs loads the hook)."""
    sys.path.insert(0, str(DOCS))
    try:
        spec = importlib.util.spec_from_file_location(f"swarmctl_docs_{name}", DOCS / f"{name}.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    finally:
        sys.path.remove(str(DOCS))


hooks = _docs_module("hooks")
reference_mission = _docs_module("reference_mission")


def _models_in(annotation: object) -> Iterator[tuple[type[BaseModel], bool]]:
    """The models an annotation holds, and whether each sits in a list (tuple[...])."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        yield annotation, False
        return
    in_list = typing.get_origin(annotation) is tuple
    for arg in typing.get_args(annotation):
        for model, listed in _models_in(arg):
            yield model, listed or in_list


def model_paths(model: type[BaseModel], prefix: str = "") -> list[str]:
    """Every field of the model and of the models inside it, walked from pydantic's fields (not
    from the JSON schema the generator reads), `[]` for an item of a list."""
    out = []
    for name, field in model.model_fields.items():
        out.append(prefix + name)
        for sub, listed in _models_in(field.annotation):
            out += model_paths(sub, prefix + name + ("[]." if listed else "."))
    return out


def _row_keys(page: str) -> list[str]:
    return re.findall(r"^\| `([^`]+)` \|", page, re.M)


def test_the_mission_reference_has_every_field_of_the_models() -> None:
    fields = model_paths(Mission)
    rows = _row_keys(hooks.mission_page())
    assert len(fields) > 100  # the walk really went into the nested sections
    assert [f for f in fields if f not in rows] == []
    assert sorted(rows) == sorted(fields)  # and each once
    assert "| `flight.speed_m_s` | number | m/s | > 0, <= 100 | 5 |" in hooks.mission_page()


def test_a_field_without_prose_or_prose_without_a_field_fails_the_reference() -> None:
    meanings = yaml.safe_load(hooks.MEANINGS.read_text(encoding="utf-8"))
    schema = Mission.model_json_schema()
    without = {k: v for k, v in meanings.items() if k != "flight.quorum"}
    with pytest.raises(reference_mission.ReferenceError, match=r"no prose for flight\.quorum"):
        reference_mission.mission_reference(schema, without, "Mission")
    with pytest.raises(reference_mission.ReferenceError, match=r"prose for flight\.gone, which is no field"):
        reference_mission.mission_reference(schema, {**meanings, "flight.gone": "x"}, "Mission")


def test_the_cli_reference_has_every_subcommand() -> None:
    page = hooks.cli_page()
    headings = re.findall(r"^## `([^`]+)`$", page, re.M)
    assert [c for c in COMMANDS if f"swarmctl {c}" not in headings] == []
    assert {"swarmctl bench planner", "swarmctl bench controller", "swarmctl bench coverage"} <= set(headings)
    assert "--speed-factor" in page.split("## `swarmctl run`", 1)[1].split("## ", 1)[0]


def test_links_into_the_repository_become_site_pages_or_paths() -> None:
    assert hooks.site_link("../docs/testing-your-code.md", "sitl_stub/README.md") == "testing-your-code.md"
    assert hooks.site_link("sitl_stub/README.md#faults", "RELIABILITY.md") == "sitl-stub.md#faults"
    assert hooks.site_link("ports.py", "sitl_stub/README.md") is None
    assert "(`sitl_stub/README.md`)" not in hooks.included("RELIABILITY.md")
    assert "](sitl-stub.md)" in hooks.included("RELIABILITY.md")


def test_every_relative_link_of_the_readme_names_a_file() -> None:
    links = re.findall(r"\]\(([^)\s]+)\)", (REPO / "README.md").read_text(encoding="utf-8"))
    files = [link.partition("#")[0] for link in links if "://" not in link and not link.startswith("#")]
    assert len(files) > 10
    assert [f for f in files if not (REPO / f).is_file()] == []


def _pages(entry: object) -> list[str]:
    """The pages of a nav entry: a page, or a section's list of entries."""
    if isinstance(entry, str):
        return [entry]
    assert isinstance(entry, list)
    return [page for sub in entry for page in _pages(next(iter(sub.values())))]


def _site_copy(tmp_path: Path) -> Path:
    """mkdocs.yml, docs/ and the files the site shows, copied: a page can be broken there."""
    root = tmp_path / "repo"
    shutil.copytree(DOCS, root / "docs", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / "mkdocs.yml", root)
    for source in hooks.INCLUDED:
        (root / source).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(REPO / source, root / source)
    return root


def _build(root: Path) -> subprocess.CompletedProcess[str]:
    # the command .ci/run gives
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(root / "site")],
                          cwd=root, capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("link", ["[the policies](policy.md)", "[exit codes](simulate.md#no-such-heading)"])
def test_a_broken_link_fails_the_strict_build(tmp_path: Path, link: str) -> None:
    root = _site_copy(tmp_path)
    page = root / "docs" / "patrol.md"
    page.write_text(page.read_text(encoding="utf-8") + f"\nSee {link}.\n", encoding="utf-8")
    built = _build(root)
    assert built.returncode != 0
    assert link.split("(")[1].rstrip(")") in built.stderr


def test_the_site_builds_with_every_page(tmp_path: Path) -> None:
    root = _site_copy(tmp_path)
    built = _build(root)
    assert built.returncode == 0, built.stderr
    nav = yaml.safe_load((REPO / "mkdocs.yml").read_text(encoding="utf-8"))["nav"]
    pages = [page for entry in nav for page in _pages(next(iter(entry.values())))]
    assert len(pages) == len(list((REPO / "docs").glob("*.md")))  # every page of docs/ is in the nav
    for page in pages:
        html = root / "site" / ("index.html" if page == "index.md" else page.removesuffix(".md") + "/index.html")
        assert html.is_file(), page
    reference = (root / "site" / "mission-reference" / "index.html").read_text(encoding="utf-8")
    assert "<code>coverage.revisit_s[].revisit_s</code>" in reference
    benchmarks = (root / "site" / "benchmarks" / "index.html").read_text(encoding="utf-8")
    assert "swarmctl bench planner" in benchmarks  # BENCHMARKS.md itself, not the stub page
