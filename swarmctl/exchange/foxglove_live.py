"""`swarmctl run --foxglove [HOST:]PORT`: the run log's records streamed live to Foxglove over
the foxglove-sdk WebSocket server, as the same topics `export-mcap` writes (foxglove_topics.py).

It sits on the logging path, so it must never hold up or take down flight supervision:
- `offer()` (called by the recorder for every record) only appends to a bounded queue; when
  the queue is full the record is dropped and counted (`dropped`), the flight never waits;
- `run()` drains the queue in its own task, maps each record and hands the messages to the
  SDK, whose server sends from its own threads with a bounded backlog per client (slow
  clients lose messages there, not here);
- any exception while mapping or sending is contained: logged once, the stream stops, the
  flight goes on (`failed` says why).
The map is sent again with every round, so a client that connects mid-flight still sees it.
"""

from __future__ import annotations

import asyncio
import json
import logging
from collections import deque
from typing import Any

from ..errors import ExitCode, SwarmctlError
from .foxglove_topics import Message, TopicMapper, schema_for, stamp_ns

__all__ = ["FoxgloveLive", "parse_foxglove_address", "FoxgloveUnavailable"]

_log = logging.getLogger(__name__)

QUEUE_RECORDS = 2000  # a few minutes of 2 Hz samples of a large swarm; older ones are never dropped first
BACKLOG_MESSAGES = 1000  # per connected client, inside the SDK


class FoxgloveUnavailable(SwarmctlError, RuntimeError):
    """The foxglove-sdk package is not installed."""

    exit_code = ExitCode.INPUT


def parse_foxglove_address(text: str) -> tuple[str, int]:
    """`PORT` or `HOST:PORT` -> (host, port); ValueError with one line when it is neither."""
    host, sep, port_text = text.rpartition(":")
    host = host if sep else "127.0.0.1"
    try:
        port = int(port_text)
    except ValueError:
        raise ValueError(f"--foxglove {text}: not [HOST:]PORT (e.g. 8765 or 0.0.0.0:8765)") from None
    if not 1 <= port <= 65535 or not host:
        raise ValueError(f"--foxglove {text}: not [HOST:]PORT with a port 1-65535 (e.g. 8765 or 0.0.0.0:8765)")
    return host, port


class FoxgloveLive:
    def __init__(self, host: str, port: int, *, queue_records: int = QUEUE_RECORDS) -> None:
        self.host, self.port = host, port
        self._queue: deque[dict[str, Any]] = deque()
        self._limit = queue_records
        self._wake = asyncio.Event()
        self._mapper = TopicMapper()
        self._channels: dict[str, Any] = {}
        self._server: Any = None
        self._context: Any = None
        self._foxglove: Any = None
        self.dropped = 0
        self.sent = 0
        self.failed: str | None = None

    def start(self) -> None:
        """Open the server (OSError when the port is taken, FoxgloveUnavailable without the SDK)."""
        try:
            import foxglove
        except ImportError:
            raise FoxgloveUnavailable("--foxglove needs the foxglove-sdk package: "
                                      "pip install 'swarmctl[foxglove]' (or pip install foxglove-sdk)") from None
        self._foxglove = foxglove
        self._context = foxglove.Context()  # its own channels: nothing shared with other users of the SDK
        try:
            self._server = foxglove.start_server(name="swarmctl", host=self.host, port=self.port,
                                                 context=self._context, message_backlog_size=BACKLOG_MESSAGES)
        except Exception as exc:  # noqa: BLE001 - the SDK reports a taken port as its own error type
            raise OSError(f"cannot serve on {self.host}:{self.port}: {exc}") from None
        self.port = int(self._server.port)

    def offer(self, record: dict[str, Any]) -> None:
        """Queue one record for the stream; never blocks, never raises."""
        if self.failed is not None or self._server is None:
            return
        if len(self._queue) >= self._limit:
            self.dropped += 1
            return
        self._queue.append(record)
        self._wake.set()

    async def run(self) -> None:
        """Drain the queue until cancelled."""
        while True:
            await self._wake.wait()
            self._wake.clear()
            while self._queue and self.failed is None:
                rec = self._queue.popleft()
                try:
                    self._send(rec)
                except Exception as exc:  # noqa: BLE001 - a broken stream must not end the flight
                    self.failed = f"{type(exc).__name__}: {exc}"
                    self._queue.clear()
                    _log.error("foxglove stream stopped (the flight goes on): %s", self.failed)
                await asyncio.sleep(0)  # a long backlog yields to the flight between records

    async def drain(self, timeout_s: float = 2.0) -> None:
        """Let the stream send what is queued (the summary), for at most `timeout_s` wall seconds."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout_s
        while self._queue and self.failed is None and loop.time() < deadline:
            await asyncio.sleep(0.02)

    def _send(self, rec: dict[str, Any]) -> None:
        messages = self._mapper.feed(rec)
        if rec.get("type") == "round" and self._mapper.last_map is not None:
            messages = [self._mapper.last_map, *messages]
        for msg in messages:
            self._log(msg)

    def _log(self, message: Message) -> None:
        topic, t_s, data = message
        channel = self._channels.get(topic)
        if channel is None:
            fg = self._foxglove
            name, schema = schema_for(topic)
            channel = fg.Channel(topic, schema=fg.Schema(name=name, encoding="jsonschema",
                                                         data=json.dumps(schema).encode()),
                                 message_encoding="json", context=self._context)
            self._channels[topic] = channel
        channel.log(data, log_time=stamp_ns(t_s))
        self.sent += 1

    def close(self) -> None:
        if self._server is not None:
            try:
                self._server.stop()
            except Exception as exc:  # noqa: BLE001 - closing is best effort at the end of a run
                _log.warning("foxglove server stop: %s", exc)
            self._server = None
        if self.dropped:
            _log.warning("foxglove stream: %d records dropped (the client or this machine was too slow)",
                         self.dropped)
