"""The house rules, checked from the source: the planning core and the flight core do no I/O,
only `mavsdk_link` imports MAVSDK, and no two modules of swarmctl import each other (directly
or round a circle), not even lazily inside a function. The layers themselves are import-linter's
contracts in pyproject.toml (`lint-imports`, run by CI); the last tests here prove that gate
bites: an import that climbs a floor, or a circle, fails it. A module is as long as its one idea
needs: there is no line count."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import networkx as nx
import pytest

PKG = Path(__file__).resolve().parents[2] / "swarmctl"
IO = ("asyncio", "mavsdk", "pymavlink", "socket", "time", "threading", "yaml", "subprocess", "urllib")


def module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path: Path) -> set[str]:
    """Every module `path` imports, absolute, wherever the import stands in the file."""
    me = module_name(path)
    package = me if path.name == "__init__.py" else me.rsplit(".", 1)[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")
            if node.level:
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.add(mod)
            for a in node.names:  # `from . import events` imports a module
                out.add(f"{mod}.{a.name}")
    return out


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in PKG.rglob("*.py")}


PURE = [m for m in modules() if m.startswith(("swarmctl.core", "swarmctl.control.decide"))]


@pytest.mark.parametrize("mod", sorted(PURE))
def test_the_planning_and_flight_cores_do_no_io(mod: str) -> None:
    allowed_control = {"swarmctl.control.link", "swarmctl.control.decide"}
    for imp in imports(modules()[mod]):
        assert not any(imp == b or imp.startswith(b + ".") for b in IO), (mod, imp)
        assert not imp.startswith(("swarmctl.mission", "swarmctl.world", "swarmctl.sim", "swarmctl.cli")), (mod, imp)
        if imp.startswith("swarmctl.control"):
            assert mod.startswith("swarmctl.control.decide") and any(
                imp == a or imp.startswith(a + ".") for a in allowed_control), (mod, imp)


@pytest.mark.parametrize("mod", ["swarmctl.setup.heard", "swarmctl.setup.write", "swarmctl.setup.checks"])
def test_init_and_doctor_decide_without_io(mod: str) -> None:
    # the mission writer formats its flow-style values with PyYAML's emitter: text, not I/O
    io = [b for b in IO if not (mod == "swarmctl.setup.write" and b == "yaml")]
    for imp in imports(modules()[mod]):
        assert not any(imp == b or imp.startswith(b + ".") for b in io), (mod, imp)
        assert not imp.startswith(("swarmctl.setup.listen", "swarmctl.setup.probe", "swarmctl.control")), (mod, imp)


def test_only_mavsdk_link_imports_mavsdk() -> None:
    users = sorted(m for m, p in modules().items() if any(i == "mavsdk" or i.startswith("mavsdk.") for i in imports(p)))
    assert users == ["swarmctl.control.mavlink.mavsdk_link"]


def test_no_import_circle_in_swarmctl() -> None:
    mods = modules()
    g = nx.DiGraph()
    for m, p in mods.items():
        for imp in imports(p):
            if imp in mods and imp != m and not m.startswith(imp + "."):
                g.add_edge(m, imp)
    cycles = [sorted(c) for c in nx.strongly_connected_components(g) if len(c) > 1]
    assert cycles == []


def _lint_imports(root: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", "from importlinter.cli import lint_imports_command; "
                           "lint_imports_command()", "--no-cache"], cwd=root, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(root)}, timeout=120)


@pytest.fixture(scope="module")
def house_copy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The packages and the contracts, copied where an import can be planted."""
    root = tmp_path_factory.mktemp("house")
    for name in ("swarmctl", "sitl_stub"):
        shutil.copytree(PKG.parent / name, root / name, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(PKG.parent / "pyproject.toml", root / "pyproject.toml")
    return root


def test_the_contracts_hold_on_the_code() -> None:
    got = _lint_imports(PKG.parent)
    assert got.returncode == 0, got.stdout[-3000:]


@pytest.mark.parametrize(("module", "planted", "contract", "verdict"), [
    ("core/geometry.py", "from ..mission import Mission", "every import runs down",
     "swarmctl.core is not allowed to import swarmctl.mission"),
    ("control/decide/table.py", "from ..swarm import Swarm", "are pure",
     "swarmctl.control.decide is not allowed to import swarmctl.control.swarm"),
    ("mission/patrol.py", "from . import model", "no circle", "No cycles are allowed in swarmctl.mission"),
])
def test_the_contracts_fail_on_a_planted_import(house_copy: Path, module: str, planted: str,
                                                 contract: str, verdict: str) -> None:
    path = house_copy / "swarmctl" / module
    original = path.read_text()
    try:
        path.write_text(original + f"\n{planted}  # noqa\n")
        got = _lint_imports(house_copy)
    finally:
        path.write_text(original)
    assert got.returncode != 0, got.stdout[-2000:]
    broken = got.stdout.split("Broken contracts", 1)[-1]
    assert contract in broken and verdict in broken, got.stdout[-2000:]
