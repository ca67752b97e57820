"""The worker thread that makes the `reach-ahead` policy's cover cycles during a flight.

The planning core starts no thread (it does no I/O, tests/house); the shell hands the planner
this runner, so a cycle is made while the rounds are flown and the round loop, which waits for
each plan, does not wait for it (core/policy_reach_ahead.py says which round plays it). One
daemon thread runs the jobs in the order given: cycles are numpy and HiGHS work that lets the
loop's thread run (measured: a 10 ms ticker stayed under 17 ms apart while the slowest family
cycle was made). The swarm closes its runner when it closes (`close`): the jobs not started are
cancelled and the thread ends after the one it is making, so no worker outlives its swarm by
more than one cycle. At the process's exit the runner is closed and that last cycle waited for
(`EXIT_WAIT_S` at most), whether or not its swarm was: a daemon thread stopped by the
interpreter's finalization in the middle of HiGHS's C++ aborted the process ("terminate called
without an active exception", exit 134), as a `run` refused before its flight did 4 times in 6
once `reach-cheap`, whose cycles start as its planner is made, became the default.
"""

from __future__ import annotations

import atexit
import queue
import threading
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any, TypeVar

__all__ = ["EXIT_WAIT_S", "ThreadJobs"]

EXIT_WAIT_S = 120.0  # the cycle being made at exit, waited for at most this long

T = TypeVar("T")


class ThreadJobs:
    def __init__(self) -> None:
        self._jobs: queue.SimpleQueue[tuple[Future[Any], Callable[..., Any], tuple[Any, ...]] | None] = \
            queue.SimpleQueue()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()
        self._closed = False

    def close(self) -> None:
        """Cancel the jobs not started and let the thread end after the current one."""
        with self._lock:
            self._closed = True
            self._jobs.put(None)  # wakes the thread if it waits; it stops there

    def submit(self, fn: Callable[..., T], *args: Any) -> Future[T]:
        job: Future[T] = Future()
        with self._lock:
            if self._closed:
                job.cancel()  # a planner asking after its swarm closed: nobody will play it
                return job
            self._jobs.put((job, fn, args))
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="cover-cycle", daemon=True)
                self._thread.start()
                atexit.register(self._at_exit)
        return job

    def _at_exit(self) -> None:
        self.close()
        if self._thread is not None:
            self._thread.join(EXIT_WAIT_S)

    def _run(self) -> None:
        while True:
            item = self._jobs.get()
            if item is None or self._closed:
                if item is not None:
                    item[0].cancel()
                self._drain()
                return
            job, fn, args = item
            if not job.set_running_or_notify_cancel():
                continue
            try:
                job.set_result(fn(*args))
            except BaseException as exc:  # the round that plays it raises it (Future.result)
                job.set_exception(exc)

    def _drain(self) -> None:
        while True:
            try:
                item = self._jobs.get_nowait()
            except queue.Empty:
                return
            if item is not None:
                item[0].cancel()
