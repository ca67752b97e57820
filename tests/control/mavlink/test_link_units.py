"""The guard's ping throttle and count of position fixes, the stream rates asked for, and where
planning runs, and the unread streams dropped in the kernel: the pieces that keep the controller
light at 100-250 UAVs."""

from __future__ import annotations

import asyncio
import sys
import threading

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from swarmctl.control.clock import ManualClock
from swarmctl.control.context import FlightContext
from swarmctl.control.mavlink.guard import LinkGuard, _msgid, is_ping_request
from swarmctl.control.mavlink.telemetry import UNREAD_MSG_IDS, UNUSED_STREAMS, USED_RATES_HZ, rate_plan

MAVSDK = mavlink2.MAVLink(None, srcSystem=245, srcComponent=190)


def _pack(mav: mavlink2.MAVLink, msg: object) -> bytes:
    return bytes(msg.pack(mav))  # type: ignore[attr-defined]


def _heartbeat(sysid: int, compid: int, mav_type: int) -> bytes:
    mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    return _pack(mav, mav.heartbeat_encode(mav_type, 8 if mav_type == 6 else 12, 0, 0, 4))


def test_a_ping_request_is_told_from_a_reply_and_from_other_messages():
    request = _pack(MAVSDK, MAVSDK.ping_encode(123, 7, 0, 0))
    reply = _pack(MAVSDK, MAVSDK.ping_encode(123, 7, 3, 1))
    hb = _pack(MAVSDK, MAVSDK.heartbeat_encode(6, 8, 0, 0, 4))
    assert is_ping_request(request)
    assert not is_ping_request(reply) and not is_ping_request(hb) and not is_ping_request(request + hb)
    assert not is_ping_request(request[:-1])


def test_rates_ask_for_what_is_read_and_switch_off_the_rest_unless_mirrored():
    plan = dict(rate_plan(mirrored=False))
    assert plan["position"] == 10.0 and plan["home"] == 0.5
    assert all(plan[name] == -1.0 for name in UNUSED_STREAMS)
    assert rate_plan(mirrored=True) == USED_RATES_HZ  # a ground station wants attitude, GPS...


class _Sink(asyncio.DatagramProtocol):
    def __init__(self) -> None:
        self.got: list[bytes] = []

    def datagram_received(self, data: bytes, addr: tuple[str | bytes | int, ...]) -> None:
        self.got.append(data)


async def _until(check, timeout_s: float = 5.0) -> None:  # type: ignore[no-untyped-def]
    async def poll() -> None:
        while not check():
            await asyncio.sleep(0.01)

    await asyncio.wait_for(poll(), timeout_s)


async def test_guard_reads_the_fixes_and_keeps_them_from_mavsdk_unless_mirrored(udp_ports):
    (port,) = udp_ports(1)
    clock = ManualClock()
    guard = LinkGuard("uav1", 1, ("127.0.0.1", port), clock, positions_to_mavsdk=False)
    inner = await guard.start()
    loop = asyncio.get_running_loop()
    vt, _ = await loop.create_datagram_endpoint(_Sink, local_addr=("127.0.0.1", 0))
    mt, mavsdk = await loop.create_datagram_endpoint(_Sink, local_addr=("127.0.0.1", 0))
    px4 = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    try:
        mt.sendto(_pack(MAVSDK, MAVSDK.heartbeat_encode(6, 8, 0, 0, 4)), ("127.0.0.1", int(inner.rsplit(":", 1)[1])))
        await asyncio.sleep(0.1)
        heartbeat = _heartbeat(1, 1, 2)
        vt.sendto(heartbeat, ("127.0.0.1", port))  # pins the vehicle
        await _until(lambda: len(mavsdk.got) == 1)
        gpi = _pack(px4, px4.global_position_int_encode(0, 444056000, 89463000, 50500, 500, 0, 0, 0, 0))
        torn = bytearray(gpi)
        torn[12] ^= 0xFF  # its checksum fails: no fix
        vt.sendto(gpi, ("127.0.0.1", port))
        vt.sendto(bytes(torn), ("127.0.0.1", port))
        vt.sendto(gpi + heartbeat, ("127.0.0.1", port))  # two frames in one datagram: the heartbeat goes on alone
        await _until(lambda: len(mavsdk.got) == 2)
        await asyncio.sleep(0.2)
        assert mavsdk.got == [heartbeat, heartbeat]
        assert guard.positions == 2 and guard.position_t_s == clock.now_s()
        assert guard.fix == pytest.approx((44.4056, 8.9463, 50.5, 0.5))
    finally:
        vt.close()
        mt.close()
        guard.close()


async def test_guard_passes_one_ping_request_per_interval_and_counts_positions(udp_ports):
    (port,) = udp_ports(1)
    clock = ManualClock()
    guard = LinkGuard("uav1", 1, ("127.0.0.1", port), clock)
    inner = await guard.start()
    loop = asyncio.get_running_loop()
    vt, vehicle = await loop.create_datagram_endpoint(_Sink, local_addr=("127.0.0.1", 0))
    mt, mavsdk = await loop.create_datagram_endpoint(_Sink, local_addr=("127.0.0.1", 0))
    px4 = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    other = mavlink2.MAVLink(None, srcSystem=2, srcComponent=1)
    try:
        to_inner = ("127.0.0.1", int(inner.rsplit(":", 1)[1]))
        mt.sendto(_pack(MAVSDK, MAVSDK.heartbeat_encode(6, 8, 0, 0, 4)), to_inner)  # MAVSDK's socket, learnt
        await asyncio.sleep(0.1)
        vt.sendto(_heartbeat(1, 1, 2), ("127.0.0.1", port))  # pins the vehicle
        await _until(lambda: len(mavsdk.got) == 1)
        mt.sendto(_pack(MAVSDK, MAVSDK.heartbeat_encode(6, 8, 0, 0, 4)), to_inner)
        await _until(lambda: len(vehicle.got) == 1)
        gpi = _pack(px4, px4.global_position_int_encode(0, 444056000, 89463000, 50000, 0, 0, 0, 0, 0))
        foreign = _pack(other, other.global_position_int_encode(0, 444056000, 89463000, 50000, 0, 0, 0, 0, 0))
        for _ in range(3):
            vt.sendto(gpi, ("127.0.0.1", port))
            vt.sendto(foreign, ("127.0.0.1", port))  # another sysid: dropped, never counted
        await _until(lambda: len(mavsdk.got) == 4)
        assert guard.positions == 3 and guard.position_t_s == clock.now_s()
        assert guard.fix == pytest.approx((44.4056, 8.9463, 50.0, 0.0))  # read here, and passed on (the default)
        assert guard.news_wall_s == {0: 0.0}  # the vehicle's HEARTBEAT: a state's news; a fix is not
        assert guard.heartbeat_t_s == clock.now_s()  # and when it last went, in the controller's time
        request = _pack(MAVSDK, MAVSDK.ping_encode(1, 1, 0, 0))
        for _ in range(5):  # MAVSDK pings from every System it knows, on every connection
            mt.sendto(request, to_inner)
        mt.sendto(_pack(MAVSDK, MAVSDK.ping_encode(9, 9, 1, 1)), to_inner)  # a reply to the vehicle's ping
        mt.sendto(_pack(MAVSDK, MAVSDK.heartbeat_encode(6, 8, 0, 0, 4)), to_inner)
        await _until(lambda: len(vehicle.got) == 4)
        await asyncio.sleep(0.2)
        assert len(vehicle.got) == 4  # heartbeat, one request, the reply, heartbeat
        mt.sendto(request, to_inner)  # dropped in the kernel now, or here
        await asyncio.sleep(0.2)
        assert len(vehicle.got) == 4
        clock.advance(5.0)
        mt.sendto(_pack(MAVSDK, MAVSDK.heartbeat_encode(6, 8, 0, 0, 4)), to_inner)  # lifts the kernel's filter
        await _until(lambda: len(vehicle.got) == 5)
        mt.sendto(request, to_inner)
        await _until(lambda: len(vehicle.got) == 6)  # the next interval's request goes through
        assert [_msgid(d) for d in vehicle.got] == [0, 4, 4, 0, 0, 4]
    finally:
        vt.close()
        mt.close()
        guard.close()


async def test_planning_runs_beside_the_loop_with_real_links_and_inline_under_a_fake_hub():
    fc = FlightContext.__new__(FlightContext)  # think() reads only its flag
    for threaded in (True, False):
        fc.think_in_thread = threaded
        ident = await fc.think(threading.get_ident)
        assert (ident != threading.get_ident()) is threaded


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SO_ATTACH_FILTER is Linux's")
async def test_guard_drops_the_unread_streams_from_the_first_datagram_unless_told_none(udp_ports):
    ports = udp_ports(2)
    px4 = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    att = _pack(px4, px4.attitude_encode(1000, 0.01, -0.02, 1.5, 0, 0, 0))
    gpi = _pack(px4, px4.global_position_int_encode(0, 444056000, 89463000, 50000, 0, 0, 0, 0, 0))
    got: dict[bool, list[int]] = {}
    loop = asyncio.get_running_loop()
    for port, drop in zip(ports, (True, False), strict=True):
        guard = LinkGuard("uav1", 1, ("127.0.0.1", port), ManualClock(), drop_msg_ids=UNREAD_MSG_IDS if drop else ())
        inner = await guard.start()
        vt, _ = await loop.create_datagram_endpoint(_Sink, local_addr=("127.0.0.1", 0))
        mt, mavsdk = await loop.create_datagram_endpoint(_Sink, local_addr=("127.0.0.1", 0))
        try:
            to_inner = ("127.0.0.1", int(inner.rsplit(":", 1)[1]))
            mt.sendto(_pack(MAVSDK, MAVSDK.heartbeat_encode(6, 8, 0, 0, 4)), to_inner)
            await asyncio.sleep(0.1)
            for data in (att, _heartbeat(1, 1, 2), att, gpi, att, gpi):  # the first before the pin, too
                vt.sendto(data, ("127.0.0.1", port))
            await _until(lambda: len(mavsdk.got) >= (3 if drop else 5))  # noqa: B023 - awaited in this iteration
            await asyncio.sleep(0.2)  # nothing more comes
            got[drop] = [_msgid(d) for d in mavsdk.got]
            assert guard.positions == 2
            assert (guard.stream_filter is not None and guard.stream_filter.on) == drop
        finally:
            vt.close()
            mt.close()
            guard.close()
    assert got[True] == [0, 33, 33]  # attitude never reached the loop
    assert got[False] == [0, 30, 33, 30, 33]  # a mirrored link keeps it (the one before the pin is screened)
