"""The event bus: a slow reader loses the oldest events, never stalls the flight."""

from __future__ import annotations

import asyncio

from swarmctl.control import events as ev
from swarmctl.control.bus import EventBus


async def test_a_slow_event_reader_loses_the_oldest_events_and_is_told_how_many() -> None:
    bus = EventBus(lambda: 0.0)
    stream = bus.events()
    first = asyncio.ensure_future(stream.__anext__())
    await asyncio.sleep(0)  # the subscriber registers
    for i in range(ev.EVENT_QUEUE_SIZE + 150):
        bus.emit(ev.CoverageReached(float(i), i))
    got = [await first] + [await stream.__anext__() for _ in range(2)]
    # 150 did not fit behind a reader that had not run yet: it hears that first, then the rest
    assert isinstance(got[0], ev.EventsDropped) and got[0].count == 150
    assert got[1:] == [ev.CoverageReached(150.0, 150), ev.CoverageReached(151.0, 151)]
    await stream.aclose()


async def test_closing_the_bus_ends_every_subscription() -> None:
    bus = EventBus(lambda: 0.0)
    seen: list[ev.SwarmEvent] = []

    async def read() -> None:
        async for e in bus.events():
            seen.append(e)

    reader = asyncio.ensure_future(read())
    await asyncio.sleep(0)
    bus.emit(ev.CoverageReached(1.0, 3))
    bus.close()
    await asyncio.wait_for(reader, 1.0)
    assert seen == [ev.CoverageReached(1.0, 3)]
