"""Unit tests of the flight core and shell: fake links, a manual clock, no network, no sleep.

Every test here runs with `socket.socket` replaced by a subclass that refuses to make an
internet socket, so a test that opens one (or a module that would) fails at once. Local
AF_UNIX pairs stay allowed: asyncio's event loop wakes itself through one.
"""

from __future__ import annotations

import socket
from collections.abc import Iterator

import pytest


class _NoNetwork(socket.socket):
    def __init__(self, family: int = -1, type: int = -1, proto: int = -1, fileno: int | None = None):
        if fileno is None and family in (-1, socket.AF_INET, socket.AF_INET6):
            raise AssertionError("a unit test opened a network socket")
        super().__init__(family, type, proto, fileno)


@pytest.fixture(autouse=True)
def no_network(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.setattr(socket, "socket", _NoNetwork)
    yield
