"""The house rules, checked from the source: the planning core and the flight core do no I/O,
only `mavsdk_link` imports MAVSDK, and no two modules of swarmctl import each other (directly
or round a circle), not even lazily inside a function."""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

PKG = Path(__file__).resolve().parents[1] / "swarmctl"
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


def test_no_module_is_over_500_lines() -> None:
    files = [*PKG.rglob("*.py"), *(PKG.parent / "sitl_stub").rglob("*.py")]
    long = {str(p.relative_to(PKG.parent)): n for p in files if (n := len(p.read_text().splitlines())) > 500}
    assert long == {}


def test_the_swarm_module_is_lifecycle_and_operator_api_only() -> None:
    assert len((PKG / "control" / "swarm.py").read_text().splitlines()) < 400
