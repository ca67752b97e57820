"""MAVSDK-example-style scripts (tests/stub/acceptance/) run unchanged against the stub: only the
connection URL differs from flying PX4 SITL."""

from __future__ import annotations

import asyncio
import importlib

import pytest

from sitl_stub import Fleet, grid_specs

SCRIPTS = ["takeoff_and_land", "goto", "telemetry", "params", "offboard_velocity", "mission", "geofence"]
# The mission script ends with an RTL: the climb to RTL_RETURN_ALT (30 m in SITL) and the descent.
SPEED_FACTOR = {"mission": 10.0}


@pytest.mark.parametrize("name", SCRIPTS)
async def test_acceptance_script(udp_ports, name: str) -> None:
    port = udp_ports(1)[0]
    script = importlib.import_module(f"tests.stub.acceptance.{name}")
    async with Fleet(grid_specs(1, base_port=port), speed_factor=SPEED_FACTOR.get(name, 5.0)):
        await asyncio.wait_for(script.run(f"udpin://127.0.0.1:{port}"), 30.0)
