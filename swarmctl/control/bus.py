"""The event bus: typed events out to every subscriber, never back-pressure into the flight.

Each subscriber has its own bounded queue; a subscriber that falls more than `EVENT_QUEUE_SIZE`
events behind loses the oldest ones (and is told how many through `EventsDropped`) rather than
stalling the flight.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Callable

from . import events as ev

__all__ = ["EventBus"]


class EventBus:
    def __init__(self, now_s: Callable[[], float], size: int = ev.EVENT_QUEUE_SIZE):
        self._now_s = now_s
        self._size = size
        self._subscribers: list[asyncio.Queue[ev.SwarmEvent | None]] = []
        self._dropped: dict[int, int] = {}

    async def events(self) -> AsyncIterator[ev.SwarmEvent]:
        """Typed events from now on, until the bus closes."""
        q: asyncio.Queue[ev.SwarmEvent | None] = asyncio.Queue(self._size)
        self._subscribers.append(q)
        try:
            while True:
                item = await q.get()
                dropped = self._dropped.pop(id(q), 0)
                if dropped:
                    yield ev.EventsDropped(self._now_s(), dropped)
                if item is None:
                    return
                yield item
        finally:
            self._subscribers.remove(q)

    def _put(self, q: asyncio.Queue[ev.SwarmEvent | None], item: ev.SwarmEvent | None) -> None:
        if q.full():
            q.get_nowait()  # the oldest goes: a slow reader must not stall the flight
            self._dropped[id(q)] = self._dropped.get(id(q), 0) + 1
        q.put_nowait(item)

    def emit(self, event: ev.SwarmEvent) -> None:
        for q in self._subscribers:
            self._put(q, event)

    def close(self) -> None:
        for q in self._subscribers:
            self._put(q, None)
