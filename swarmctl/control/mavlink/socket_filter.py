"""Socket filters that drop MAVLink datagrams in the kernel (Linux; elsewhere a no-op).

Each datagram the kernel drops is one the event loop is not woken up for, reads and drops in
Python. Three classic BPF programs, each matching only one unsigned MAVLink 2 frame alone in its
datagram (what MAVSDK and the stub send, one message per datagram); anything else (signed,
MAVLink 1, several frames packed in one datagram as PX4 does) is queued and screened in Python as
before, so a filter can only save work, never change what the guard or the census decides.

- `ping_filter`, on a guard's MAVSDK-side socket: MAVSDK pings "to all" from every System on
  every connection, N vehicles make N * N / 5 ping requests a second into the guards (12,500 at
  250 UAVs). While a guard holds pings, this drops exactly what `guard.is_ping_request`
  recognises: a PING with both targets 0 (trimmed away, so a payload of at most 12 bytes).
- `stream_filter`, on a guard's vehicle-side socket: the streams a PX4 sends that no decision
  reads (telemetry.UNREAD_MSG_IDS). The controller switches most of them off once connected, but
  until then a PX4's onboard link sends them at its full rates (about three quarters of its
  datagrams: 40,000 a second at 250 UAVs), while the rest of the fleet is connecting.
- `heartbeat_filter`, on a port census's socket (census.py): the census reads HEARTBEATs only,
  and hears each port before the controller can switch any stream off, so a fleet on PX4's
  onboard rates sends it some 50,000 datagrams a second at 250 UAVs. It keeps a HEARTBEAT and
  drops any other message's frame alone and unsigned in its datagram.
"""

from __future__ import annotations

import ctypes
import socket
import struct
import sys
from collections.abc import Iterable
from typing import Any

__all__ = ["SocketFilter", "heartbeat_filter", "ping_filter", "stream_filter"]

_SO_ATTACH_FILTER, _SO_DETACH_FILTER = 26, 27  # <asm-generic/socket.h>
_UDP_HEADER = 8  # a UDP socket's filter sees the datagram from its UDP header on
_FRAME_OVERHEAD = 12  # MAVLink 2: header 10 + checksum 2, unsigned

# (code, jump if true, jump if false, k); jumps count the instructions after this one
_LDB, _LDH, _JEQ_K, _JGT_K, _JEQ_X, _ADD_K, _TAX, _RET_K = 0x30, 0x28, 0x15, 0x25, 0x1D, 0x04, 0x07, 0x06
_DROP, _KEEP = 0, 0xFFFFFFFF
_MAX_IDS = 200  # a jump is one byte: the first test's to the returns passes every id's test
_P = _UDP_HEADER
Program = tuple[tuple[int, int, int, int], ...]

_PING_PROGRAM: Program = (
    (_LDB, 0, 0, _P + 0), (_JEQ_K, 0, 11, 0xFD),  # MAVLink 2
    (_LDB, 0, 0, _P + 7), (_JEQ_K, 0, 9, 4),  # message id 4 (PING): low byte 4,
    (_LDH, 0, 0, _P + 8), (_JEQ_K, 0, 7, 0),  # the two high bytes 0
    (_LDB, 0, 0, _P + 1), (_JGT_K, 5, 0, 12),  # payload of at most 12 bytes: no target
    (_ADD_K, 0, 0, _UDP_HEADER + _FRAME_OVERHEAD), (_TAX, 0, 0, 0),
    (_LDH, 0, 0, 4), (_JEQ_X, 0, 1, 0),  # the UDP length: that frame alone
    (_RET_K, 0, 0, _DROP),
    (_RET_K, 0, 0, _KEEP),
)


def _frames_program(msg_ids: Iterable[int], *, drop_named: bool = True) -> Program:
    """Of one unsigned MAVLink 2 frame alone in its datagram, drop it when its message id is one
    of `msg_ids` (each below 65,536), or with `drop_named` False when it is none of them; keep
    every other datagram."""
    ids = sorted(set(msg_ids))
    if not 0 < len(ids) <= _MAX_IDS or not all(0 <= m < 1 << 16 for m in ids):
        raise ValueError(f"message ids {ids}: expected 1 to {_MAX_IDS} of them, each below 65536")
    # jump labels: -1 the first return after the head (where an unnamed id falls through),
    # -2 the second (a named id's); -3 keep, whichever of the two that is
    keep = -1 if drop_named else -2
    head: list[tuple[int, int, int, int]] = [
        (_LDB, 0, 0, _P + 0), (_JEQ_K, 0, -3, 0xFD),  # MAVLink 2
        (_LDB, 0, 0, _P + 1), (_ADD_K, 0, 0, _UDP_HEADER + _FRAME_OVERHEAD), (_TAX, 0, 0, 0),
        (_LDH, 0, 0, 4), (_JEQ_X, 0, -3, 0),  # the UDP length: that frame alone, unsigned
        (_LDB, 0, 0, _P + 9), (_JEQ_K, 0, -1, 0),  # the message id's high byte 0, else unnamed
        (_LDH, 0, 0, _P + 7),  # its low two bytes, read big-endian: (low << 8) | middle
    ]
    head += [(_JEQ_K, -2, 0, (m & 0xFF) << 8 | m >> 8) for m in ids]
    to = {-1: len(head), -2: len(head) + 1}
    to[-3] = to[keep]
    out = []
    for i, (code, jt, jf, k) in enumerate(head):
        out.append((code, to[jt] - i - 1 if jt in to else jt, to[jf] - i - 1 if jf in to else jf, k))
    unnamed, named = (_KEEP, _DROP) if drop_named else (_DROP, _KEEP)
    return (*out, (_RET_K, 0, 0, unnamed), (_RET_K, 0, 0, named))


class SocketFilter:
    """Attach / detach one program on one socket; `works` False where the kernel refused it."""

    def __init__(self, sock: Any, program: Program):
        self._sock = sock
        self._code = ctypes.create_string_buffer(b"".join(struct.pack("HBBI", *i) for i in program))
        self._fprog = struct.pack("HL", len(program), ctypes.addressof(self._code))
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
            self.works = False  # the guard screens them in Python then, as before
            return
        self.on = on


def ping_filter(sock: Any) -> SocketFilter:
    return SocketFilter(sock, _PING_PROGRAM)


def stream_filter(sock: Any, msg_ids: Iterable[int]) -> SocketFilter:
    return SocketFilter(sock, _frames_program(msg_ids))


def heartbeat_filter(sock: Any) -> SocketFilter:
    return SocketFilter(sock, _frames_program([0], drop_named=False))  # 0: HEARTBEAT
