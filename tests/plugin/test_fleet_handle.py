"""The handle px4_stub returns, used from this suite's own sync and async tests."""

from __future__ import annotations

import socket
import time
from collections.abc import Callable
from typing import Any

import pytest

from sitl_stub import DEFAULT_HOME, FaultKind, Fleet, grid_specs
from sitl_stub.pytest_plugin import StubFactory
from tests.stub.mavsdk_helpers import distance_m, wait_until


def active(f: Fleet) -> Any:
    return f.vehicle(1).faults


def now_s(f: Fleet) -> float:
    return f.clock.sim_s()


# kind -> (inject keywords, "is it in force?" read on the fleet's thread)
FAULTS: dict[FaultKind, tuple[dict[str, Any], Callable[[Fleet], bool]]] = {
    FaultKind.LINK_LOSS: (
        {"direction": "uplink"}, lambda f: active(f).uplink_lost(now_s(f)) and not active(f).downlink_lost(now_s(f))
    ),
    FaultKind.FREEZE: ({}, lambda f: active(f).frozen(now_s(f))),
    FaultKind.REFUSE_COMMANDS: ({"mode": "no_ack"}, lambda f: active(f).refusing(now_s(f)) == "no_ack"),
    FaultKind.GPS_LOSS: ({}, lambda f: active(f).gps_lost(now_s(f))),
    FaultKind.BATTERY: ({"percent": 30.0}, lambda f: abs(f.state(1).battery_percent - 30.0) < 0.5),
    FaultKind.CRASH: ({}, lambda f: f.state(1).crashed and not f.state(1).armed),
}
ONE_SHOT = {FaultKind.BATTERY, FaultKind.CRASH}  # no duration: they stay as they left the vehicle


def test_every_fault_kind_has_a_case_here() -> None:
    assert set(FAULTS) == set(FaultKind)


@pytest.mark.parametrize("kind", list(FaultKind), ids=lambda k: k.value)
def test_inject_is_in_force_when_it_returns_and_clear_ends_it(px4_stub: StubFactory, kind: FaultKind) -> None:
    stub = px4_stub(speed_factor=10)
    keywords, in_force = FAULTS[kind]
    assert not stub.call(in_force)
    fault = stub.inject(1, kind, **keywords)
    assert fault.kind == kind and fault.sysid == 1
    assert stub.call(in_force)
    stub.clock.wait(5.0)
    assert stub.call(in_force), "no duration: until cleared"
    if kind not in ONE_SHOT:
        stub.clear(1, kind)
        assert not stub.call(in_force)
        stub.inject(1, kind, duration_s=3.0, **keywords)
        took_s = stub.clock.wait_until(lambda: not stub.call(in_force), timeout_s=60, what=f"{kind.value} ends")
        assert took_s >= 3.0 - 0.5  # simulated seconds, whatever the speed factor


def test_link_loss_silences_the_vehicle_on_its_port_until_cleared(px4_stub: StubFactory) -> None:
    stub = px4_stub(speed_factor=5)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs:
        gcs.bind(("0.0.0.0", stub.ports[0]))
        gcs.settimeout(5.0)
        assert gcs.recv(4096)  # it streams to its port unasked
        stub.inject(1, "link_loss")
        gcs.settimeout(0.0)
        _drain(gcs)  # what was in flight before the fault
        gcs.settimeout(1.5)
        with pytest.raises(TimeoutError):
            gcs.recv(4096)
        stub.clear(1, "link_loss")
        gcs.settimeout(5.0)
        assert gcs.recv(4096)


def _drain(sock: socket.socket) -> None:
    time.sleep(0.1)
    try:
        while True:
            sock.recv(4096)
    except BlockingIOError:
        pass


async def test_async_use_with_home_spacing_params_and_two_fleets(px4_stub: StubFactory) -> None:
    home = (DEFAULT_HOME[0] + 0.01, DEFAULT_HOME[1], 500.0)
    stub = px4_stub(count=3, speed_factor=10, home=home, spacing_m=7.0, params={"RTL_RETURN_ALT": 42.0})
    other = px4_stub()
    assert stub.sysids == [1, 2, 3] and other.sysids == [1]
    assert len(set(stub.ports + other.ports)) == 4
    assert stub.urls == [f"udpin://0.0.0.0:{p}" for p in stub.ports]
    one, two, three = stub.states()
    assert distance_m(one.lat_deg, one.lon_deg, home[0], home[1]) < 0.01 and one.alt_amsl_m == pytest.approx(500.0)
    assert distance_m(one.lat_deg, one.lon_deg, two.lat_deg, two.lon_deg) == pytest.approx(7.0, rel=0.01)
    assert distance_m(one.lat_deg, one.lon_deg, three.lat_deg, three.lon_deg) == pytest.approx(14.0, rel=0.01)
    assert stub.call(lambda f: [f.vehicle(s).params["RTL_RETURN_ALT"] for s in f.sysids]) == [42.0] * 3
    assert other.call(lambda f: f.vehicle(1).params["RTL_RETURN_ALT"]) != 42.0
    start_s = stub.clock.now_s()
    await stub.clock.sleep(10.0)
    assert stub.clock.now_s() - start_s >= 10.0
    assert stub.clock.wall_s_for(10.0) == pytest.approx(1.0)


def test_mistakes_raise_in_the_test_not_in_the_fleet(px4_stub: StubFactory) -> None:
    stub = px4_stub(count=2)
    with pytest.raises(ValueError, match="not in the fleet"):
        stub.inject(3, "crash")
    with pytest.raises(ValueError, match="battery fault needs percent"):
        stub.inject(1, "battery")
    with pytest.raises(ValueError):
        stub.inject(1, "lightning")
    with pytest.raises(ValueError, match="count must be >= 1"):
        px4_stub(count=0)
    assert stub.state(1).armed is False  # the fleet is fine after all that


async def test_a_dead_ticker_stops_running_and_stop_still_closes_the_sockets(udp_ports: Any) -> None:
    fleet = Fleet(grid_specs(1, ports=udp_ports(1)))
    await fleet.start()
    assert fleet.running

    def boom() -> None:
        raise RuntimeError("ticker bug")

    fleet._apply_due_faults = boom  # type: ignore[method-assign]
    await wait_until(lambda: not fleet.running, 5.0, "the ticker dies")
    with pytest.raises(RuntimeError, match="ticker bug"):
        await fleet.stop()
    assert fleet._endpoints == {} and not fleet.running
