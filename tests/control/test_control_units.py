"""The controller's pure pieces, and the census on a real socket."""

from __future__ import annotations

import asyncio
import math
import socket
import sys

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from swarmctl.control.decide.verdicts import LINK_GRACE_WALL_S, STALE_WALL_S, link_verdict
from swarmctl.control.geofence import Geofence
from swarmctl.control.link import Telemetry
from swarmctl.control.mavlink import census
from swarmctl.control.mavlink.census import take_census, udp_listen_address
from swarmctl.control.sitl import fleet_for_mission, stand_offsets_m
from swarmctl.core.geo import LocalFrame

from .harness import make_mission


def test_link_verdict_tolerates_flaps_shorter_than_the_grace_at_any_speed():
    for speed in (1.0, 10.0):
        lost_at = 100.0
        tel = Telemetry(connected=False, connected_t_s=lost_at, position_t_s=lost_at)
        assert link_verdict(tel, lost_at + 0.9 * LINK_GRACE_WALL_S * speed, speed) is None
        assert link_verdict(tel, lost_at + 1.1 * LINK_GRACE_WALL_S * speed, speed) == "link_lost"


def test_link_verdict_flags_stale_or_absent_positions():
    assert link_verdict(Telemetry(connected=True), 10.0, 1.0) == "no_position"
    tel = Telemetry(connected=True, position_t_s=50.0)
    assert link_verdict(tel, 50.0 + STALE_WALL_S * 0.9, 1.0) is None
    assert link_verdict(tel, 50.0 + STALE_WALL_S * 1.1, 1.0) == "telemetry_stale"
    assert link_verdict(tel, 50.0 + STALE_WALL_S * 1.1 * 10, 10.0) == "telemetry_stale"


def test_geofence_allows_the_area_plus_margin_and_refuses_the_rest():
    mission = make_mission(2, ports=[24001, 24002])  # never bound: the fence reads only the area
    fence = Geofence.for_mission(mission)
    m = mission.flight.geofence_margin_m
    assert fence.violation(10, 10, 6) is None
    assert fence.violation(-m + 0.1, 20 + m - 0.1, 6) is None
    assert "outside the geofence" in fence.violation(-m - 0.1, 10, 6)
    assert "outside the geofence" in fence.violation(10, 20 + m + 0.1, 6)
    assert "altitude" in fence.violation(10, 10, mission.flight.max_altitude_m + 1)
    assert "altitude" in fence.violation(10, 10, 0.0)
    assert fence.violation(math.nan, 10, 6) == "non-finite coordinate"
    assert fence.violation(10, 10, math.inf) == "non-finite coordinate"


def test_local_frame_round_trip_is_exact_to_the_millimetre():
    frame = LocalFrame(44.4056, 8.9463, 50.0)
    for x, y, up in [(0, 0, 0), (70, 70, 10), (-500, 1000, 120), (1000, -1000, 2)]:
        lat, lon, alt = frame.to_global(x, y, up)
        bx, by, bu = frame.to_local(lat, lon, alt)
        assert abs(bx - x) < 1e-3 and abs(by - y) < 1e-3 and abs(bu - up) < 1e-3


def test_vehicles_stand_on_distinct_spots_around_the_base():
    for n in (1, 2, 5, 20, 100):
        spots = stand_offsets_m(n)
        assert len(spots) == n and len(set(spots)) == n
        side = math.ceil(math.sqrt(n))
        assert all(abs(x) <= side / 2 and abs(y) <= side / 2 for x, y in spots)
    assert stand_offsets_m(1) == [(0.0, 0.0)]


def test_udp_listen_address_reads_udpin_urls_only():
    assert udp_listen_address("udpin://0.0.0.0:14540") == ("0.0.0.0", 14540)
    assert udp_listen_address("udpin://127.0.0.1:14541") == ("127.0.0.1", 14541)
    assert udp_listen_address("udp://:14550") == ("0.0.0.0", 14550)
    assert udp_listen_address("serial:///dev/ttyUSB0:57600") is None
    assert udp_listen_address("tcpout://10.0.0.1:5760") is None


def _heartbeat(sysid: int, mav_type: int = 2) -> bytes:
    mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=1)
    return mav.heartbeat_encode(mav_type, 12, 0, 0, 4).pack(mav)


async def test_census_hears_each_sysid_on_its_port_and_ignores_garbage_and_gcs(udp_ports):
    p1, p2 = udp_ports(2)

    async def send() -> None:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            for _ in range(15):
                s.sendto(b"\xfd\x09garbage", ("127.0.0.1", p1))  # a torn frame first
                s.sendto(_heartbeat(4), ("127.0.0.1", p1))
                s.sendto(_heartbeat(5), ("127.0.0.1", p2))
                s.sendto(_heartbeat(9), ("127.0.0.1", p2))  # a second vehicle on one port
                s.sendto(_heartbeat(200, mav_type=6), ("127.0.0.1", p2))  # a GCS: not a vehicle
                await asyncio.sleep(0.1)
        finally:
            s.close()

    sender = asyncio.create_task(send())
    result = await take_census([("127.0.0.1", p1), ("127.0.0.1", p2)], timeout_s=3.0, settle_s=0.3)
    await sender
    assert [c.sysids for c in result] == [{4}, {5, 9}]
    assert all(c.bind_error is None for c in result)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SO_ATTACH_FILTER is Linux's")
async def test_census_reads_the_heartbeats_of_a_streaming_vehicle_and_the_kernel_drops_the_rest(udp_ports, monkeypatch):
    (port,) = udp_ports(1)
    read: list[bytes] = []
    received = census._Listener.datagram_received
    monkeypatch.setattr(census._Listener, "datagram_received",
                        lambda self, data, addr: (read.append(data), received(self, data, addr))[1])
    mav = mavlink2.MAVLink(None, srcSystem=7, srcComponent=1)
    attitude = mav.attitude_encode(1000, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0).pack(mav)

    async def stream() -> None:  # a PX4's onboard link before anyone switched a stream off
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            for _ in range(10):
                for _ in range(50):
                    s.sendto(attitude, ("127.0.0.1", port))
                s.sendto(_heartbeat(7), ("127.0.0.1", port))
                await asyncio.sleep(0.1)
        finally:
            s.close()

    sender = asyncio.create_task(stream())
    (c,) = await take_census([("127.0.0.1", port)], timeout_s=3.0, settle_s=0.3)
    await sender
    assert c.sysids == {7}
    assert read and all(mavlink2.MAVLink(None).parse_char(d).get_type() == "HEARTBEAT" for d in read)


async def test_census_reports_a_port_someone_else_holds(udp_ports):
    (port,) = udp_ports(1)
    holder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    holder.bind(("127.0.0.1", port))
    try:
        (c,) = await take_census([("127.0.0.1", port)], timeout_s=1.0)
    finally:
        holder.close()
    assert c.bind_error and not c.sysids


@pytest.mark.flight  # runs the stub's Fleet on real ports
async def test_mission_sitl_section_sets_speed_and_schedules_faults_by_uav_name():
    mission = make_mission(2, sitl={"speed_factor": 20.0, "faults": [
        {"uav": "uav2", "at_s": 10.0, "kind": "battery", "percent": 42.0}]})
    fleet = fleet_for_mission(mission)
    assert fleet.speed_factor == 20.0
    async with fleet:
        assert fleet.state(2).battery_percent > 99.0
        async def due() -> None:
            while fleet.mission_time_s() < 12.0:
                await asyncio.sleep(0.05)
        await asyncio.wait_for(due(), 5.0)  # 12 mission s = 0.6 wall s at speed 20
        await asyncio.sleep(0.1)
        assert abs(fleet.state(2).battery_percent - 42.0) < 1.0
        assert fleet.state(1).battery_percent > 99.0
        # every vehicle stands at the base, on its own spot, at the origin's altitude
        for s in fleet.states():
            assert abs(s.home_alt_amsl_m - mission.origin.alt_amsl_m) < 0.01
        frame = LocalFrame(mission.origin.lat_deg, mission.origin.lon_deg, mission.origin.alt_amsl_m)
        spots = [frame.to_local(s.lat_deg, s.lon_deg, s.alt_amsl_m)[:2] for s in fleet.states()]
        assert all(math.hypot(x - mission.base.x_m, y - mission.base.y_m) <= 1.5 for x, y in spots)
        assert math.dist(*spots) >= 0.9
