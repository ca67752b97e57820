"""`python -m sitl_stub`: vehicles on base-port+i, the JSON control channel, faults file, Ctrl-C."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from pymavlink import mavutil

from tests.stub.ports import consecutive_free_ports

REPO = Path(__file__).resolve().parents[2]


def control(port: int, request: dict) -> dict:  # type: ignore[type-arg]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.settimeout(2.0)
        sock.sendto(json.dumps(request).encode(), ("127.0.0.1", port))
        return json.loads(sock.recv(65535))


def heartbeat_sysids(port: int, window_s: float) -> set[int]:
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="common")
    try:
        seen = set()
        end_s = time.monotonic() + window_s
        while time.monotonic() < end_s:
            msg = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.2)
            if msg is not None:
                seen.add(msg.get_srcSystem())
        return seen
    finally:
        conn.close()


def test_cli_runs_vehicles_takes_control_requests_and_exits_0_on_sigint(udp_ports, tmp_path) -> None:
    base = consecutive_free_ports(udp_ports, 2)
    control_port = udp_ports(1)[0]
    faults = tmp_path / "faults.yaml"
    faults.write_text("faults:\n  - {sysid: 11, at_s: 0, kind: battery, percent: 55}\n")
    proc = subprocess.Popen(
        [
            sys.executable, "-m", "sitl_stub", "--count", "2", "--base-port", str(base), "--sysid-start", "10",
            "--home", "47.0,8.0,500", "--speed-factor", "10", "--control-port", str(control_port),
            "--faults", str(faults),
        ],
        cwd=REPO,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert heartbeat_sysids(base, 1.5) == {10}
        assert heartbeat_sysids(base + 1, 1.5) == {11}
        state = control(control_port, {"op": "state"})
        assert state["ok"] and [v["sysid"] for v in state["vehicles"]] == [10, 11]
        v10, v11 = state["vehicles"]
        assert abs(v10["lat_deg"] - 47.0) < 1e-9 and abs(v10["alt_amsl_m"] - 500.0) < 1e-6
        assert v11["lon_deg"] > v10["lon_deg"]  # --spacing-m 2 to the east
        assert abs(v11["battery_percent"] - 55.0) < 1e-6 and v10["battery_percent"] == 100.0  # from --faults
        assert control(control_port, {"op": "fault", "sysid": 11, "kind": "crash"})["ok"]
        time.sleep(0.2)
        assert heartbeat_sysids(base + 1, 1.5) == set()
        assert control(control_port, {"op": "state", "sysid": 11})["vehicle"]["crashed"]
        bad = control(control_port, {"op": "fault", "sysid": 10, "kind": "meteor"})
        assert not bad["ok"] and "kind" in bad["error"]
        assert not control(control_port, {"op": "fly"})["ok"]
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.settimeout(2.0)
            sock.sendto(b"{not json", ("127.0.0.1", control_port))
            assert not json.loads(sock.recv(4096))["ok"]
        assert proc.poll() is None
    finally:
        proc.send_signal(signal.SIGINT)
        code = proc.wait(10)
    assert code == 0
    assert "2 vehicle(s), sysid 10..11" in (proc.stderr.read() if proc.stderr else "")


def test_cli_rejects_bad_arguments() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "sitl_stub", "--count", "1", "--home", "x"],
        cwd=REPO, capture_output=True, text=True, timeout=20,
    )
    assert result.returncode == 2 and "LAT,LON,ALT" in result.stderr


def messages_heard(port: int, window_s: float,
                   until: set[tuple[str, int, int]] | None = None) -> set[tuple[str, int, int]]:
    """What HEARTBEAT / RADIO_STATUS senders the port hears within `window_s` (sooner once every
    one of `until` was heard: a stub starting on a loaded machine took longer than 1.5 s)."""
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="common")
    try:
        seen: set[tuple[str, int, int]] = set()
        end_s = time.monotonic() + window_s
        while time.monotonic() < end_s and not (until and until <= seen):
            msg = conn.recv_match(type=["HEARTBEAT", "RADIO_STATUS"], blocking=True, timeout=0.2)
            if msg is not None:
                seen.add((msg.get_type(), msg.get_srcSystem(), msg.get_srcComponent()))
        return seen
    finally:
        conn.close()


def test_cli_radio_range_leaves_a_vehicle_beyond_it_unheard(udp_ports) -> None:
    base = consecutive_free_ports(udp_ports, 3)
    # vehicle 1 under the base radio's 5 m mast, 2 at 35 m (35.4 m away: heard), 3 at 70 m (70.2 m
    # from the base, but 35 m from vehicle 2, which relays)
    proc = subprocess.Popen(
        [sys.executable, "-m", "sitl_stub", "--count", "3", "--base-port", str(base), "--spacing-m", "35",
         "--radio-range-m", "40", "--base-antenna-m", "5"],
        cwd=REPO, stderr=subprocess.PIPE, text=True,
    )
    try:
        for i in range(3):
            heard = {("HEARTBEAT", i + 1, 1), ("RADIO_STATUS", i + 1, 68)}
            assert messages_heard(base + i, 20.0, until=heard) == heard
    finally:
        proc.send_signal(signal.SIGINT)
        code = proc.wait(10)
    assert code == 0
    assert "radio range 40 m" in (proc.stderr.read() if proc.stderr else "")
    # 45 m apart: vehicle 2 is 45.3 m from the base and vehicle 3 as far from vehicle 2
    proc = subprocess.Popen(
        [sys.executable, "-m", "sitl_stub", "--count", "3", "--base-port", str(base), "--spacing-m", "45",
         "--radio-range-m", "40", "--base-antenna-m", "5"],
        cwd=REPO, stderr=subprocess.PIPE, text=True,
    )
    try:
        heard = {("HEARTBEAT", 1, 1), ("RADIO_STATUS", 1, 68)}
        assert messages_heard(base, 20.0, until=heard) == heard  # the stub is up and sending
        # then three heartbeats' worth (1 Hz) of silence from the two out of range
        assert messages_heard(base + 1, 3.0) == set()
        assert messages_heard(base + 2, 3.0) == set()
    finally:
        proc.send_signal(signal.SIGINT)
        assert proc.wait(10) == 0
