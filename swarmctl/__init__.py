"""swarmctl: simultaneous area coverage and radio relay positioning for PX4 swarms over MAVSDK.

The public surface is small: load a mission, simulate it offline, or fly it with `Swarm`.
The flight side (MAVSDK) is imported only when first used, so the planner and the simulator
load without it.
"""

from __future__ import annotations

from typing import Any

from .mission import Mission, MissionError, load_mission, parse_mission
from .sim import SimResult, simulate
from .world import World, build_world, load_world, parse_world

__all__ = [
    "Mission",
    "MissionError",
    "load_mission",
    "parse_mission",
    "World",
    "build_world",
    "load_world",
    "parse_world",
    "simulate",
    "SimResult",
    "Swarm",
    "RunSummary",
    "ScaledClock",
    "SetupError",
    "events",
]

_LAZY = {
    "Swarm": ("swarmctl.control.swarm", "Swarm"),
    "RunSummary": ("swarmctl.control.swarm", "RunSummary"),
    "ScaledClock": ("swarmctl.control.clock", "ScaledClock"),
    "SetupError": ("swarmctl.control.link", "SetupError"),
    "events": ("swarmctl.control.events", None),
}


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module 'swarmctl' has no attribute {name!r}")
    import importlib

    module_name, attr = _LAZY[name]
    module = importlib.import_module(module_name)
    return module if attr is None else getattr(module, attr)
