"""A `swarmctl run --sitl --console` subprocess for the console's end-to-end tests: its own
UDP ports for the vehicles and a leased TCP port for the console, the URL it prints once, and
its run log read back."""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, urlsplit

import yaml

from tests.conftest import free_tcp_ports, free_udp_ports

ROOT = Path(__file__).resolve().parents[2]

# a 20 m map, four UAVs on layers 6-12 m: rounds take a few wall seconds at speed factor 10
MISSION = """
name: console-20x20
origin: {lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}
area: {width_m: 20, height_m: 20}
grid: {spacing_m: 5}
base: {x_m: 2.5, y_m: 2.5}
comm: {range_m: 19, base_antenna_m: 4, max_cost: 10, obstacle_penalty: 2, penalty_radius_m: 3}
coverage: {beta: 1.0, min_visits: 2}
planner: {solver: dual-ascent, seed: 0}
uavs: []
flight: {altitude_m: 6, layer_spacing_m: 2, speed_m_s: 5, arrive_tolerance_m: 1.0, round_timeout_s: 30,
         connect_timeout_s: 20}
"""


def mission_file(tmp_path: Path, n_uavs: int = 3, **sections: Any) -> Path:
    data = yaml.safe_load(MISSION)
    data["uavs"] = [{"id": f"uav{i + 1}", "sysid": i + 1, "url": f"udpin://127.0.0.1:{p}"}
                    for i, p in enumerate(free_udp_ports(n_uavs))]
    data.update(sections)
    path = tmp_path / "mission.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


class ConsoleRun:
    """The flight; `url`, `base` (http://127.0.0.1:PORT) and `token` once its console is up."""

    def __init__(self, tmp_path: Path, mission: Path, *extra: str, speed_factor: float = 10.0) -> None:
        (port,) = free_tcp_ports(1)
        self.log = tmp_path / "run.jsonl"
        cmd = [sys.executable, "-m", "swarmctl", "run", str(mission), "--sitl", "--speed-factor", str(speed_factor),
               "--quiet", "--log", str(self.log), "--console", f"127.0.0.1:{port}", *extra]
        self.proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     env={**os.environ, "PYTHONPATH": str(ROOT)})
        self.err_lines: list[str] = []
        self._lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=self._read_err, daemon=True).start()
        self.url = self._console_line(120.0)
        parts = urlsplit(self.url)
        self.base = f"{parts.scheme}://{parts.netloc}"
        self.token = parse_qs(parts.query)["token"][0]
        self.port = port

    def _read_err(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            self.err_lines.append(line)
            self._lines.put(line)

    def _console_line(self, timeout_s: float) -> str:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                line = self._lines.get(timeout=0.5)
            except queue.Empty:
                if self.proc.poll() is not None:
                    raise AssertionError("swarmctl run ended before its console was up:\n"
                                         + "".join(self.err_lines)[-3000:]) from None
                continue
            if line.startswith("console: "):
                return line.split(" ", 1)[1].strip()
        raise AssertionError("no `console: URL` line in time")

    @property
    def auth(self) -> dict[str, str]:
        return {"Authorization": f"Bearer {self.token}"}

    def wait(self, timeout_s: float = 240.0) -> tuple[int, str]:
        out, _ = self.proc.communicate(timeout=timeout_s)
        return self.proc.returncode, out

    def records(self) -> list[dict[str, Any]]:
        return [json.loads(line) for line in self.log.read_text().splitlines() if line.strip()]

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(60)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise AssertionError("no VmRSS")
