"""Shared test fixtures.

UDP ports: a second bind of a UDP port succeeds silently and steals traffic, so every test
that opens sockets takes leased ports instead of fixed numbers (sitl_stub/ports.py: below the
kernel's ephemeral range, checked free, held by a TCP token): pytest-xdist workers and other
runs on the machine never get the same port, and no socket bound to port 0 is handed one. The
leases a test took are released when it ends.

`px4_stub` (sitl_stub/pytest_plugin.py) is the fixture for tests that fly the stub: installed
(`pip install -e '.[test]'`) its entry point loads it; with `-p no:sitl_stub`, or from an install
made before the entry point existed, pytest_configure below loads the same module by its module
name, so the suite runs either way.

Kinds: every test is `unit` or `flight`, never both, never neither (tests/README.md). `flight`
opens sockets: it lives in a flight folder (FLIGHT_FOLDERS: the controller flown against the
stub, the stub's own tests, the pytest plugin's), or it takes a port (`udp_ports`, `px4_stub`),
or its module says `pytestmark = pytest.mark.flight`. Everything else is `unit` and runs with
internet sockets refused, so a unit test that reaches for the network fails instead of
quietly becoming a slow, port-hungry one.
"""

from __future__ import annotations

import socket
from collections.abc import Iterator
from pathlib import Path

import pytest

from sitl_stub.ports import PortLease, lease_consecutive_udp_ports, lease_tcp_ports, lease_udp_ports

pytest_plugins = ["pytester"]  # tests/plugin run pytest on test files of their own

_leases: list[PortLease] = []

TESTS = Path(__file__).resolve().parent
KINDS = ("unit", "flight")
FLIGHT_FOLDERS = (("control", "flight"), ("stub",), ("plugin",))
PORT_FIXTURES = frozenset({"udp_ports", "px4_stub"})


def free_udp_ports(count: int, *, consecutive: bool = False) -> list[int]:
    """`count` distinct UDP ports nobody listens on, leased until the current test ends;
    `consecutive`: a run base..base+count-1 (a CLI's --base-port), every one of them leased."""
    lease = lease_consecutive_udp_ports(count) if consecutive else lease_udp_ports(count)
    _leases.append(lease)
    return list(lease.ports)


def free_tcp_ports(count: int) -> list[int]:
    """`count` distinct TCP ports for a test's servers, leased as `free_udp_ports` leases its own."""
    lease = lease_tcp_ports(count)
    _leases.append(lease)
    return list(lease.ports)


@pytest.fixture(autouse=True)
def _release_port_leases() -> Iterator[None]:
    yield
    while _leases:
        _leases.pop().release()


def pytest_configure(config: pytest.Config) -> None:
    if not config.pluginmanager.has_plugin("sitl_stub"):
        config.pluginmanager.import_plugin("sitl_stub.pytest_plugin")


@pytest.fixture
def udp_ports():
    """A callable: `udp_ports(n)` gives n fresh UDP ports for this test."""
    return free_udp_ports


def kind_of(item: pytest.Item) -> str:
    """`flight` or `unit` by the rule in this module's docstring (an explicit marker wins)."""
    own = [name for name in KINDS if item.get_closest_marker(name) is not None]
    if own:
        return own[0]
    parts = item.path.resolve().relative_to(TESTS).parts
    in_flight_folder = any(parts[: len(folder)] == folder for folder in FLIGHT_FOLDERS)
    takes_a_port = not PORT_FIXTURES.isdisjoint(getattr(item, "fixturenames", ()))
    return "flight" if in_flight_folder or takes_a_port else "unit"


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if item.path.resolve().is_relative_to(TESTS):
            item.add_marker(kind_of(item))
    wrong = [item.nodeid for item in items if item.path.resolve().is_relative_to(TESTS)
             and sum(item.get_closest_marker(name) is not None for name in KINDS) != 1]
    if wrong:
        raise pytest.UsageError("tests marked both unit and flight (tests/README.md says which is which): "
                                + ", ".join(wrong[:10]))


class _NoNetwork(socket.socket):
    def __init__(self, family: int = -1, type: int = -1, proto: int = -1, fileno: int | None = None):
        if fileno is None and family in (-1, socket.AF_INET, socket.AF_INET6):
            raise AssertionError("a unit test opened a network socket: make it a flight test (tests/README.md)")
        super().__init__(family, type, proto, fileno)


@pytest.fixture(autouse=True)
def _unit_tests_have_no_network(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Local AF_UNIX pairs stay allowed: asyncio's event loop wakes itself through one."""
    if request.node.get_closest_marker("unit") is not None:
        monkeypatch.setattr(socket, "socket", _NoNetwork)
    yield
