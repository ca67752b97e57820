"""pytest plugin: the `px4_stub` fixture, PX4-like vehicles for anyone's MAVSDK or pymavlink tests.

Installed with swarmctl as the `pytest11` entry point `sitl_stub`, so pytest loads it by itself;
`pytest -p no:sitl_stub` turns it off. Without the installed entry point: `-p sitl_stub.pytest_plugin`,
or `pytest_plugins = ["sitl_stub.pytest_plugin"]` in the top-level conftest.py.

    async def test_link_loss(px4_stub):
        stub = px4_stub(count=1, speed_factor=5, params={"NAV_DLL_ACT": 2})
        ...connect a client to stub.urls[0], fly...
        stub.inject(1, "link_loss")
        await stub.clock.until(lambda: stub.state(1).mode == FlightMode.RTL, timeout_s=120)

`px4_stub(...)` starts the vehicles (BackgroundFleet.launch: on their own thread, so sync and
async tests alike) and returns the fleet handle: urls, ports, sysids, inject / clear / schedule,
state(sysid), clock, call(fn); with `radio=RadioSettings(range_m=...)` (or a dict of its fields)
datagrams cross a radio medium and `radio_counts()` / `radio_route(sysid)` say what it did.
Call it more than once for several independent fleets. At teardown
every fleet is stopped and its ports released; if a vehicle's code raised while the test ran (a
tick, a datagram handler, the ticker itself), the test errors at teardown with the traceback.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from typing import Any, Protocol

import pytest

from .background import BackgroundFleet
from .faults import Fault
from .radio_link import RadioSettings


class StubFactory(Protocol):
    """The type of the `px4_stub` fixture, for annotating a test's argument."""

    def __call__(
        self,
        count: int = 1,
        speed_factor: float = 1.0,
        home: tuple[float, float, float] | None = None,
        spacing_m: float = 2.0,
        faults: Iterable[Mapping[str, Any] | Fault] = (),
        params: Mapping[str, float] | None = None,
        radio: RadioSettings | Mapping[str, Any] | None = None,
    ) -> BackgroundFleet: ...


@pytest.fixture
def px4_stub() -> Iterator[StubFactory]:
    """A factory: px4_stub(count=1, speed_factor=1.0, home=None, spacing_m=2.0, faults=(),
    params=None, radio=None) starts `count` PX4-like vehicles (sysids 1..count) on free UDP ports and
    returns their handle (sitl_stub.background.BackgroundFleet)."""
    fleets: list[BackgroundFleet] = []

    def start(
        count: int = 1,
        speed_factor: float = 1.0,
        home: tuple[float, float, float] | None = None,
        spacing_m: float = 2.0,
        faults: Iterable[Mapping[str, Any] | Fault] = (),
        params: Mapping[str, float] | None = None,
        radio: RadioSettings | Mapping[str, Any] | None = None,
    ) -> BackgroundFleet:
        fleet = BackgroundFleet.launch(
            count, speed_factor=speed_factor, home=home, spacing_m=spacing_m, faults=faults, params=params,
            radio=radio,
        )
        fleets.append(fleet)
        return fleet

    yield start
    problems = [p for fleet in fleets for p in fleet.close()]
    if problems:
        pytest.fail("a sitl_stub vehicle failed during the test:\n" + "\n".join(problems), pytrace=False)
