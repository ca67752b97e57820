"""The kernel's ping filter drops exactly what the guard calls a ping request, and only while on."""

from __future__ import annotations

import socket
import sys

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from swarmctl.control.mavlink.guard import is_ping_request
from swarmctl.control.mavlink.ping_filter import PingFilter

pytestmark = [pytest.mark.flight,  # loopback sockets, no port of its own (bound to 0)
              pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SO_ATTACH_FILTER is Linux's")]

MAVSDK = mavlink2.MAVLink(None, srcSystem=254, srcComponent=190)


def _pack(msg: object) -> bytes:
    return bytes(msg.pack(MAVSDK))  # type: ignore[attr-defined]


DATAGRAMS = {
    "request": _pack(MAVSDK.ping_encode(123456789, 7, 0, 0)),
    "request, short seq": _pack(MAVSDK.ping_encode(5, 0, 0, 0)),
    "reply": _pack(MAVSDK.ping_encode(1, 1, 1, 1)),
    "reply to a component": _pack(MAVSDK.ping_encode(1, 1, 0, 1)),
    "heartbeat": _pack(MAVSDK.heartbeat_encode(6, 8, 0, 0, 4)),
    "two requests in one datagram": _pack(MAVSDK.ping_encode(123456789, 7, 0, 0)) * 2,
    "command": _pack(MAVSDK.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)),
}


def _kept(receiver: socket.socket, sender: socket.socket, data: bytes) -> bool:
    sender.sendto(data, receiver.getsockname())
    sender.sendto(b"end", receiver.getsockname())  # what the kernel keeps arrives in order
    first = receiver.recv(1024)
    if first == b"end":
        return False
    assert receiver.recv(1024) == b"end"
    return first == data


def test_on_it_drops_the_requests_the_guard_would_and_nothing_else_off_it_drops_nothing() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(2.0)
        f = PingFilter(rx)
        f.set(True)
        assert f.on and f.works
        kept_on = {name: _kept(rx, tx, d) for name, d in DATAGRAMS.items()}
        f.set(False)
        kept_off = {name: _kept(rx, tx, d) for name, d in DATAGRAMS.items()}
    assert kept_on == {name: not is_ping_request(d) for name, d in DATAGRAMS.items()}
    assert sum(not k for k in kept_on.values()) == 2
    assert all(kept_off.values())
