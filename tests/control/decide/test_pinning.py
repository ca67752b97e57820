"""The per-port pin: who may speak for a UAV, and the cheap frame splitter it stands on."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink2

from swarmctl.control.decide.pinning import REPIN_SILENCE_S, REPORT_EVERY_S, PortPin, split_frames
from swarmctl.control.decide.verdicts import implausible_fix

VEHICLE, ATTACKER = ("127.0.0.1", 40001), ("127.0.0.1", 40999)


def frame(sysid: int, msg: str = "heartbeat", compid: int = 1, v1: bool = False) -> bytes:
    mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    if v1:
        mav.WIRE_PROTOCOL_VERSION = "1.0"
    if msg == "heartbeat":
        m = mav.heartbeat_encode(2, 12, 1, 0, 4)  # quadrotor, PX4
    elif msg == "gcs":
        m = mav.heartbeat_encode(6, 8, 0, 0, 4)  # a ground station's
    else:
        m = mav.command_ack_encode(16, 2)  # a forged DENIED
    return bytes(m.pack(mav))


def test_split_frames_reads_v1_and_v2_headers_and_skips_garbage() -> None:
    data = b"\x00garbage" + frame(3) + frame(7, "ack") + frame(4, v1=True) + frame(9, "gcs") + frame(5)[:-4]
    got = split_frames(data)
    assert [(f.sysid, f.autopilot_heartbeat) for f in got] == [(3, True), (7, False), (4, True), (9, False)]
    assert got[0].raw == frame(3)


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=600), st.lists(st.integers(1, 254), max_size=4))
def test_split_frames_never_fails_and_finds_every_whole_frame(noise: bytes, sysids: list[int]) -> None:
    frames = [frame(s) for s in sysids]
    data = noise.replace(b"\xfd", b"").replace(b"\xfe", b"") + b"".join(frames)
    assert [f.raw for f in split_frames(data)] == frames


def test_the_first_vehicle_heartbeat_pins_and_others_are_dropped_before_parsing() -> None:
    pin = PortPin(3)
    passed, alerts = pin.admit(ATTACKER, split_frames(frame(3, "gcs")), 0.0)
    assert passed == b"" and pin.pinned is None  # a ground station's heartbeat proves nothing
    passed, alerts = pin.admit(VEHICLE, split_frames(frame(3)), 0.1)
    assert passed == frame(3) and pin.pinned == VEHICLE and alerts[0].kind == "pinned"
    # an impostor with the same sysid, a forged ACK, a flood: screened out by address alone
    assert all(pin.screens_out(ATTACKER, 0.2 + i / 1000) for i in range(1000))
    assert not pin.screens_out(VEHICLE, 1.0)
    passed, alerts = pin.admit(VEHICLE, split_frames(frame(3) + frame(8, "ack")), 1.0)
    assert passed == frame(3)  # another sysid riding on the vehicle's own datagram is dropped
    kinds = {a.kind: a for a in alerts}
    assert kinds["foreign_source"].dropped == 1000 and kinds["foreign_source"].source == ATTACKER
    assert kinds["foreign_sysid"].sysid == 8
    # reports are rate-limited
    pin.screens_out(ATTACKER, 2.0)
    assert pin.admit(VEHICLE, split_frames(frame(3)), 2.0)[1] == []
    assert [a.kind for a in pin.admit(VEHICLE, split_frames(frame(3)), 1.0 + REPORT_EVERY_S)[1]] == ["foreign_source"]


def test_a_silent_pin_can_be_replaced_by_a_source_that_proves_itself() -> None:
    pin = PortPin(3)
    pin.admit(VEHICLE, split_frames(frame(3)), 0.0)
    assert pin.screens_out(ATTACKER, REPIN_SILENCE_S - 0.1)
    assert not pin.screens_out(ATTACKER, REPIN_SILENCE_S)  # the vehicle went quiet
    assert pin.admit(ATTACKER, split_frames(frame(7)), REPIN_SILENCE_S)[0] == b""  # wrong sysid: no
    passed, alerts = pin.admit(ATTACKER, split_frames(frame(3)), REPIN_SILENCE_S + 0.1)
    assert passed and pin.pinned == ATTACKER and alerts[0].kind == "repinned"  # reported, not silent


def test_positions_that_cannot_be_are_refused() -> None:
    assert implausible_fix(214.7, 8.9, 50.0, 1.0, None) is not None
    assert implausible_fix(float("nan"), 8.9, 50.0, 1.0, None) == "non-finite"
    assert implausible_fix(44.0, 8.9, 50_000.0, 1.0, None) is not None
    last = (44.0, 8.9, 50.0, 10.0)
    assert implausible_fix(44.0001, 8.9, 50.0, 10.1, last) is None  # 11 m in 0.1 s: within slack
    assert implausible_fix(44.01, 8.9, 50.0, 11.0, last) is not None  # 1.1 km in 1 s
    assert implausible_fix(44.01, 8.9, 50.0, 30.0, last) is None  # believed again after a while


def _signed(raw: bytes) -> bytes:
    """The frame marked signed (incompat flag 1) with a 13-byte signature after it: the splitter
    reads headers only, so the signature need not verify."""
    return raw[:2] + bytes([raw[2] | 0x01]) + raw[3:] + bytes(range(13))


# a MAVLink 1 HEARTBEAT of sysid 3 written out (the helper's v1 flag does not make pymavlink's
# MAVLink 2 dialect send MAVLink 1): magic, length 9, seq, sysid, compid, msgid 0, payload, CRC
_V1_HEARTBEAT = bytes([0xFE, 9, 0, 3, 1, 0]) + bytes([0, 0, 0, 0, 2, 12, 1, 4, 3]) + b"\x00\x00"

_PIECES = st.sampled_from([_V1_HEARTBEAT,
    frame(3), frame(3, "ack"), frame(3, "gcs"), frame(3, compid=2), frame(3, v1=True), frame(3, "ack", v1=True),
    frame(7), frame(7, "ack"), _signed(frame(3)), _signed(frame(3, "ack")), b"\x00\x01junk", frame(3)[:-3],
    b"\xfd", frame(3, "ack")[:11]])


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.lists(_PIECES, min_size=1, max_size=3), st.booleans(), st.floats(0.0, 8.0)),
                max_size=25))
def test_the_short_way_for_a_lone_frame_admits_exactly_what_the_long_way_does(
        datagrams: list[tuple[list[bytes], bool, float]]) -> None:
    # the oracle: the same pin fed every datagram the long way (split, then admit)
    short, long = PortPin(3), PortPin(3)
    now = 0.0
    for pieces, from_vehicle, dt in datagrams:
        now += dt
        data, source = b"".join(pieces), VEHICLE if from_vehicle else ATTACKER
        assert short.screens_out(source, now) == long.screens_out(source, now)
        if long.screens_out(source, now):  # both dropped it unparsed (counted once more each)
            short.screens_out(source, now)
            continue
        quick = short.admit_alone(source, data, now)
        got = quick if quick is not None else short.admit(source, split_frames(data), now)
        assert got == long.admit(source, split_frames(data), now)
        assert (short.pinned, short.last_heard_s, short._dropped, short._reported_s) == \
            (long.pinned, long.last_heard_s, long._dropped, long._reported_s)


def test_the_short_way_takes_a_lone_frame_of_the_pinned_uav_only() -> None:
    pin = PortPin(3)
    assert pin.admit_alone(VEHICLE, frame(3), 0.0) is None  # not pinned yet: the long way proves it
    pin.admit(VEHICLE, split_frames(frame(3)), 0.0)
    assert pin.admit_alone(VEHICLE, frame(3, "ack"), 1.0) == (frame(3, "ack"), [])
    for other in (frame(7), _V1_HEARTBEAT, _signed(frame(3)), frame(3) + frame(3), frame(3)[:-1]):
        assert pin.admit_alone(VEHICLE, other, 2.0) is None
    assert pin.admit_alone(ATTACKER, frame(3), 2.0) is None
