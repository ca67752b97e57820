"""The MAVSDK-Python 3.x (gRPC) example flows against the stub, each outcome checked against the
vehicle's true state.

Most user code is written against `mavsdk<4`, which cannot share an environment with the pinned
mavsdk 4: the flows (`mavsdk3/flows.py`, our own programs making the examples' calls) run in a
subprocess of the interpreter named by SWARMCTL_MAVSDK3_PYTHON (CI makes one from
requirements/mavsdk3.txt); without it, or when that interpreter has no mavsdk 3, they are skipped.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import math
import os
import signal
import socket
import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from sitl_stub.autopilot import VehicleTruth
from sitl_stub.pytest_plugin import StubFactory
from sitl_stub.vehicle.param_table import PX4_PARAMS
from sitl_stub.wire.modes import LandedState

FLOWS = Path(__file__).with_name("mavsdk3") / "flows.py"
ENV_VAR = "SWARMCTL_MAVSDK3_PYTHON"
FLOW_TIMEOUT_S = 120.0


def mavsdk3_python() -> str | None:
    """The interpreter with mavsdk 3.x, or None (with the reason printed by the skip)."""
    python = os.environ.get(ENV_VAR)
    if not python:
        return None
    probe = subprocess.run(
        [python, "-c", "import importlib.metadata as m; print(m.version('mavsdk'))"],
        capture_output=True, text=True, timeout=30, check=False,
    )
    version = probe.stdout.strip()
    return python if probe.returncode == 0 and version.split(".")[0] == "3" else None


PYTHON = mavsdk3_python()
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        PYTHON is None,
        reason=f"{ENV_VAR} unset or its interpreter lacks mavsdk 3.x (python3 -m venv V && "
        f"V/bin/pip install -r requirements/mavsdk3.txt && export {ENV_VAR}=V/bin/python)",
    ),
]


def free_tcp_port() -> int:
    # mavsdk_server's gRPC port: every flow its own, so that parallel runs never share one
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@dataclass
class Run:
    said: list[dict[str, Any]]
    trace: list[VehicleTruth] = field(default_factory=list)

    def step(self, name: str) -> dict[str, Any]:
        return next(line for line in self.said if line["step"] == name)


async def run_flow(stub: Any, flow: str) -> Run:
    """Runs the flow against vehicle 1, sampling its true state every 50 ms of wall time."""
    assert PYTHON is not None
    proc = await asyncio.create_subprocess_exec(
        PYTHON, str(FLOWS), flow, str(stub.ports[0]), str(free_tcp_port()),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
    )
    trace: list[VehicleTruth] = []

    async def sample() -> None:
        while True:
            trace.append(stub.state(1))
            await asyncio.sleep(0.05)

    sampler = asyncio.create_task(sample())
    try:
        out, err = await asyncio.wait_for(proc.communicate(), FLOW_TIMEOUT_S)
    finally:
        sampler.cancel()
        # the flow's own session: its mavsdk_server child goes with it, however the flow ended
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        if proc.returncode is None:
            await proc.wait()
    said = [json.loads(line) for line in out.decode().splitlines() if line.startswith("{")]
    assert proc.returncode == 0 and said[-1]["step"] == "done", err.decode()[-3000:]
    return Run(said, trace)


async def test_mavsdk3_takeoff_and_land(px4_stub: StubFactory) -> None:
    stub = px4_stub(speed_factor=5.0)
    run = await run_flow(stub, "takeoff_and_land")
    top_m = max(t.relative_alt_m for t in run.trace)
    assert abs(top_m - 2.5) < 0.3  # MIS_TAKEOFF_ALT
    assert abs(run.step("hovering")["relative_altitude_m"] - 2.5) < 0.3
    end = stub.state(1)
    assert not end.armed and end.landed_state is LandedState.ON_GROUND and end.relative_alt_m < 0.05


async def test_mavsdk3_goto(px4_stub: StubFactory) -> None:
    stub = px4_stub(speed_factor=5.0)
    run = await run_flow(stub, "goto")
    lat_deg, lon_deg, alt_amsl_m = run.step("arrived")["target"]
    end = stub.state(1)
    assert abs(end.lat_deg - lat_deg) < 1e-5 and abs(end.lon_deg - lon_deg) < 1e-5
    assert abs(end.alt_amsl_m - alt_amsl_m) < 0.5 and end.armed


async def test_mavsdk3_mission_with_return(px4_stub: StubFactory) -> None:
    stub = px4_stub(speed_factor=5.0)
    run = await run_flow(stub, "mission")
    for lat_deg, lon_deg in run.step("uploaded")["points"]:
        closest_m = min(math.hypot((t.lat_deg - lat_deg) * 111_195.0,
                                   (t.lon_deg - lon_deg) * 111_195.0 * math.cos(math.radians(lat_deg)))
                        for t in run.trace)
        assert closest_m < 3.0  # NAV_ACC_RAD 2 m, sampled at 50 ms of wall time
    assert max(t.relative_alt_m for t in run.trace) > 9.0
    assert run.step("progress")["current"] == 3
    end = stub.state(1)
    assert end.mode.name == "RTL" and end.landed_state is LandedState.ON_GROUND
    assert math.hypot(end.x_m, end.y_m) < 1.0


async def test_mavsdk3_offboard_position_ned(px4_stub: StubFactory) -> None:
    stub = px4_stub(speed_factor=5.0)
    run = await run_flow(stub, "offboard_position_ned")
    # the last setpoint, 5 m north and 10 m east at 5 m up (x_m is east, y_m north)
    reached = [t for t in run.trace
               if math.hypot(t.y_m - 5.0, t.x_m - 10.0) < 0.3 and abs(t.relative_alt_m - 5.0) < 0.3]
    assert reached and abs(reached[-1].yaw_deg - 90.0) < 5.0
    assert run.step("stopped")["mode"] == "HOLD" and stub.state(1).mode.name == "HOLD"


async def test_mavsdk3_telemetry(px4_stub: StubFactory) -> None:
    stub = px4_stub()
    run = await run_flow(stub, "telemetry")
    seen, truth = run.step("telemetry"), stub.state(1)
    assert abs(seen["latitude_deg"] - truth.lat_deg) < 1e-6 and abs(seen["longitude_deg"] - truth.lon_deg) < 1e-6
    assert abs(seen["absolute_altitude_m"] - truth.alt_amsl_m) < 0.1
    assert abs(seen["battery_remaining_percent"] - truth.battery_percent) < 1.0
    assert seen["in_air"] is False and seen["num_satellites"] > 0 and seen["fix_type"] == "FIX_3D"


async def test_mavsdk3_param_read(px4_stub: StubFactory) -> None:
    stub = px4_stub()
    run = await run_flow(stub, "param_read")
    assert run.step("all")["names"] == sorted(p.name for p in PX4_PARAMS)
    one = run.step("one")
    assert one["SYS_AUTOSTART"] == 4001 and one["MPC_XY_VEL_MAX"] == pytest.approx(12.0)

