"""The console's parts without a socket: the token check, the rate limit, the token file, the
address rule, the bodies' bounds, the stream queue's bound, and the guard in front of the app
(driven in process through httpx's ASGI transport); and the command line's refusals."""

from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path
from typing import Any

import pytest
from pydantic import ValidationError

from swarmctl.cli import main
from swarmctl.console.address import is_loopback, parse_console_address
from swarmctl.console.auth import RateLimit, TokenCheck, new_token, read_token_file
from swarmctl.console.models import MAX_BODY_BYTES, TargetBody
from swarmctl.console.view import SUBSCRIBER_QUEUE, Subscriber

httpx = pytest.importorskip("httpx")
pytest.importorskip("fastapi")

TOKEN = "s3cret-token-of-32-characters-xx"


def test_the_token_is_accepted_only_whole_and_refusals_are_counted() -> None:
    check = TokenCheck(TOKEN)
    assert check.accepts(f"Bearer {TOKEN}", None)
    assert check.accepts(f"bearer  {TOKEN}", None)
    assert check.accepts(None, TOKEN)  # the page's first load and its WebSocket
    assert check.refused == 0
    for auth, query in [(None, None), (f"Bearer {TOKEN[:-1]}", None), (f"Bearer {TOKEN}x", None), ("Bearer", None),
                        (f"Basic {TOKEN}", None),
                        ("Bearer nope", TOKEN),  # a header is what counts when there is one
                        (None, ""), (None, TOKEN.upper()), ("Bearer \u00e9\u00e9", None)]:
        assert not check.accepts(auth, query), (auth, query)
    assert check.refused == 9


def test_new_tokens_are_long_and_never_repeat() -> None:
    tokens = {new_token() for _ in range(200)}
    assert len(tokens) == 200 and min(map(len, tokens)) >= 32


def test_the_rate_limit_is_a_bucket_that_refills() -> None:
    now = [0.0]
    limit = RateLimit(per_s=10.0, burst=5, clock=lambda: now[0])
    assert [limit.allow() for _ in range(7)] == [True] * 5 + [False] * 2
    now[0] += 0.25  # 2.5 tokens
    assert [limit.allow() for _ in range(3)] == [True, True, False]
    now[0] += 100.0  # never more than the burst
    assert sum(limit.allow() for _ in range(20)) == 5
    assert limit.limited == 3 + 15


def test_a_token_file_must_hold_a_usable_token(tmp_path: Path) -> None:
    good = tmp_path / "good"
    good.write_text(TOKEN + "\nsecond line ignored\n")
    assert read_token_file(good) == TOKEN
    for text in ("", "short", "x" * 300, "has a space in it, sixteen+", "tab\tinside-the-token-xx"):
        bad = tmp_path / "bad"
        bad.write_text(text)
        with pytest.raises(ValueError, match="--console-token-file"):
            read_token_file(bad)
    with pytest.raises(ValueError, match="cannot read"):
        read_token_file(tmp_path / "missing")


def test_addresses_and_loopback() -> None:
    assert parse_console_address("8080") == ("127.0.0.1", 8080)
    assert parse_console_address("0.0.0.0:9000") == ("0.0.0.0", 9000)
    assert parse_console_address("[::1]:9000") == ("::1", 9000)
    for text in ("", "x:99999", "host:", "localhost:port", ":80"):
        with pytest.raises(ValueError, match="--console"):
            parse_console_address(text)
    assert is_loopback("127.0.0.1") and is_loopback("127.3.2.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.5") and not is_loopback("field-laptop")


@pytest.mark.parametrize("body", [
    {}, {"node": 3, "x_m": 1.0, "y_m": 2.0}, {"x_m": 1.0}, {"lat_deg": 44.0}, {"node": -1}, {"node": 2_000_000},
    {"node": "3"}, {"node": 3.0}, {"x_m": float("nan"), "y_m": 0.0}, {"x_m": 1e7, "y_m": 0.0},
    {"lat_deg": 91.0, "lon_deg": 0.0}, {"lat_deg": 0.0, "lon_deg": 181.0}, {"node": 3, "uav": "uav1"},
])
def test_target_bodies_out_of_bounds_or_ambiguous_are_refused(body: dict[str, Any]) -> None:
    with pytest.raises(ValidationError):
        TargetBody.model_validate(body)


def test_target_bodies_in_each_form() -> None:
    assert TargetBody.model_validate({"node": 7}).node == 7
    p = TargetBody.model_validate({"x_m": 12.5, "y_m": 3})
    assert (p.x_m, p.y_m) == (12.5, 3.0)
    assert TargetBody.model_validate({"lat_deg": 44.4, "lon_deg": 8.9}).lat_deg == 44.4


def test_a_stream_client_that_falls_behind_loses_its_oldest_events_not_memory() -> None:
    sub = Subscriber()
    for i in range(5 * SUBSCRIBER_QUEUE):
        sub.offer({"i": i})
    assert sub.queue.qsize() == SUBSCRIBER_QUEUE and sub.dropped == 4 * SUBSCRIBER_QUEUE
    assert sub.queue.get_nowait() == {"i": 4 * SUBSCRIBER_QUEUE}  # the newest are kept


async def _guarded(**kw: Any) -> tuple[Any, list[str]]:
    from swarmctl.console.app import Guard

    reached: list[str] = []

    async def app(scope: Any, receive: Any, send: Any) -> None:
        reached.append(scope["path"])
        await send({"type": "http.response.start", "status": 200, "headers": []})
        await send({"type": "http.response.body", "body": b"ok"})

    return Guard(app, TokenCheck(TOKEN), RateLimit(kw.get("per_s", 1000.0), kw.get("burst", 1000))), reached


async def test_the_guard_refuses_before_anything_reaches_a_route() -> None:
    guard, reached = await _guarded()
    auth = {"Authorization": f"Bearer {TOKEN}"}
    async with httpx.AsyncClient(transport=httpx.ASGITransport(app=guard), base_url="http://console") as c:
        r = await c.post("/api/abort", content=b"{}")
        assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer" and "token" in r.json()["detail"]
        assert (await c.post("/api/abort", content=b"{}", headers={"Authorization": "Bearer x"})).status_code == 401
        big = await c.post("/api/target", content=b"x" * (MAX_BODY_BYTES + 1), headers=auth)
        assert big.status_code == 413
        async def pieces() -> Any:
            yield b"{}"

        chunked = await c.post("/api/target", content=pieces(), headers=auth)  # no Content-Length
        assert chunked.status_code == 411
        assert reached == []  # none of them reached the app
        request = c.build_request("POST", "/api/pause", headers=auth)
        del request.headers["content-length"]  # as curl -X POST sends it: no body, no length
        bare = await c.send(request)
        assert bare.status_code == 200 and reached == ["/api/pause"]
        reached.clear()
        assert (await c.post("/api/abort", content=b"{}", headers=auth)).status_code == 200
        assert (await c.get(f"/api/status?token={TOKEN}")).status_code == 200
        assert reached == ["/api/abort", "/api/status"]
    assert guard.check.refused == 2


async def test_the_guard_rate_limits_after_the_token() -> None:
    guard, reached = await _guarded(per_s=0.001, burst=3)
    async with httpx.AsyncClient(transport=httpx.ASGITransport(app=guard), base_url="http://console") as c:
        codes = [(await c.get("/api/status", headers={"Authorization": f"Bearer {TOKEN}"})).status_code
                 for _ in range(6)]
    assert codes == [200] * 3 + [429] * 3 and len(reached) == 3 and guard.limit.limited == 3


def test_the_page_is_one_offline_document() -> None:
    from swarmctl.console.app import page_html

    page = page_html()
    assert "swarmMap(" in page and "/*SCRIPT*/" not in page and "/*STYLE*/" not in page
    urls = set(re.findall(r"https?://[^\s\"'<>]+", page)) - {"http://www.w3.org/2000/svg"}  # a name, not fetched
    assert urls == set() and "<script src" not in page and "<link" not in page  # nothing from elsewhere
    assert "document.cookie" not in page and "localStorage" not in page


def test_without_its_packages_console_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys) -> None:
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name in ("fastapi", "uvicorn") else real(name, *a))
    assert main(["run", str(tmp_path / "never-read.yaml"), "--console", "8080"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "swarmctl[console]" in err[0] and "fastapi and uvicorn" in err[0]


@pytest.mark.parametrize("args", [
    ["--console", "0.0.0.0:8080"],  # a field network needs a token file
    ["--console", "192.168.1.5:8080"],
    ["--console", "x:99999"],
    ["--console", "8080", "--console-token-file", "MISSING"],
    ["--console-token-file", "MISSING"],  # without --console
])
def test_console_options_that_cannot_work_are_refused_before_anything_flies(args, tmp_path, capsys) -> None:
    args = [str(tmp_path / a) if a == "MISSING" else a for a in args]
    assert main(["run", str(tmp_path / "never-read.yaml"), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--console" in err[0], err


def test_a_token_file_opens_a_field_network_bind(tmp_path, capsys) -> None:
    token = tmp_path / "token"
    token.write_text(TOKEN)
    # past the console's checks: it is the mission file that is missing now
    assert main(["run", str(tmp_path / "never-read.yaml"), "--console", "0.0.0.0:8080",
                 "--console-token-file", str(token)]) == 2
    err = capsys.readouterr().err
    assert "--console" not in err and "never-read.yaml" in err


def test_events_become_typed_json() -> None:
    from swarmctl.console.view import event_json
    from swarmctl.control import events as ev

    item = event_json(ev.RoundPlanned(3.5, 2, "uav1", (0, 4), {"uav1": 4}))
    assert json.loads(json.dumps(item)) == {"type": "RoundPlanned", "t_s": 3.5, "round": 2, "master": "uav1",
                                            "chain": [0, 4], "assignment": {"uav1": 4}}
    applied = event_json(ev.RequestApplied(1.0, "busy", uav="uav2"))
    assert applied == {"type": "RequestApplied", "t_s": 1.0, "kind": "busy", "uav": "uav2", "node": None}


@pytest.mark.parametrize("crash", [RuntimeError("boom"), SystemExit(1)])
async def test_a_crash_of_the_server_ends_the_console_not_its_caller(crash, caplog) -> None:
    from swarmctl.console.server import Console

    console = Console(None, "127.0.0.1", 0, TOKEN)  # type: ignore[arg-type]  # the swarm is never reached

    async def serve() -> None:
        raise crash

    await console._contained(serve(), "server")  # returns: nothing propagates to the flight's task group
    assert console.failed is not None and console.failed.startswith("server: ")
    assert any("the flight goes on" in r.message for r in caplog.records)
