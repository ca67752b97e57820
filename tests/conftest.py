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
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from sitl_stub.ports import PortLease, lease_consecutive_udp_ports, lease_tcp_ports, lease_udp_ports

pytest_plugins = ["pytester"]  # tests/plugin run pytest on test files of their own

_leases: list[PortLease] = []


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
