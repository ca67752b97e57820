"""Shared test fixtures.

UDP ports: a second bind of a UDP port succeeds silently and steals traffic, so every test
that opens sockets takes fresh ports from the kernel's ephemeral range instead of fixed numbers.
Several test processes (developers, CI) may run on one machine at once; asking the kernel is the
only allocation that cannot collide with them.

`px4_stub` (sitl_stub/pytest_plugin.py) is the fixture for tests that fly the stub: installed
(`pip install -e '.[test]'`) its entry point loads it; with `-p no:sitl_stub`, or from an install
made before the entry point existed, pytest_configure below loads the same module by its module
name, so the suite runs either way.
"""

from __future__ import annotations

import socket

import pytest

pytest_plugins = ["pytester"]  # tests/plugin run pytest on test files of their own


def free_udp_ports(count: int) -> list[int]:
    """Return `count` distinct UDP ports that were free a moment ago on 127.0.0.1."""
    sockets = []
    try:
        for _ in range(count):
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind(("127.0.0.1", 0))
            sockets.append(sock)
        return [s.getsockname()[1] for s in sockets]
    finally:
        for sock in sockets:
            sock.close()


def pytest_configure(config: pytest.Config) -> None:
    if not config.pluginmanager.has_plugin("sitl_stub"):
        config.pluginmanager.import_plugin("sitl_stub.pytest_plugin")


@pytest.fixture
def udp_ports():
    """A callable: `udp_ports(n)` gives n fresh UDP ports for this test."""
    return free_udp_ports
