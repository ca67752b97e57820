"""A Fleet on a thread of its own, for code that does not run on the fleet's event loop.

    with BackgroundFleet.launch(count=2, speed_factor=5) as stub:
        mavsdk_or_pymavlink_client(stub.urls[0])
        stub.inject(1, "link_loss", duration_s=30)
        stub.clock.wait_until(lambda: stub.state(1).mode == FlightMode.RTL, timeout_s=120)

A synchronous test, an async test on pytest-asyncio's loop, a blocking pymavlink loop or MAVSDK
call: none of them may starve the vehicles, and the vehicles must not wait for the test. So the
fleet gets its own thread and event loop, and every call into it (inject, state, ...) runs on
that thread between two ticks, never halfway through one. The ground-station ports are leased
(ports.py), so fleets in parallel processes never share a port.

Exceptions the stub swallows to keep flying (a vehicle's tick, a datagram handler) are logged;
the ones logged on this fleet's thread are kept, and close() returns them with anything else that
went wrong, so a test harness can fail the test (pytest_plugin.py does).
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import logging
import threading
from collections.abc import Callable, Coroutine, Iterable, Mapping
from typing import Any, TypeVar

from .autopilot import VehicleTruth
from .faults import Fault, FaultKind
from .fleet import DEFAULT_HOME, Fleet, grid_specs
from .ports import PortLease, lease_udp_ports
from .radio import Route
from .radio_link import RadioCounts, RadioSettings
from .sim_clock import SimClock

T = TypeVar("T")
CALL_TIMEOUT_S = 10.0  # a call into the fleet's thread waits at most this long (it takes microseconds)


class _ThreadErrors(logging.Handler):
    """ERROR records logged on one thread: the fleet's own failures, not another fleet's."""

    def __init__(self) -> None:
        super().__init__(logging.ERROR)
        self.thread_id: int | None = None
        self.records: list[str] = []
        self.setFormatter(logging.Formatter("%(name)s: %(message)s"))

    def emit(self, record: logging.LogRecord) -> None:
        if record.thread == self.thread_id:
            self.records.append(self.format(record))


class BackgroundFleet:
    def __init__(self, fleet: Fleet, lease: PortLease | None = None) -> None:
        self.fleet = fleet
        self.clock = SimClock(fleet.clock)
        self._lease = lease
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._serve, name="sitl_stub.fleet", daemon=True)
        self._errors = _ThreadErrors()
        self._closed = False

    @classmethod
    def launch(
        cls,
        count: int = 1,
        *,
        speed_factor: float = 1.0,
        home: tuple[float, float, float] | None = None,
        spacing_m: float = 2.0,
        faults: Iterable[Mapping[str, Any] | Fault] = (),
        params: Mapping[str, float] | None = None,
        radio: RadioSettings | Mapping[str, Any] | None = None,
    ) -> BackgroundFleet:
        """`count` vehicles, sysids 1..count, vehicle i spacing_m * i metres east of `home`
        (lat_deg, lon_deg, alt_amsl_m; PX4 SITL's spawn point by default), each sending to a
        leased UDP port; `faults` scheduled by their at_s; `params` PX4 defaults for all;
        `radio` the radio medium (radio_link.RadioSettings or its fields; None: none)."""
        if count < 1:
            raise ValueError(f"count must be >= 1, got {count}")
        lease = lease_udp_ports(count)
        try:
            specs = grid_specs(
                count, home=DEFAULT_HOME if home is None else home, spacing_m=spacing_m,
                ports=lease.ports, params=params,
            )
            background = cls(Fleet(specs, speed_factor=speed_factor, faults=faults, radio=radio), lease)
        except BaseException:
            lease.release()
            raise
        background.start()
        return background

    # ----- lifecycle ------------------------------------------------------------------------

    def start(self) -> None:
        logging.getLogger("sitl_stub").addHandler(self._errors)
        self._thread.start()
        try:
            self._run(self.fleet.start())
        except BaseException:
            self.close()
            raise

    def close(self, timeout_s: float = CALL_TIMEOUT_S) -> list[str]:
        """Stop the vehicles and the thread and release the ports. Returns what went wrong while
        the fleet ran (logged failures, a dead ticker, a thread that would not stop); [] if nothing."""
        if self._closed:
            return []
        self._closed = True
        problems: list[str] = []
        try:
            if self._thread.is_alive():
                try:
                    self._run(self.fleet.stop(), timeout_s)
                except Exception as exc:  # noqa: BLE001 - reported, and the rest still gets stopped
                    problems.append(f"sitl_stub: stopping the fleet raised {exc!r}")
                self._loop.call_soon_threadsafe(self._loop.stop)
                self._thread.join(timeout_s)
                if self._thread.is_alive():
                    problems.append(f"sitl_stub: the fleet's thread did not stop within {timeout_s:g} s")
        finally:
            logging.getLogger("sitl_stub").removeHandler(self._errors)
            if self._lease is not None:
                self._lease.release()
        return self._errors.records + problems

    def __enter__(self) -> BackgroundFleet:
        return self

    def __exit__(self, *exc: object) -> None:
        problems = self.close()
        if problems and exc[0] is None:
            raise RuntimeError("\n".join(problems))

    def _serve(self) -> None:
        self._errors.thread_id = threading.get_ident()
        asyncio.set_event_loop(self._loop)
        try:
            self._loop.run_forever()
        finally:
            self._loop.run_until_complete(self._loop.shutdown_asyncgens())
            self._loop.close()

    def _run(self, coro: Coroutine[Any, Any, T], timeout_s: float = CALL_TIMEOUT_S) -> T:
        future = asyncio.run_coroutine_threadsafe(coro, self._loop)
        try:
            return future.result(timeout_s)
        except concurrent.futures.TimeoutError:
            future.cancel()
            raise TimeoutError(f"sitl_stub: the fleet's thread did not answer within {timeout_s:g} s") from None

    # ----- calls into the fleet -------------------------------------------------------------

    def call(self, fn: Callable[[Fleet], T]) -> T:
        """fn(fleet) on the fleet's thread, between two ticks; its result or its exception.
        The way to read or change anything the methods below do not cover."""
        if self._closed or threading.get_ident() == self._errors.thread_id:
            return fn(self.fleet)  # nothing else runs the fleet now
        future: concurrent.futures.Future[T] = concurrent.futures.Future()

        def run() -> None:
            if future.set_running_or_notify_cancel():
                try:
                    future.set_result(fn(self.fleet))
                except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread
                    future.set_exception(exc)

        self._loop.call_soon_threadsafe(run)
        try:
            return future.result(CALL_TIMEOUT_S)
        except concurrent.futures.TimeoutError:
            future.cancel()
            raise TimeoutError(f"sitl_stub: the fleet's thread did not answer within {CALL_TIMEOUT_S:g} s") from None

    @property
    def sysids(self) -> list[int]:
        return self.fleet.sysids

    @property
    def ports(self) -> list[int]:
        """The UDP port each vehicle sends to, where its ground station listens."""
        return [s.gcs_port for s in self.fleet.specs]

    @property
    def urls(self) -> list[str]:
        """One MAVSDK connection URL per vehicle, in sysid order (pymavlink: udpin:0.0.0.0:PORT)."""
        return [f"udpin://0.0.0.0:{port}" for port in self.ports]

    def state(self, sysid: int) -> VehicleTruth:
        """The vehicle's true state (mode, armed, landed state, position, battery, ...), not what
        its telemetry says."""
        return self.call(lambda fleet: fleet.state(sysid))

    def states(self) -> list[VehicleTruth]:
        return self.call(lambda fleet: fleet.states())

    def gcs_heard(self, sysid: int) -> bool:
        """Has the vehicle heard a ground station yet? (Its link-loss failsafe waits for that.)"""
        return self.call(lambda fleet: fleet.gcs_heard(sysid))

    def inject(
        self,
        sysid: int,
        kind: str | FaultKind,
        duration_s: float | None = None,
        *,
        percent: float | None = None,
        direction: str = "both",
        mode: str = "nack",
    ) -> Fault:
        """Start a fault now (kinds and fields: faults.py). duration_s is simulated seconds;
        None lasts until clear(). In force when this returns."""
        return self.call(
            lambda fleet: fleet.inject(
                sysid, kind, duration_s=duration_s, percent=percent, direction=direction, mode=mode
            )
        )

    def clear(self, sysid: int, kind: str | FaultKind) -> None:
        """End a lasting fault early (a crash stays)."""
        self.call(lambda fleet: fleet.clear(sysid, kind))

    def schedule(self, fault: Mapping[str, Any] | Fault) -> Fault:
        """Queue a fault for its at_s (simulated seconds since the fleet started)."""
        return self.call(lambda fleet: fleet.schedule(fault))

    def radio_counts(self) -> dict[int, RadioCounts]:
        """Per vehicle, what the radio medium delivered and dropped each way ({} without one)."""
        return self.call(lambda fleet: fleet.radio_counts())

    def radio_route(self, sysid: int) -> Route | None:
        """The vehicle's path of radios to the base now (`.hops`, `.path`), None when not joined."""
        return self.call(lambda fleet: fleet.radio_route(sysid))

    def local_address(self, sysid: int) -> tuple[str, int]:
        """The vehicle's own UDP address (for a `udpout` client)."""
        return self.call(lambda fleet: fleet.local_address(sysid))
