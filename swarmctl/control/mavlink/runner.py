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

The loop is uvloop's where it is installed (a dependency everywhere but Windows): the guards
pass every datagram between a vehicle and MAVSDK through the loop, one receive and one send
each, and uvloop's cost per datagram is a fraction of asyncio's own (BENCHMARKS.md, "uvloop":
the 250-UAV round's dispatch and the controller's CPU, both loops in the same session).
Nothing here depends on which loop it is; the embedded API runs on whatever loop its caller
brings, and the test suite flies most of its flights on asyncio's.
"""

from __future__ import annotations

import asyncio
import importlib.util
import sys
import threading
from collections.abc import Callable, Coroutine
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, TypeVar

from ..collector import freeze_loaded

__all__ = ["DaemonCalls", "LOOPS", "SWITCH_INTERVAL_S", "loop_factory", "loop_name", "run_flight", "settle_process"]

LOOPS = ("uvloop", "asyncio")
# The planner thinks in a thread (context.think) while the loop serves the guards and MAVSDK.
# Every MAVSDK getter or command is a ctypes call, which lets go of the GIL; a thread that is
# computing takes it at once, and the loop gets it back only when the interpreter makes that
# thread hand it over: after Python's default 5 ms. At 250 UAVs (2 to 3 s of planning a round,
# most of it Python) the loop was 150 to 420 ms late then (a stall watchdog sampled the
# planner's `spares.grow` each time). 1 ms makes each such wait a fifth.
SWITCH_INTERVAL_S = 0.001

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


def loop_name(name: str | None = None) -> str:
    """`name` (one of LOOPS), or for None the default: uvloop where it is installed, else asyncio."""
    if name is None:
        return "uvloop" if importlib.util.find_spec("uvloop") is not None else "asyncio"
    if name not in LOOPS:
        raise ValueError(f"unknown event loop {name!r}: one of {', '.join(LOOPS)}")
    return name


def loop_factory(name: str | None = None) -> Callable[[], asyncio.AbstractEventLoop]:
    """What makes `loop_name(name)`'s event loop."""
    name = loop_name(name)
    if name == "asyncio":
        return asyncio.new_event_loop
    if name == "uvloop":
        import uvloop

        return uvloop.new_event_loop
    raise AssertionError(name)


def settle_process() -> None:
    """What a flight's process is set to before it flies (`run_flight`, the flight bench):
    what it has loaded (the mission's world among it) frozen out of the garbage collector's
    walks (collector.freeze_loaded), and the GIL handed over within `SWITCH_INTERVAL_S`."""
    freeze_loaded()
    sys.setswitchinterval(SWITCH_INTERVAL_S)


def run_flight(main: Coroutine[Any, Any, T], loop: str | None = None) -> T:
    """`asyncio.run(main)` on `loop_factory(loop)`'s loop, with `DaemonCalls` as its default
    executor, in a settled process (`settle_process`)."""
    settle_process()
    with asyncio.Runner(loop_factory=loop_factory(loop)) as runner:
        runner.get_loop().set_default_executor(DaemonCalls())
        return runner.run(main)
