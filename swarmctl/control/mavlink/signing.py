"""MAVLink 2 message signing on MAVSDK's behalf (MAVSDK 4 cannot sign).

With a UAV's 32-byte secret key, its guard signs every frame MAVSDK sends it and lets through
only frames from the vehicle that carry a valid signature with a fresh timestamp. The scheme is
the MAVLink 2 one (mavlink.io, "Message signing"), which PX4 (since 2026) and pymavlink speak:

  signed frame = header (incompat flag 0x01 set) + payload + CRC + link id (1 byte)
                 + timestamp (6 bytes, 10 us units since 2015-01-01, never going back)
                 + first 6 bytes of SHA-256(key + everything before the signature)

A timestamp at or below the last one seen on the same (link id, sysid, compid) stream is a
replay; a new stream more than a minute behind our clock is refused too.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable

from pymavlink.dialects.v20 import common as mavlink2
from pymavlink.generator.mavcrc import x25crc

__all__ = ["LinkSigner", "now_10us"]

_EPOCH_2015_S = 1420070400
_NEW_STREAM_SLACK = 60 * 100_000  # one minute in 10 us units


def now_10us() -> int:
    return int((time.time() - _EPOCH_2015_S) * 100_000)


class LinkSigner:
    def __init__(self, key: bytes, link_id: int = 0, clock_10us: Callable[[], int] = now_10us):
        if len(key) != 32:
            raise ValueError("a signing key is 32 bytes")
        self.key, self.link_id, self._clock = key, link_id, clock_10us
        self.timestamp = 0  # the last we sent or accepted
        self._streams: dict[tuple[int, int, int], int] = {}

    def sign(self, frame: bytes) -> bytes | None:
        """`frame` (one unsigned MAVLink 2 frame) signed; None when it cannot be (MAVLink 1, or
        a message this dialect does not know, whose CRC cannot be made again)."""
        if len(frame) < 12 or frame[0] != 0xFD:
            return None
        length = frame[1]
        if frame[2] & 0x01:
            return frame  # already signed by whoever built it
        msgid = frame[7] | frame[8] << 8 | frame[9] << 16
        msg_type = mavlink2.mavlink_map.get(msgid)
        if msg_type is None:
            return None
        body = bytearray(frame[:10 + length])
        body[2] |= 0x01  # the flag is under the CRC: the CRC is made again
        crc = x25crc(bytes(body[1:]))
        crc.accumulate(bytes([msg_type.crc_extra]))
        body += crc.crc.to_bytes(2, "little")
        self.timestamp = max(self._clock(), self.timestamp + 1)
        body += bytes([self.link_id]) + self.timestamp.to_bytes(6, "little")
        return bytes(body + hashlib.sha256(self.key + bytes(body)).digest()[:6])

    def verify(self, frame: bytes, sysid: int, compid: int) -> str | None:
        """None when `frame` is signed with our key and fresh, else why it is refused."""
        if frame[0] != 0xFD or not frame[2] & 0x01 or len(frame) < 10 + 2 + 13:
            return "unsigned"
        if hashlib.sha256(self.key + frame[:-6]).digest()[:6] != frame[-6:]:
            return "bad_signature"
        link_id = frame[-13]
        stamp = int.from_bytes(frame[-12:-6], "little")
        stream = (link_id, sysid, compid)
        last = self._streams.get(stream)
        if last is not None and stamp <= last:
            return "replayed"
        if last is None and stamp + _NEW_STREAM_SLACK < max(self.timestamp, self._clock()):
            return "stale"
        self._streams[stream] = stamp
        self.timestamp = max(self.timestamp, stamp)
        return None
