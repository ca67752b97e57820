"""Run a flight's event loop so that a MAVSDK call nobody answers cannot hold the process.

mavsdk.asyncio runs MAVSDK's blocking calls (a fence download, a parameter, a stream rate) in the
loop's default executor, and swarmctl bounds every await of them. But a bounded await only stops
waiting: the executor's thread stays in MAVSDK until the call returns, and one whose vehicle is
gone may never return. `asyncio.run` then waits for that thread as it closes the loop (Python
3.11's `shutdown_default_executor` has no timeout), and `concurrent.futures` joins its threads
again at the interpreter's exit: the test flight of the bundled patrol hung for good after its
summary, its last UAV's fence download (a rejoin's preflight as the patrol's time ran out)
stuck in a thread. Here each such call runs in a daemon thread of its own, and closing the loop
waits for none of them.
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Callable, Coroutine
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, TypeVar

__all__ = ["DaemonCalls", "run_flight"]

T = TypeVar("T")


class DaemonCalls(ThreadPoolExecutor):
    """Each call in a daemon thread of its own; `shutdown` waits for none (see the module). A
    ThreadPoolExecutor only in name (the loop takes no other kind): no pool, no worker is made."""

    def submit(self, fn: Callable[..., T], /, *args: Any, **kwargs: Any) -> Future[T]:
        done: Future[T] = Future()

        def work() -> None:
            if not done.set_running_or_notify_cancel():
                return
            try:
                done.set_result(fn(*args, **kwargs))
            except BaseException as exc:  # the awaiting side raises it
                done.set_exception(exc)
        threading.Thread(target=work, name="mavsdk-call", daemon=True).start()
        return done

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        return None  # a call MAVSDK never answers must not hold the loop's close or the exit


def run_flight(main: Coroutine[Any, Any, T]) -> T:
    """`asyncio.run(main)` with `DaemonCalls` as the loop's default executor."""
    with asyncio.Runner() as runner:
        runner.get_loop().set_default_executor(DaemonCalls())
        return runner.run(main)
