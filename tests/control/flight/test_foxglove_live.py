"""`swarmctl run --foxglove`: a real flight (the CLI with --sitl: controller, mavsdk and the
stub over UDP loopback) streamed to a WebSocket client that speaks the Foxglove protocol
(foxglove-sdk 0.30's subprotocol `foxglove.sdk.v1`), subscribes to a UAV's LocationFix channel
and sees it move; and the stream's own guarantees (bounded queue, contained failures)."""

from __future__ import annotations

import asyncio
import json
import math
import os
import signal
import struct
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from swarmctl.cli import main
from swarmctl.exchange.foxglove_live import FoxgloveLive, parse_foxglove_address
from tests.conftest import free_tcp_ports, free_udp_ports

from ..harness import SMALL

websockets = pytest.importorskip("websockets")
pytest.importorskip("foxglove")

ROOT = Path(__file__).resolve().parents[3]
SUBPROTOCOL = "foxglove.sdk.v1"
OP_MESSAGE_DATA = 0x01
M_PER_DEG = 111_320.0


def _mission_file(tmp_path: Path, n_uavs: int) -> Path:
    data = yaml.safe_load(SMALL)
    data["uavs"] = [{"id": f"uav{i + 1}", "sysid": i + 1, "url": f"udpin://127.0.0.1:{p}"}
                    for i, p in enumerate(free_udp_ports(n_uavs))]
    path = tmp_path / "mission.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


async def _connect(port: int, proc: subprocess.Popen[bytes], timeout_s: float) -> Any:
    deadline = asyncio.get_running_loop().time() + timeout_s
    while True:
        assert proc.poll() is None, "swarmctl run ended before its Foxglove server was up"
        try:
            return await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=5)
        except OSError:
            if asyncio.get_running_loop().time() > deadline:
                raise
            await asyncio.sleep(0.2)


def _moved_m(fixes: list[dict[str, Any]]) -> float:
    """How far (horizontally) the farthest fix is from the first."""
    first = fixes[0]
    return max(math.dist((a["latitude"], a["longitude"]), (first["latitude"], first["longitude"]))
               for a in fixes) * M_PER_DEG


async def _fixes(ws: Any, topic: str, max_fixes: int) -> list[dict[str, Any]]:
    """Subscribe to `topic` once it is advertised; its messages until the UAV has moved 2 m
    away from the first fix (or `max_fixes` came)."""
    sub_id, fixes = 7, []
    subscribed = False
    while len(fixes) < max_fixes and not (fixes and _moved_m(fixes) > 2.0):
        frame = await asyncio.wait_for(ws.recv(), 60)
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg.get("op") == "advertise" and not subscribed:
                channels = [c for c in msg["channels"] if c["topic"] == topic]
                if channels:
                    (channel,) = channels
                    assert channel["schemaName"] == "foxglove.LocationFix" and channel["encoding"] == "json"
                    sub = {"id": sub_id, "channelId": channel["id"]}
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [sub]}))
                    subscribed = True
            continue
        assert frame[0] == OP_MESSAGE_DATA
        (got_sub,) = struct.unpack("<I", frame[1:5])
        assert got_sub == sub_id
        fixes.append(json.loads(frame[13:]))
    return fixes


@pytest.mark.slow
@pytest.mark.timeout(300)
async def test_a_live_flight_streams_each_uavs_location_fix_to_a_foxglove_client(tmp_path):
    mission = _mission_file(tmp_path, 2)
    (port,) = free_tcp_ports(1)
    log = tmp_path / "run.jsonl"
    cmd = [sys.executable, "-m", "swarmctl", "run", str(mission), "--sitl", "--speed-factor", "10", "--quiet",
           "--log", str(log), "--foxglove", f"127.0.0.1:{port}"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    try:
        ws = await _connect(port, proc, 120)
        async with ws:
            assert ws.subprotocol == SUBPROTOCOL
            fixes = await _fixes(ws, "/uav/uav1/fix", 2000)
        out, err = await asyncio.to_thread(proc.communicate, timeout=240)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(60)
            except subprocess.TimeoutExpired:
                proc.kill()
    assert proc.returncode == 0, err.decode()[-2000:]
    o = yaml.safe_load(SMALL)["origin"]
    for fix in fixes:  # on the 20 m map round the origin, at its layer
        assert fix["frame_id"] == "uav1"
        north_m = (fix["latitude"] - o["lat_deg"]) * M_PER_DEG
        east_m = (fix["longitude"] - o["lon_deg"]) * M_PER_DEG * math.cos(math.radians(o["lat_deg"]))
        assert -15 <= north_m <= 35 and -15 <= east_m <= 35, fix
        assert o["alt_amsl_m"] - 1 <= fix["altitude"] <= o["alt_amsl_m"] + 20
    assert _moved_m(fixes) > 2.0, "the UAV did not move while streamed"
    assert max(f["altitude"] for f in fixes) > o["alt_amsl_m"] + 3  # and it flew: up at its layer
    times = [f["timestamp"]["sec"] + f["timestamp"]["nsec"] * 1e-9 for f in fixes]
    assert times == sorted(times)
    logged = {(r["t_s"]) for r in map(json.loads, log.read_text().splitlines())
              if r["type"] == "sample" and r["uav"] == "uav1"}
    assert all(any(abs(t - s) < 1e-6 for s in logged) for t in times)  # each fix is a logged sample
    assert "Foxglove live stream on ws://127.0.0.1:" in err.decode()


def test_without_the_sdk_the_flag_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "foxglove" else real(name, *a))
    assert main(["run", str(tmp_path / "never-read.yaml"), "--foxglove", "8765"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "foxglove-sdk" in err[0] and "pip install" in err[0]


@pytest.mark.parametrize("text", ["", "host:", "x:99999", "localhost:port", ":0"])
def test_a_bad_address_is_refused_before_anything_flies(text, tmp_path, capsys):
    with pytest.raises(ValueError, match="--foxglove"):
        parse_foxglove_address(text)
    assert main(["run", str(tmp_path / "never-read.yaml"), "--foxglove", text]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_addresses():
    assert parse_foxglove_address("8765") == ("127.0.0.1", 8765)
    assert parse_foxglove_address("0.0.0.0:9000") == ("0.0.0.0", 9000)


async def test_a_full_queue_drops_and_counts_and_a_failure_is_contained(caplog):
    (port,) = free_tcp_ports(1)
    live = FoxgloveLive("127.0.0.1", port, queue_records=3)
    live.start()
    try:
        header = {"type": "header", "uavs": ["a"], "nodes": [[0, 0.0, 0.0]], "edges": [], "base": 0,
                  "origin": {"lat_deg": 1.0, "lon_deg": 2.0}}
        for rec in (header, {"type": "event", "t_s": 1.0}, {"type": "event", "t_s": 2.0},
                    {"type": "event", "t_s": 3.0}, {"type": "event", "t_s": 4.0}):
            live.offer(rec)  # the flight never waits: the fourth and fifth are dropped
        assert live.dropped == 2
        task = asyncio.create_task(live.run())
        for _ in range(100):
            if live.sent >= 4:  # /header, /map and two /event
                break
            await asyncio.sleep(0.01)
        assert live.sent == 4 and live.failed is None
        live.offer({"type": "summary", "t_s": 4.5})
        await live.drain(5.0)  # the end of a run: what is queued goes out before the server stops
        assert live.sent == 5
        live.offer({"type": "sample", "t_s": 5.0, "uav": "a"})  # no position: the mapping raises
        live.offer({"type": "event", "t_s": 6.0})
        for _ in range(100):
            if live.failed is not None:
                break
            await asyncio.sleep(0.01)
        await asyncio.sleep(0.05)
        assert live.failed is not None and "KeyError" in live.failed
        assert not task.done()  # the stream stopped; its task (and the flight) did not die
        live.offer({"type": "event", "t_s": 7.0})  # ignored from now on, without a word
        assert [r.message for r in caplog.records if "foxglove stream stopped" in r.message] != []
        assert sum("foxglove stream stopped" in r.message for r in caplog.records) == 1
        task.cancel()
    finally:
        live.close()


def test_a_taken_port_is_an_oserror_naming_it():
    import socket

    (port,) = free_tcp_ports(1)
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as taken:
        taken.bind(("127.0.0.1", port))
        taken.listen()
        live = FoxgloveLive("127.0.0.1", port)
        with pytest.raises(OSError, match=f"127.0.0.1:{port}"):
            live.start()
        live.close()
