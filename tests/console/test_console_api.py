"""The console's HTTP API against a real `swarmctl run --sitl --console` through real clients
(httpx, websockets, a raw socket): refused tokens queue nothing, fuzzed bodies are 4xx and
change nothing, a flood of requests leaves the flight's timing within the flight tests'
tolerance, and a WebSocket client that never reads does not hold the flight up."""

from __future__ import annotations

import asyncio
import base64
import json
import os
import random
import socket
import time
from pathlib import Path
from typing import Any

import pytest

from swarmctl.core.geo import LocalFrame

from .console_run import ConsoleRun, mission_file, rss_kib

httpx = pytest.importorskip("httpx")
websockets = pytest.importorskip("websockets")
pytestmark = pytest.mark.flight  # a real server and real clients: sockets


def _bad_bodies(seed: int = 0, count: int = 60) -> list[bytes]:
    """Bodies /api/target must refuse: malformed JSON, wrong types, missing or extra keys, values
    off the map or out of bounds, and random bytes."""
    fixed: list[Any] = [{}, [], None, 1, "node", {"node": -1}, {"node": 10**9}, {"node": "3"}, {"node": 3.5},
                        {"node": True}, {"node": 0},  # node 0 is the base's (base at 2.5, 2.5)
                        {"node": 99999}, {"x_m": 3}, {"y_m": 3}, {"x_m": 1e308, "y_m": 0}, {"x_m": 500, "y_m": 5},
                        {"x_m": -3, "y_m": 5}, {"x_m": 5, "y_m": 5, "node": 3}, {"lat_deg": 91, "lon_deg": 0},
                        {"lat_deg": 44.0, "lon_deg": 8.0}, {"lat_deg": 44.4056}, {"node": 3, "extra": 1},
                        {"node": [3]}, {"node": {"$gt": 1}}, {"x_m": "NaN", "y_m": 1}]
    bodies = [json.dumps(b).encode() for b in fixed]
    bodies += [b"{", b"node=3", b'{"node": NaN}', b'{"x_m": Infinity, "y_m": 1}', b"\xff\xfe", b'{"node": 1e999}']
    rng = random.Random(seed)
    while len(bodies) < count:
        bodies.append(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 80))))
    return bodies


def _stalled_websocket(port: int, token: str) -> socket.socket:
    """A WebSocket handshake, then never a read: its receive buffer fills and stays full."""
    s = socket.create_connection(("127.0.0.1", port), timeout=10)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall((f"GET /api/events?token={token} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
               f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
    assert s.recv(12) == b"HTTP/1.1 101"  # switched; from here on nothing is read
    return s


@pytest.mark.slow
@pytest.mark.serial  # its flood measures the flight's beat: alone, like the other timing-sensitive flights
@pytest.mark.timeout(420)
async def test_tokens_fuzz_flood_and_a_stalled_stream_leave_the_flight_alone(tmp_path: Path) -> None:
    run = ConsoleRun(tmp_path, mission_file(tmp_path, 3, coverage={"beta": 1.0, "min_visits": 8}))
    stalled: list[socket.socket] = []
    try:
        stalled = [_stalled_websocket(run.port, run.token) for _ in range(4)]
        async with httpx.AsyncClient(base_url=run.base, timeout=10) as c:
            while (await c.get("/api/status", headers=run.auth)).json()["round"] < 2:
                await asyncio.sleep(0.2)  # the flight's own start-up (the planner compiled, every link up) is done
            rss_start = rss_kib(run.proc.pid)
            # the OpenAPI document is served, behind the token like everything else
            assert (await c.get("/openapi.json")).status_code == 401
            refused = 1
            spec = (await c.get("/openapi.json", headers=run.auth)).json()
            assert {"/api/status", "/api/map", "/api/uavs", "/api/target", "/api/uavs/{uav}/{call}",
                    "/api/pause", "/api/resume", "/api/abort"} <= set(spec["paths"])
            assert {"Status", "Uav", "MapView", "Ticket", "TargetBody"} <= set(spec["components"]["schemas"])

            # 1. no token, a wrong one, the wrong scheme: 401, counted, nothing queued
            wrong = {"Authorization": "Bearer " + run.token[:-1] + ("A" if run.token[-1] != "A" else "B")}
            for headers, url in [({}, "/api/status"), (wrong, "/api/status"), ({}, "/api/abort"),
                                 (wrong, "/api/abort"), (wrong, "/api/pause"),
                                 ({"Authorization": f"Basic {run.token}"}, "/api/pause"),
                                 ({}, f"/api/pause?token={run.token}x"), (wrong, "/api/uavs/uav1/release")]:
                r = await (c.get(url, headers=headers) if url == "/api/status"
                           else c.post(url, headers={**headers, "content-type": "application/json"}, content=b"{}"))
                assert r.status_code == 401, (url, headers, r.text)
                assert "token" in r.json()["detail"]
                refused += 1
            r = await c.post("/api/target", headers={**wrong, "content-type": "application/json"},
                             content=b'{"node": 5}')
            assert r.status_code == 401
            refused += 1
            with pytest.raises(websockets.InvalidStatus):
                await websockets.connect(f"ws://127.0.0.1:{run.port}/api/events?token=nope", open_timeout=5)
            refused += 1
            status = (await c.get("/api/status", headers=run.auth)).json()
            assert status["tickets"] == [] and not status["paused"] and status["ended"] is None

            # 2. fuzzed bodies: 4xx with a reason, nothing queued
            await asyncio.sleep(2.5)  # a full bucket again
            for body in _bad_bodies():
                r = await c.post("/api/target", headers={**run.auth, "content-type": "application/json"}, content=body)
                assert 400 <= r.status_code < 500, (body, r.status_code, r.text)
                assert r.json()["detail"]
            big = await c.post("/api/target", headers={**run.auth, "content-type": "application/json"},
                               content=b'{"node": 3' + b" " * 10_000 + b"}")
            assert big.status_code == 413
            for url in ("/api/uavs/nobody/busy", "/api/uavs/uav1/explode", "/api/uavs/uav1/busy/now"):
                r = await c.post(url, headers={**run.auth, "content-type": "application/json"}, content=b"{}")
                assert r.status_code in (404, 405, 422, 429), (url, r.status_code)
            await asyncio.sleep(2.5)
            status = (await c.get("/api/status", headers=run.auth)).json()
            assert status["tickets"] == []

            # 3. a flood while the rounds run: most of it refused (429), the flight keeps its beat
            t_flood0 = status["t_s"]
            codes: dict[int, int] = {}

            async def hammer(stop_at: float) -> None:
                while time.monotonic() < stop_at:
                    try:
                        r = await c.get("/api/status", headers=run.auth)
                        codes[r.status_code] = codes.get(r.status_code, 0) + 1
                    except httpx.HTTPError:
                        codes[0] = codes.get(0, 0) + 1

            stop_at = time.monotonic() + 6.0
            async with httpx.AsyncClient(base_url=run.base, timeout=10,
                                         limits=httpx.Limits(max_connections=16)) as flood:
                c_orig, c = c, flood
                await asyncio.gather(*(hammer(stop_at) for _ in range(16)))
                c = c_orig
            await asyncio.sleep(2.5)
            t_flood1 = (await c.get("/api/status", headers=run.auth)).json()["t_s"]
            assert codes.get(429, 0) > codes.get(200, 0) > 0, codes  # the bucket held

            # the console still serves, and a valid call still goes through: a WGS84 point, to the node there
            lat, lon, _ = LocalFrame(44.4056, 8.9463, 50.0).to_global(12.6, 7.4)  # the mission's origin
            ok = await c.post("/api/target", headers=run.auth, json={"lat_deg": lat, "lon_deg": lon})
            assert ok.status_code == 202, ok.text
            nodes = (await c.get("/api/map", headers=run.auth)).json()["nodes"]
            assert nodes[ok.json()["ticket"]["node"]] == [12.5, 7.5]
            rss_end = rss_kib(run.proc.pid)
        code, out = await asyncio.to_thread(run.wait, 240)
    finally:
        for s in stalled:
            s.close()
        run.stop()

    assert code == 0, "".join(run.err_lines)[-3000:]  # covered: nothing the console took stopped it
    assert f"console: {refused} requests refused" in out
    print(f"console flood: {codes}; RSS {rss_start} -> {rss_end} KiB")
    assert rss_end - rss_start < 40_000, (rss_start, rss_end)  # KiB: no unbounded queue grew
    recs = run.records()
    assert recs[-1]["type"] == "summary" and recs[-1]["covered"] is True
    kinds = [r["kind"] for r in recs if r["type"] == "event"]
    assert kinds.count("operator_target_set") == 1  # the one valid call, not one of the refused
    assert "paused" not in kinds and "released" not in kinds
    rounds = [r for r in recs if r["type"] == "round"]
    assert not any(r["interrupted"] for r in rounds)
    # the flight tests' tolerance: samples at >= 2 Hz of mission time (less 10 %), here over the flood
    for uav in ("uav1", "uav2", "uav3"):
        ts = [s["t_s"] for s in recs if s["type"] == "sample" and s["uav"] == uav and t_flood0 <= s["t_s"] <= t_flood1]
        assert len(ts) >= 2 * (t_flood1 - t_flood0) * 0.9, (uav, len(ts), t_flood1 - t_flood0)
        assert max(b - a for a, b in zip(ts, ts[1:], strict=False)) < 1.5


@pytest.mark.slow
@pytest.mark.timeout(300)
async def test_ctrl_c_still_lands_everyone_with_the_console_serving(tmp_path: Path) -> None:
    import signal

    run = ConsoleRun(tmp_path, mission_file(tmp_path, 2, coverage={"beta": 1.0, "min_visits": 50}))
    try:
        async with httpx.AsyncClient(base_url=run.base, timeout=10, headers=run.auth) as c:
            while (await c.get("/api/status")).json()["round"] < 1:
                await asyncio.sleep(0.2)
        run.proc.send_signal(signal.SIGINT)  # the flight's handler, not the web server's, takes it
        code, out = await asyncio.to_thread(run.wait, 120)
    finally:
        run.stop()
    assert code == 130, "".join(run.err_lines)[-3000:]
    summary = run.records()[-1]
    assert summary["reason"] == "aborted" and sorted(summary["landed"]) == ["uav1", "uav2"]
    assert "console: 0 requests refused" in out
