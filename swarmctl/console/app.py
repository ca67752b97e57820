"""The console's ASGI application: FastAPI (on Starlette) for the routes, the pydantic bodies
and the OpenAPI document it serves at /openapi.json; `Guard`, a plain ASGI middleware, in front
of everything: body size, then the token, then the rate limit, so a refused request never
reaches a route (nothing is queued) and costs a comparison and a counter.

No interactive docs page (Swagger UI loads from a CDN); no CORS headers (a cross-site script
cannot send the Authorization header nor read an answer); no cookies.
"""

from __future__ import annotations

import asyncio
import json
import logging
from collections.abc import Awaitable, Callable, MutableMapping
from typing import Any
from urllib.parse import parse_qs

from fastapi import FastAPI, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse
from starlette.requests import Request

from .auth import RateLimit, TokenCheck
from .models import MAX_BODY_BYTES, Accepted, MapView, Status, TargetBody, Uav, UavCall
from .page import page_html
from .view import ConsoleView, Refused

__all__ = ["build_app", "Guard", "SEND_TIMEOUT_S"]

_log = logging.getLogger(__name__)

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]

SEND_TIMEOUT_S = 5.0  # a stream client that takes longer to take one event is cut off
REFUSALS_LOGGED = 20  # then only every 100th: a flood of bad tokens must not flood the log


class Guard:
    def __init__(self, app: ASGIApp, check: TokenCheck, limit: RateLimit) -> None:
        self.app, self.check, self.limit = app, check, limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", [])}
        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        why = self._why_not(scope, headers)
        if why is not None:
            await _refuse(scope, receive, send, *why)
            return
        if not self.check.accepts(headers.get("authorization"), (query.get("token") or [None])[0]):
            n = self.check.refused
            if n <= REFUSALS_LOGGED or n % 100 == 0:
                client = scope.get("client") or ("?", 0)
                _log.warning("console: refused %s %s from %s (no or wrong token; %d refused so far)",
                             scope.get("method", "WS"), scope.get("path"), client[0], n)
            await _refuse(scope, receive, send, 401, "a valid token is needed: Authorization: Bearer TOKEN")
            return
        if not self.limit.allow():
            await _refuse(scope, receive, send, 429, "too many requests; slow down")
            return
        await self.app(scope, receive, send)

    @staticmethod
    def _why_not(scope: Scope, headers: dict[str, str]) -> tuple[int, str] | None:
        if scope["type"] != "http" or scope.get("method") not in ("POST", "PUT", "PATCH"):
            return None
        length = headers.get("content-length")
        if length is None:  # no body at all (curl -X POST) is fine; a body of unknown length is not
            return (411, "a body needs a Content-Length") if "transfer-encoding" in headers else None
        if not length.isdigit() or int(length) > MAX_BODY_BYTES:
            return 413, f"a body may have at most {MAX_BODY_BYTES} bytes"
        return None


async def _refuse(scope: Scope, receive: Receive, send: Send, status: int, reason: str) -> None:
    if scope["type"] == "websocket":
        await send({"type": "websocket.close", "code": 1008, "reason": reason[:120]})
        return
    body = json.dumps({"detail": reason}).encode()
    extra = [(b"www-authenticate", b"Bearer")] if status == 401 else []
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
                            *extra]})
    await send({"type": "http.response.body", "body": body})


def build_app(view: ConsoleView, check: TokenCheck, limit: RateLimit) -> ASGIApp:
    api = FastAPI(title="swarmctl console", version="1", docs_url=None, redoc_url=None,
                  description="The operator's console of a `swarmctl run`: every request needs the run's token "
                              "as `Authorization: Bearer TOKEN`. Calls are queued and applied by the round loop "
                              "at its next safe point; a ticket says when.")
    page = page_html()

    @api.exception_handler(Refused)
    async def refused(_: Request, exc: Refused) -> JSONResponse:
        return JSONResponse({"detail": str(exc)}, status_code=exc.status)

    @api.exception_handler(RequestValidationError)
    async def invalid(_: Request, exc: RequestValidationError) -> JSONResponse:
        # the reasons without the inputs: an input may be NaN or a megabyte, neither goes back
        reasons = [{"loc": list(e.get("loc", ())), "msg": str(e.get("msg", ""))} for e in exc.errors()[:10]]
        return JSONResponse({"detail": reasons}, status_code=422)

    @api.get("/", response_class=HTMLResponse, include_in_schema=False)
    async def index() -> HTMLResponse:
        return HTMLResponse(page, headers={"cache-control": "no-store", "referrer-policy": "no-referrer",
                                           "content-security-policy": "default-src 'self'; script-src 'unsafe-inline'; "
                                           "style-src 'unsafe-inline'; img-src 'self' data:; "
                                           "connect-src 'self'; frame-ancestors 'none'"})

    @api.get("/api/status", response_model=Status,
             summary="the run: mission time, round, master, paused, the plan, the tickets")
    async def status() -> dict[str, Any]:
        return view.status()

    @api.get("/api/map", response_model=MapView,
             summary="the map: nodes, base, area, obstacles, targets, visits per node")
    async def map_() -> dict[str, Any]:
        return view.map()

    @api.get("/api/uavs", response_model=list[Uav],
             summary="every UAV: role, state, layer, battery, link, target, position")
    async def uavs() -> list[dict[str, Any]]:
        return view.uavs()

    @api.get("/api/events/recent", summary="the last events, oldest first")
    async def recent() -> list[dict[str, Any]]:
        return list(view.events)

    @api.post("/api/target", status_code=202, response_model=Accepted,
              summary="the master's next target: a node, a local point (metres) or a WGS84 point")
    async def target(body: TargetBody) -> Accepted:
        if body.node is not None:
            return Accepted(ticket=view.target_node(body.node))
        if body.x_m is not None and body.y_m is not None:
            return Accepted(ticket=view.target_local(body.x_m, body.y_m))
        assert body.lat_deg is not None and body.lon_deg is not None
        return Accepted(ticket=view.target_wgs84(body.lat_deg, body.lon_deg))

    @api.post("/api/uavs/{uav}/{call}", status_code=202, response_model=Accepted,
              summary="busy / free (a task), release (out of the swarm, home) / add (back in)")
    async def uav_call(uav: str, call: UavCall) -> Accepted:
        return Accepted(ticket=view.uav_call(uav, call))

    @api.post("/api/pause", status_code=202, response_model=Accepted, summary="hold: no new round")
    async def pause() -> Accepted:
        return Accepted(ticket=view.pause())

    @api.post("/api/resume", status_code=202, response_model=Accepted, summary="go on")
    async def resume() -> Accepted:
        return Accepted(ticket=view.resume())

    @api.post("/api/abort", status_code=202, response_model=Accepted, summary="stop covering: everyone home")
    async def abort() -> Accepted:
        return Accepted(ticket=view.abort())

    @api.websocket("/api/events")
    async def events(ws: WebSocket) -> None:
        """The typed events as JSON text frames, `{"type": "RoundPlanned", "t_s": ..., ...}`."""
        await ws.accept()
        sub = view.subscribe()
        try:
            while True:
                item = await sub.queue.get()
                if item is None:
                    await ws.close(1001)
                    return
                await asyncio.wait_for(ws.send_text(json.dumps(item)), SEND_TIMEOUT_S)
        except (WebSocketDisconnect, TimeoutError, OSError, RuntimeError) as exc:
            if isinstance(exc, TimeoutError):
                _log.warning("console: an event stream client stopped reading; it is cut off")
        finally:
            view.unsubscribe(sub)

    return Guard(api, check, limit)
