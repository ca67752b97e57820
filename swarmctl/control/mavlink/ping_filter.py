"""A socket filter that drops MAVSDK's ping requests in the kernel (Linux; elsewhere a no-op).

MAVSDK pings "to all" from every System on every connection: N vehicles make N * N / 5 ping
requests a second into the guards (12,500 at 250 UAVs), each woken up, read and dropped in
Python on the event loop (guard.py passes one per interval). While a guard holds pings, this
classic BPF program on its MAVSDK-side socket drops exactly what `guard.is_ping_request`
recognises: one unsigned MAVLink 2 PING alone in its datagram, both targets 0 (trimmed away,
so a payload of at most 12 bytes). Everything else is queued as before.
"""

from __future__ import annotations

import ctypes
import socket
import struct
import sys
from typing import Any

__all__ = ["PingFilter"]

_SO_ATTACH_FILTER, _SO_DETACH_FILTER = 26, 27  # <asm-generic/socket.h>
_UDP_HEADER = 8  # a UDP socket's filter sees the datagram from its UDP header on

# (code, jump if true, jump if false, k); jumps count the instructions after this one
_LDB, _LDH, _JEQ_K, _JGT_K, _JEQ_X, _ADD_K, _TAX, _RET_K = 0x30, 0x28, 0x15, 0x25, 0x1D, 0x04, 0x07, 0x06
_P = _UDP_HEADER
_PROGRAM = (
    (_LDB, 0, 0, _P + 0), (_JEQ_K, 0, 11, 0xFD),  # MAVLink 2
    (_LDB, 0, 0, _P + 7), (_JEQ_K, 0, 9, 4),  # message id 4 (PING): low byte 4,
    (_LDH, 0, 0, _P + 8), (_JEQ_K, 0, 7, 0),  # the two high bytes 0
    (_LDB, 0, 0, _P + 1), (_JGT_K, 5, 0, 12),  # payload of at most 12 bytes: no target
    (_ADD_K, 0, 0, _UDP_HEADER + 12), (_TAX, 0, 0, 0),  # header 10 + checksum 2, unsigned
    (_LDH, 0, 0, 4), (_JEQ_X, 0, 1, 0),  # the UDP length: that frame alone
    (_RET_K, 0, 0, 0),  # drop
    (_RET_K, 0, 0, 0xFFFFFFFF),  # keep
)


class PingFilter:
    """Attach / detach the program on one socket; `works` False where the kernel refused it."""

    def __init__(self, sock: Any):
        self._sock = sock
        self._code = ctypes.create_string_buffer(b"".join(struct.pack("HBBI", *i) for i in _PROGRAM))
        self._fprog = struct.pack("HL", len(_PROGRAM), ctypes.addressof(self._code))
        self.on = False
        self.works = sys.platform.startswith("linux")

    def set(self, on: bool) -> None:
        if on == self.on or not self.works:
            return
        try:
            if on:
                self._sock.setsockopt(socket.SOL_SOCKET, _SO_ATTACH_FILTER, self._fprog)
            else:
                self._sock.setsockopt(socket.SOL_SOCKET, _SO_DETACH_FILTER, 0)
        except OSError:
            self.works = False  # the guard drops them in Python then, as before
            return
        self.on = on
