"""Shared test fixtures.

UDP ports: a second bind of a UDP port succeeds silently and steals traffic, so every test
that opens sockets takes fresh ports from the kernel's ephemeral range instead of fixed numbers.
Several test processes (developers, CI) may run on one machine at once; asking the kernel is the
only allocation that cannot collide with them.
"""

from __future__ import annotations

import socket

import pytest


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


@pytest.fixture
def udp_ports():
    """A callable: `udp_ports(n)` gives n fresh UDP ports for this test."""
    return free_udp_ports
