"""Making the plugin visible to a pytester run exactly as `pip install swarmctl` would.

pip writes the package's entry points into `<dist>.dist-info/entry_points.txt`, and pytest finds
pytest11 plugins through importlib.metadata. A shared development environment may have swarmctl
installed from another checkout (or from before the entry point existed), so the runs here put
a dist-info carrying pyproject.toml's own pytest11 table first on the path: pytest then loads the
plugin through the entry-point machinery whatever is installed. Where the real install carries
it too (CI), pytest loads the entry point once (the second one has the same name and is skipped).
"""

from __future__ import annotations

import os
import re
import tomllib
from pathlib import Path

import pytest

import sitl_stub

REPO = Path(sitl_stub.__file__).resolve().parents[1]


def entry_points() -> dict[str, str]:
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    return dict(project["entry-points"]["pytest11"])


def install_entry_point(pytester: pytest.Pytester, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A dist-info with pyproject's pytest11 entry points, on sys.path for in-process runs and
    on PYTHONPATH (with this checkout) for subprocess runs. Returns its site directory."""
    site = pytester.mkdir("site")
    dist = site / "sitl_stub_entry_point-0.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: sitl-stub-entry-point\nVersion: 0.0\n")
    lines = [f"{name} = {target}" for name, target in entry_points().items()]
    (dist / "entry_points.txt").write_text("[pytest11]\n" + "\n".join(lines) + "\n")
    pytester.syspathinsert(site)
    path = os.pathsep.join([str(site), str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])])
    monkeypatch.setenv("PYTHONPATH", path)
    return site


def readme_example() -> str:
    """The example test of the manual's page on testing your own MAVSDK code (it was the
    README's section before the manual moved to docs/)."""
    text = (REPO / "docs" / "testing-your-code.md").read_text()
    section = text.split("# Testing your own MAVSDK code against sitl_stub", 1)[1]
    match = re.search(r"```python\n(.*?)```", section, re.S)
    assert match is not None, "the page has no python example"
    return match.group(1)
