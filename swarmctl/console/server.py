"""The console beside the flight: uvicorn serving the app in the flight's event loop.

Like `--foxglove` it must never hold up or take down the flight:
- `start()` binds the socket before anything flies (a taken port is a SetupError then, not a
  crash later); the server and the event pump each run in a task whose failure is logged and
  ends only the console (`failed` says why);
- uvicorn is kept from the process's signals (the flight's own handlers turn Ctrl-C into an
  abort) and has bounded connections, bounded request heads and short keep-alives;
- every request is small and answered from memory; a stream client that stops reading is cut
  off after SEND_TIMEOUT_S, its events queue is bounded (app.py, view.py).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import socket
from collections.abc import Iterator
from typing import Any

from ..control.swarm import Swarm
from .address import is_loopback
from .app import build_app
from .auth import RateLimit, TokenCheck
from .view import ConsoleView

__all__ = ["Console", "ConsoleUnavailable", "RATE_PER_S", "RATE_BURST"]

_log = logging.getLogger(__name__)

RATE_PER_S = 40.0  # the page polls three resources a second; scripts have room above that
RATE_BURST = 80
MAX_CONNECTIONS = 32


def _uvicorn() -> Any:
    import uvicorn

    class QuietServer(uvicorn.Server):
        @contextlib.contextmanager
        def capture_signals(self) -> Iterator[None]:  # the flight owns SIGINT / SIGTERM
            yield

    return uvicorn, QuietServer


class ConsoleUnavailable(RuntimeError):
    pass


class Console:
    def __init__(self, swarm: Swarm, host: str, port: int, token: str, *,
                 rate_per_s: float = RATE_PER_S, rate_burst: int = RATE_BURST) -> None:
        self.host, self.port = host, port
        self.view = ConsoleView(swarm)
        self.check = TokenCheck(token)
        self.limit = RateLimit(rate_per_s, rate_burst)
        self._token = token
        self._sock: socket.socket | None = None
        self._server: Any = None
        self._serving: asyncio.Task[None] | None = None
        self.failed: str | None = None

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/?token={self._token}"

    def bind(self) -> None:
        """Take the port (OSError when it is taken or the address is not this machine's)."""
        family = socket.AF_INET6 if ":" in self.host else socket.AF_INET
        sock = socket.socket(family, socket.SOCK_STREAM)
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind((self.host, self.port))
            sock.listen(MAX_CONNECTIONS)
            sock.setblocking(False)
        except OSError:
            sock.close()
            raise
        self._sock = sock
        self.port = int(sock.getsockname()[1])

    async def run(self) -> None:
        """Serve until cancelled; a failure is logged and ends the console only."""
        assert self._sock is not None, "bind() first"
        uvicorn, server_class = _uvicorn()
        config = uvicorn.Config(build_app(self.view, self.check, self.limit), lifespan="off", log_level="warning",
                                access_log=False, limit_concurrency=MAX_CONNECTIONS, timeout_keep_alive=5,
                                h11_max_incomplete_event_size=16 * 1024, ws_max_size=16 * 1024,
                                ws_ping_interval=10.0, ws_ping_timeout=10.0, server_header=False,
                                proxy_headers=False, forwarded_allow_ips="")
        self._server = server_class(config)
        try:
            async with asyncio.TaskGroup() as tg:
                tg.create_task(self._contained(self.view.pump(), "event pump"))
                self._serving = tg.create_task(self._contained(self._server.serve(sockets=[self._sock]), "server"))
        finally:
            self._server.should_exit = True

    async def _contained(self, work: Any, what: str) -> None:
        try:
            await work
        except asyncio.CancelledError:
            raise
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - a broken console must not end the flight (uvicorn exits on some start-up errors)
            self.failed = f"{what}: {type(exc).__name__}: {exc}"
            _log.error("console %s stopped (the flight goes on): %s", what, self.failed)

    async def stop(self, timeout_s: float = 3.0) -> None:
        """Let uvicorn close its connections (stream clients are told first), at most `timeout_s`."""
        self.view.close_streams()
        if self._server is not None:
            self._server.should_exit = True
        if self._serving is not None:
            await asyncio.wait({self._serving}, timeout=timeout_s)

    def close(self) -> None:
        if self._server is not None:
            self._server.should_exit = True
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    @staticmethod
    def needs_token_file(host: str) -> bool:
        return not is_loopback(host)
