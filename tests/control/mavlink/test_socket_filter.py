"""The kernel's filters drop exactly the datagrams they name, and only while on: the ping filter
what the guard calls a ping request, the stream filter one unread stream's frame alone and
unsigned in its datagram, the census's heartbeat filter any such frame but a HEARTBEAT's."""

from __future__ import annotations

import socket
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v10 import common as mavlink1
from pymavlink.dialects.v20 import common as mavlink2

from swarmctl.control.mavlink.guard import is_ping_request
from swarmctl.control.mavlink.socket_filter import heartbeat_filter, ping_filter, stream_filter
from swarmctl.control.mavlink.telemetry import UNREAD_MSG_IDS

pytestmark = [pytest.mark.flight,  # loopback sockets, no port of its own (bound to 0)
              pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SO_ATTACH_FILTER is Linux's")]

MAVSDK = mavlink2.MAVLink(None, srcSystem=254, srcComponent=190)
PX4 = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
V1 = mavlink1.MAVLink(None, srcSystem=1, srcComponent=1)


def _pack(msg: object, mav: mavlink2.MAVLink = MAVSDK) -> bytes:
    return bytes(msg.pack(mav))  # type: ignore[attr-defined]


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
    first = receiver.recv(4096)
    if first == b"end":
        return False
    assert receiver.recv(4096) == b"end"
    return first == data


@pytest.fixture
def pair():  # type: ignore[no-untyped-def]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(2.0)
        yield rx, tx


def test_on_it_drops_the_requests_the_guard_would_and_nothing_else_off_it_drops_nothing(pair) -> None:  # type: ignore[no-untyped-def]
    rx, tx = pair
    f = ping_filter(rx)
    f.set(True)
    assert f.on and f.works
    kept_on = {name: _kept(rx, tx, d) for name, d in DATAGRAMS.items()}
    f.set(False)
    kept_off = {name: _kept(rx, tx, d) for name, d in DATAGRAMS.items()}
    assert kept_on == {name: not is_ping_request(d) for name, d in DATAGRAMS.items()}
    assert sum(not k for k in kept_on.values()) == 2
    assert all(kept_off.values())


def _px4_streams() -> dict[str, bytes]:
    """One frame of each message a PX4's onboard link streams (and a few it answers with)."""
    m = PX4
    return {
        "HEARTBEAT": _pack(m.heartbeat_encode(2, 12, 157, 0, 4), m),
        "SYS_STATUS": _pack(m.sys_status_encode(1, 1, 1, 0, 12000, -1, 90, 0, 0, 0, 0, 0, 0), m),
        "SYSTEM_TIME": _pack(m.system_time_encode(1_700_000_000_000_000, 1000), m),
        "GPS_RAW_INT": _pack(m.gps_raw_int_encode(0, 3, 444056000, 89463000, 50000, 100, 100, 0, 0, 10), m),
        "ATTITUDE": _pack(m.attitude_encode(1000, 0.01, -0.02, 1.5, 0, 0, 0), m),
        "ATTITUDE_QUATERNION": _pack(m.attitude_quaternion_encode(1000, 1, 0, 0, 0, 0, 0, 0), m),
        "LOCAL_POSITION_NED": _pack(m.local_position_ned_encode(1000, 1, 2, -3, 0, 0, 0), m),
        "GLOBAL_POSITION_INT": _pack(m.global_position_int_encode(1000, 444056000, 89463000, 50000, 0, 0, 0, 0, 0), m),
        "HIGHRES_IMU": _pack(m.highres_imu_encode(1000, 0, 0, -9.8, 0, 0, 0, 0, 0, 0, 1013, 0, 0, 20, 0), m),
        "ALTITUDE": _pack(m.altitude_encode(1000, 50, 50, 0, 0, 0, 0), m),
        "ODOMETRY": _pack(m.odometry_encode(1000, 1, 12, 1, 2, -3, [1, 0, 0, 0], 0, 0, 0, 0, 0, 0,
                                            [float("nan")] * 21, [float("nan")] * 21), m),
        "EXTENDED_SYS_STATE": _pack(m.extended_sys_state_encode(0, 1), m),
        "HOME_POSITION": _pack(m.home_position_encode(444056000, 89463000, 50000, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0), m),
        "COMMAND_ACK": _pack(m.command_ack_encode(511, 0), m),
        "BATTERY_STATUS": _pack(m.battery_status_encode(0, 0, 0, 2500, [12000] + [65535] * 9, -1, -1, -1, 90), m),
        "MISSION_CURRENT": _pack(m.mission_current_encode(0), m),
        "GPS_GLOBAL_ORIGIN": _pack(m.gps_global_origin_encode(444056000, 89463000, 50000), m),
    }


def test_the_stream_filter_drops_the_unread_streams_only_each_alone_and_unsigned(pair) -> None:  # type: ignore[no-untyped-def]
    rx, tx = pair
    streams = _px4_streams()
    f = stream_filter(rx, UNREAD_MSG_IDS)
    f.set(True)
    assert f.on and f.works
    kept = {name: _kept(rx, tx, d) for name, d in streams.items()}
    dropped = {name for name, k in kept.items() if not k}
    assert dropped == {"SYSTEM_TIME", "GPS_RAW_INT", "ATTITUDE", "ATTITUDE_QUATERNION", "LOCAL_POSITION_NED",
                       "HIGHRES_IMU", "ALTITUDE", "ODOMETRY", "MISSION_CURRENT", "GPS_GLOBAL_ORIGIN"}
    # what the guard must still see whole: two frames in one datagram (as PX4 packs them), a
    # signed frame, a MAVLink 1 frame, a torn one
    att, gpi = streams["ATTITUDE"], streams["GLOBAL_POSITION_INT"]
    signed = bytes([att[0], att[1], att[2] | 0x01]) + att[3:] + bytes(13)
    v1 = bytes(V1.attitude_encode(0, 0, 0, 0, 0, 0, 0).pack(V1))
    assert v1[0] == 0xFE
    for data in (att + att, att + gpi, signed, v1, att[:-1]):
        assert _kept(rx, tx, data)
    f.set(False)
    assert all(_kept(rx, tx, d) for d in streams.values())


def test_the_heartbeat_filter_keeps_heartbeats_and_what_it_cannot_read_alone(pair) -> None:  # type: ignore[no-untyped-def]
    rx, tx = pair
    streams = _px4_streams()
    f = heartbeat_filter(rx)
    f.set(True)
    assert f.on and f.works
    assert {name for name, d in streams.items() if _kept(rx, tx, d)} == {"HEARTBEAT"}
    assert _kept(rx, tx, DATAGRAMS["heartbeat"])  # another ground station's: the census names it
    att, hb = streams["ATTITUDE"], streams["HEARTBEAT"]
    signed = bytes([att[0], att[1], att[2] | 0x01]) + att[3:] + bytes(13)
    v1 = bytes(V1.attitude_encode(0, 0, 0, 0, 0, 0, 0).pack(V1))
    for data in (att + hb, att + att, signed, v1, att[:-1]):  # packed, signed, MAVLink 1, torn
        assert _kept(rx, tx, data)


@settings(max_examples=40, deadline=None)
@given(msgid=st.integers(0, (1 << 24) - 1) | st.sampled_from([0, 256, 65536]), length=st.integers(0, 255))
def test_the_heartbeat_filter_drops_a_frame_exactly_when_it_is_no_heartbeat_alone_unsigned(msgid, length) -> None:  # type: ignore[no-untyped-def]
    """The BPF program against the rule written out in Python (the oracle), on raw frames."""
    frame = bytes([0xFD, length, 0, 0, 7, 1, 1, msgid & 0xFF, msgid >> 8 & 0xFF, msgid >> 16]) + bytes(length + 2)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(2.0)
        heartbeat_filter(rx).set(True)
        assert _kept(rx, tx, frame) == (msgid == 0)
        assert _kept(rx, tx, frame + b"\x00")  # not alone: the census parses it


@settings(max_examples=60, deadline=None)
@given(ids=st.sets(st.integers(0, 65535), min_size=1, max_size=12), msgid=st.integers(0, (1 << 24) - 1),
       length=st.integers(0, 255))
def test_a_frame_is_dropped_exactly_when_its_id_is_named_and_it_is_alone_unsigned(ids, msgid, length) -> None:  # type: ignore[no-untyped-def]
    """The BPF program against the rule written out in Python (the oracle), on raw frames."""
    frame = bytes([0xFD, length, 0, 0, 7, 1, 1, msgid & 0xFF, msgid >> 8 & 0xFF, msgid >> 16]) + bytes(length + 2)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(2.0)
        stream_filter(rx, ids).set(True)
        assert _kept(rx, tx, frame) == (msgid not in ids)
        assert _kept(rx, tx, frame + b"\x00")  # not alone: the guard decides


def test_a_program_needs_ids_it_can_match() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for bad in ([], [70000], [-1], range(201)):
            with pytest.raises(ValueError, match="message ids"):
                stream_filter(s, bad)
