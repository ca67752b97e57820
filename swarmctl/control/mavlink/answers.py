"""A MAVSDK command whose answer comes back to the event loop without a worker thread.

MAVSDK's blocking calls each hold one of the loop's executor threads for the command's round
trip. A round sends every goto at once, so at 250 UAVs 250 threads were woken, each needing
the GIL once to start the call and once to hand its result back, while the loop (holding the
GIL) was still sending the rest and reading the guards' datagrams: the hand-over from the
loop to the thread alone took 54 to 141 ms at the median of a round's gotos. MAVSDK's
asynchronous calls return at once instead; the answer comes on MAVSDK's callback thread,
which only schedules it on the loop (`call_soon_threadsafe`), so the loop sends a command in
its own thread and wakes no other.

MAVSDK's Python plugin keeps every callback it wraps alive in a list, for as long as the plugin
lives (the C library calls back through it). `Answers` takes a callback out of that list once
it has answered and `RELEASE_AFTER_WALL_S` have passed since (its thread may still be
returning through the wrapper when the loop sees the answer); one that never answered stays.
"""

from __future__ import annotations

import asyncio
import time
from collections import deque
from collections.abc import Callable
from typing import Any

__all__ = ["Answers", "RELEASE_AFTER_WALL_S"]

RELEASE_AFTER_WALL_S = 1.0
Callback = Callable[[Any, Any], None]  # (result, user data), on MAVSDK's thread


class Answers:
    """`callbacks` is the plugin's list of live callbacks (None: nothing to release),
    `succeeded(result)` says whether a result is a success, `failure(result, name)` builds the
    exception a failed one raises."""

    def __init__(self, callbacks: list[Any] | None, succeeded: Callable[[Any], bool],
                 failure: Callable[[Any, str], Exception], wall_s: Callable[[], float] = time.monotonic):
        self._callbacks = callbacks
        self._succeeded = succeeded
        self._failure = failure
        self._wall_s = wall_s
        self._answered: deque[tuple[float, Any]] = deque()  # (when, the plugin's wrapper)

    def send(self, name: str, start: Callable[[Callback], None]) -> asyncio.Future[None]:
        """Start the command (`start(callback)` calls the plugin's `*_async`) from the loop's
        thread; the future ends when MAVSDK answers: None, or the failure raised."""
        loop = asyncio.get_running_loop()
        done: asyncio.Future[None] = loop.create_future()
        self.release()
        wrapper: list[Any] = []

        def settle(result: Any) -> None:
            if wrapper:
                self._answered.append((self._wall_s(), wrapper[0]))
            if done.done():  # given up on (a timeout): the answer came too late
                return
            if self._succeeded(result):
                done.set_result(None)
            else:
                done.set_exception(self._failure(result, name))

        def answered(result: Any, _user_data: Any) -> None:
            try:
                loop.call_soon_threadsafe(settle, result)
            except RuntimeError:  # the loop is closed: nobody waits any more
                pass

        held = len(self._callbacks) if self._callbacks is not None else 0
        start(answered)
        if self._callbacks is not None and len(self._callbacks) == held + 1:
            wrapper.append(self._callbacks[-1])  # the loop's thread is the only one that appends
        return done

    def release(self) -> None:
        """Drop the wrappers of the commands answered long enough ago."""
        now = self._wall_s()
        while self._answered and now - self._answered[0][0] >= RELEASE_AFTER_WALL_S:
            _, wrapper = self._answered.popleft()
            if self._callbacks is not None:
                try:
                    self._callbacks.remove(wrapper)
                except ValueError:
                    pass

    @property
    def held(self) -> int:
        """Wrappers the plugin still holds (tests, and a look at a long run)."""
        return len(self._callbacks) if self._callbacks is not None else 0
