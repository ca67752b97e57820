"""Runs the 3.x flows (`mavsdk3/flows.py`) in a subprocess of a `mavsdk<4` interpreter, all at
once against one fleet, one vehicle per flow, and samples every vehicle's true state meanwhile.

One process and one fleet for many flows: the flows mostly wait (for takeoffs, landings,
calibrations), so run side by side they cost about the longest of them, not their sum. Each flow
gets its own vehicle (its UDP port) and its own mavsdk_server (a gRPC port), so none sees another.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import socket
import subprocess
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sitl_stub.autopilot import VehicleTruth
from sitl_stub.background import BackgroundFleet
from sitl_stub.fleet import Fleet
from sitl_stub.wire.mission_messages import MissionType

FLOWS_SCRIPT = Path(__file__).with_name("mavsdk3") / "flows.py"
SAMPLE_WALL_S = 0.05
WATCHED_PARAMS = ("SDLOG_MODE", "MPC_XY_CRUISE", "FLW_TGT_DST", "FLW_TGT_HT", "SYS_FAILURE_EN", "MIS_TAKEOFF_ALT")


def free_tcp_port() -> int:
    # mavsdk_server's gRPC port: every flow its own, so that parallel runs never share one
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@dataclass(frozen=True)
class Sample:
    """One vehicle's true state at t_s (time.monotonic(), the clock the flows stamp their lines
    with), and the parts of the vehicle VehicleTruth does not carry."""

    t_s: float
    truth: VehicleTruth
    gps_ok: bool
    calibration: str | None  # the sensor being calibrated, None when none is
    fence: tuple[tuple[int, float, int, int], ...]  # the stored geofence: command, param1, lat, lon (1e-7 deg)
    params: dict[str, float]
    has_unknown_param: bool


def _sample(fleet: Fleet, sysid: int, t_s: float) -> Sample:
    vehicle = fleet.vehicle(sysid)
    commander = vehicle.commander
    cal = commander.calibration
    fence = tuple((item.command, item.p1, item.x, item.y) for item in commander.nav.store.lists[MissionType.FENCE])
    return Sample(t_s, vehicle.truth(), commander.gps_ok, None if cal is None else cal.sensor, fence,
                  {name: vehicle.params[name] for name in WATCHED_PARAMS}, "NO_SUCH_PARAM" in vehicle.params)


@dataclass
class FlowRun:
    """What one flow said (its JSON lines) and its vehicle's samples."""

    flow: str
    sysid: int
    said: list[dict[str, Any]]
    trace: list[Sample] = field(default_factory=list)

    @property
    def ended(self) -> dict[str, Any]:
        return self.said[-1] if self.said else {"step": "silent"}

    def step(self, name: str) -> dict[str, Any]:
        found = [line for line in self.said if line["step"] == name]
        assert found, f"{self.flow} never said {name!r}: {[line['step'] for line in self.said]}"
        return found[0]

    def at(self, name: str) -> Sample:
        """The first sample taken after the flow said `name`."""
        t_s = self.step(name)["t_s"]
        return next(s for s in self.trace if s.t_s >= t_s)

    def before(self, name: str) -> Sample:
        """The last sample taken before the flow said `name`: the state it had seen, before its
        next call changed it."""
        t_s = self.step(name)["t_s"]
        return [s for s in self.trace if s.t_s < t_s][-1]

    def between(self, first: str, last: str) -> list[Sample]:
        start_s, end_s = self.step(first)["t_s"], self.step(last)["t_s"]
        return [s for s in self.trace if start_s <= s.t_s <= end_s]

    @property
    def end(self) -> Sample:
        """The state the flow left its vehicle in: the first sample after its last line. (Later the
        vehicle may change on its own: the finished flow's mavsdk_server stops, and with it the
        ground station's heartbeat, so the data-link-loss failsafe flies it home.)"""
        t_s = self.said[-1]["t_s"] if self.said else math.inf
        return next((s for s in self.trace if s.t_s >= t_s), self.trace[-1])


@dataclass
class ConcurrentRun:
    runs: dict[str, FlowRun]
    returncode: int
    stderr_tail: str
    problems: list[str]  # what went wrong in the fleet itself


def run_flows(python: str, flows: Sequence[str], timeout_s: float, speed_factor: float) -> ConcurrentRun:
    """Every flow against its own vehicle of one fleet (vehicle i + 1 for flows[i]), at once."""
    fleet = BackgroundFleet.launch(len(flows), speed_factor=speed_factor, spacing_m=30.0)
    sysids = list(range(1, len(flows) + 1))
    traces: dict[int, list[Sample]] = {sysid: [] for sysid in sysids}
    args = [str(FLOWS_SCRIPT)]
    for flow, port in zip(flows, fleet.ports, strict=True):
        args += [flow, str(port), str(free_tcp_port())]
    with tempfile.TemporaryFile() as err:
        proc = subprocess.Popen([python, *args], stdout=subprocess.PIPE, stderr=err, start_new_session=True)
        out: list[bytes] = []
        reader = threading.Thread(target=lambda: out.append(proc.stdout.read() if proc.stdout else b""), daemon=True)
        reader.start()
        deadline_s = time.monotonic() + timeout_s
        try:
            while proc.poll() is None and time.monotonic() < deadline_s:
                t_s = time.monotonic()
                for sample in fleet.call(lambda f, t_s=t_s: [_sample(f, sysid, t_s) for sysid in sysids]):
                    traces[sample.truth.sysid].append(sample)
                time.sleep(SAMPLE_WALL_S)
        finally:
            # the flows' own session: their mavsdk_server children go with them, however they ended
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            reader.join(5.0)
            t_s = time.monotonic()
            for sample in fleet.call(lambda f: [_sample(f, sysid, t_s) for sysid in sysids]):
                traces[sample.truth.sysid].append(sample)
            problems = fleet.close()
        err.seek(0)
        stderr_tail = err.read().decode(errors="replace")[-3000:]
    said: dict[str, list[dict[str, Any]]] = {flow: [] for flow in flows}
    for line in b"".join(out).decode().splitlines():
        if line.startswith("{"):
            fields = json.loads(line)
            said[fields["flow"]].append(fields)
    runs = {flow: FlowRun(flow, sysid, said[flow], traces[sysid]) for flow, sysid in zip(flows, sysids, strict=True)}
    return ConcurrentRun(runs, proc.returncode, stderr_tail, problems)


def distance_m(a: VehicleTruth, b: VehicleTruth) -> float:
    return math.hypot(a.x_m - b.x_m, a.y_m - b.y_m)
