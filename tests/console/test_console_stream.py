"""The event stream under a client that never reads, on a real uvicorn server in this process:
events keep being fed without waiting, the stalled client's queue never holds more than its
bound, it is cut off once a send has waited SEND_TIMEOUT_S, and a client that reads still gets
every event it has room for."""

from __future__ import annotations

import asyncio
import inspect
import json
import time

import pytest

from swarmctl.control import events as ev
from tests.conftest import free_tcp_ports

from .test_console_api import _stalled_websocket

websockets = pytest.importorskip("websockets")
pytest.importorskip("uvicorn")

TOKEN = "stream-test-token-0123456789abcdef"
pytestmark = pytest.mark.flight  # a real server and real clients: sockets


@pytest.mark.timeout(120)
async def test_a_client_that_never_reads_is_cut_off_and_holds_no_more_than_its_queue() -> None:
    from swarmctl.console.app import SEND_TIMEOUT_S, build_app
    from swarmctl.console.auth import RateLimit, TokenCheck
    from swarmctl.console.server import _uvicorn
    from swarmctl.console.view import SUBSCRIBER_QUEUE, ConsoleView

    (port,) = free_tcp_ports(1)
    view = ConsoleView(None)  # type: ignore[arg-type]  # the stream reads only the events fed to it
    uvicorn, server_class = _uvicorn()
    server = server_class(uvicorn.Config(build_app(view, TokenCheck(TOKEN), RateLimit(100.0, 100)), host="127.0.0.1",
                                         port=port, lifespan="off", log_level="warning"))
    serving = asyncio.create_task(server.serve())
    try:
        while not server.started:
            await asyncio.sleep(0.02)
        stalled = await asyncio.to_thread(_stalled_websocket, port, TOKEN)
        while not view.subscribers:
            await asyncio.sleep(0.02)
        (stalled_sub,) = view.subscribers
        async with websockets.connect(f"ws://127.0.0.1:{port}/api/events?token={TOKEN}") as reader:
            while len(view.subscribers) < 2:
                await asyncio.sleep(0.02)
            got: list[dict[str, object]] = []

            async def read() -> None:
                while True:
                    got.append(json.loads(await reader.recv()))

            reading = asyncio.create_task(read())
            big = {f"uav{i}": i for i in range(400)}  # ~6 KB of JSON an event
            most_queued = 0
            t_end = time.monotonic() + SEND_TIMEOUT_S + 5.0
            n = 0
            while time.monotonic() < t_end and len(view.subscribers) == 2:
                view.feed(ev.RoundPlanned(float(n), n, "uav1", (0, 1), big))
                most_queued = max(most_queued, *(s.queue.qsize() for s in view.subscribers))
                n += 1
                await asyncio.sleep(0.001)
            while len(view.subscribers) > 1 and time.monotonic() < t_end + SEND_TIMEOUT_S:
                view.feed(ev.RoundPlanned(float(n), n, "uav1", (0, 1), big))
                n += 1
                await asyncio.sleep(0.01)
            assert stalled_sub not in view.subscribers and len(view.subscribers) == 1, \
                "the client that never reads was not cut off"
            assert most_queued <= SUBSCRIBER_QUEUE
            # feeding cannot wait for a client: it is a plain call (no await in it), its offer a put_nowait
            # (a time bound on it failed on a loaded machine: 65 ms once, all of it the machine)
            assert not inspect.iscoroutinefunction(view.feed)
            assert stalled_sub.dropped > 0  # it fell behind: its oldest events went, not memory
            # the reading client still gets the events fed after the stalled one was cut off
            last = n
            view.feed(ev.RoundPlanned(float(last), last, "uav1", (0, 1), {}))
            for _ in range(200):
                if got and got[-1].get("round") == last:
                    break
                await asyncio.sleep(0.02)
            assert got[-1]["round"] == last and got[-1]["type"] == "RoundPlanned"
            reading.cancel()
        stalled.close()
    finally:
        view.close_streams()  # as Console.stop(): the handlers waiting for an event end
        server.should_exit = True
        await asyncio.wait_for(serving, 10)
