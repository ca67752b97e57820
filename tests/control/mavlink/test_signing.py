"""MAVLink 2 signing on MAVSDK's behalf: our signer interoperates with pymavlink's (the scheme PX4
speaks), and a signing guard lets only signed, fresh vehicle frames through."""

from __future__ import annotations

from typing import Any

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from swarmctl.control.clock import ManualClock
from swarmctl.control.mavlink.guard import LinkGuard
from swarmctl.control.mavlink.signing import LinkSigner, now_10us
from swarmctl.mission import read_signing_key, signing_key_problem

KEY = bytes(range(32))
VEHICLE = ("127.0.0.1", 40001)


def pymavlink(key: bytes | None, sysid: int = 3, stamp: int = 10**12) -> mavlink2.MAVLink:
    mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=1)
    mav.robust_parsing = True
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = 1
        mav.signing.timestamp = stamp
        mav.signing.allow_unsigned_callback = lambda *_: False
    return mav


def heartbeat(mav: mavlink2.MAVLink) -> bytes:
    return bytes(mav.heartbeat_encode(2, 12, 1, 0, 4).pack(mav))


def test_frames_we_sign_are_accepted_by_pymavlink_and_the_other_way_round() -> None:
    clock = iter(range(10**12, 10**13, 7))
    ours = LinkSigner(KEY, link_id=0, clock_10us=lambda: next(clock))
    unsigned = heartbeat(pymavlink(None, sysid=245))
    signed = ours.sign(unsigned)
    assert signed is not None and signed[2] & 0x01 and len(signed) == len(unsigned) + 13
    receiver = pymavlink(KEY)
    msgs = receiver.parse_buffer(signed) or []
    assert [m.get_type() for m in msgs] == ["HEARTBEAT"] and msgs[0].get_signed()
    assert ours.verify(heartbeat(pymavlink(KEY)), 3, 1) is None
    assert ours.verify(heartbeat(pymavlink(bytes(32))), 3, 1) == "bad_signature"
    assert ours.verify(unsigned, 245, 190) == "unsigned"


def test_replays_and_stale_streams_are_refused() -> None:
    ours = LinkSigner(KEY, clock_10us=lambda: 10**12)
    sender = pymavlink(KEY)
    frame = heartbeat(sender)
    assert ours.verify(frame, 3, 1) is None
    assert ours.verify(frame, 3, 1) == "replayed"  # the same bytes again
    assert ours.verify(heartbeat(sender), 3, 1) is None  # the next one is fresh
    old = pymavlink(KEY, sysid=4)
    old.signing.timestamp = 10**12 - 10**8  # a new stream far behind our clock
    assert ours.verify(heartbeat(old), 4, 1) == "stale"


def test_keys_are_64_hex_digits(tmp_path: Any) -> None:
    good, bad = tmp_path / "good.key", tmp_path / "bad.key"
    good.write_text(KEY.hex() + "\n")
    bad.write_text("abcd")
    assert read_signing_key(str(good)) == KEY and signing_key_problem(str(good)) is None
    assert "holds no 32-byte key" in (signing_key_problem(str(bad)) or "")
    assert "cannot read" in (signing_key_problem(str(tmp_path / "none.key")) or "")
    with pytest.raises(ValueError):
        read_signing_key(str(bad))


class _Sent:
    def __init__(self) -> None:
        self.datagrams: list[tuple[bytes, Any]] = []

    def sendto(self, data: bytes, addr: Any) -> None:
        self.datagrams.append((data, addr))


def test_a_signing_guard_passes_only_signed_frames_and_signs_what_mavsdk_sends() -> None:
    guard = LinkGuard("uav3", 3, ("127.0.0.1", 0), ManualClock(), signer=LinkSigner(KEY))
    inner, outer = _Sent(), _Sent()
    guard._inner, guard._outer = inner, outer  # type: ignore[assignment]
    guard.from_mavsdk(heartbeat(pymavlink(None, sysid=245)), ("127.0.0.1", 50000))  # MAVSDK speaks first
    guard.from_vehicle(heartbeat(pymavlink(None)), VEHICLE)  # unsigned: proves nothing
    assert guard.pin.pinned is None and inner.datagrams == []
    vehicle = pymavlink(KEY, stamp=now_10us())  # a vehicle whose clock is right
    guard.from_vehicle(heartbeat(vehicle), VEHICLE)
    assert guard.pin.pinned == VEHICLE and len(inner.datagrams) == 1
    guard.from_vehicle(heartbeat(pymavlink(None)), VEHICLE)  # unsigned from the pinned source too
    assert len(inner.datagrams) == 1
    guard.from_mavsdk(heartbeat(pymavlink(None, sysid=245)), ("127.0.0.1", 50000))
    (data, addr), = outer.datagrams
    assert addr == VEHICLE and [m.get_signed() for m in vehicle.parse_buffer(data) or []] == [True]
