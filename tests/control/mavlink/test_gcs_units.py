"""The small pieces behind the ground-station mirror: the `gcs` mission key, --gcs over it, the
census against ground stations' HEARTBEATs, routing a ground station's frames by target."""

from __future__ import annotations

import asyncio
import socket

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from swarmctl.cli.run import with_gcs
from swarmctl.control.mavlink.census import take_census
from swarmctl.control.mavlink.gcs import gcs_address, targets_of
from swarmctl.mission import MissionError, parse_mission

from ..harness import SMALL, make_mission


def _pack(mav: mavlink2.MAVLink, msg: object) -> bytes:
    return bytes(msg.pack(mav))  # type: ignore[attr-defined]


def _mission_text(gcs: str) -> str:
    return SMALL.replace("uavs: []", 'uavs:\n  - {id: uav1, sysid: 1, url: "udpin://127.0.0.1:14540"}\n' + gcs)


def _problems(text: str) -> list[str]:
    with pytest.raises(MissionError) as err:
        parse_mission(text, "m.yaml")
    return [str(p) for p in err.value.problems]


def test_gcs_key_is_checked_with_one_line_per_problem():
    ok = parse_mission(_mission_text('gcs: {url: "udpout://127.0.0.1:14550"}'), "m.yaml")
    assert ok.gcs is not None and ok.gcs.url == "udpout://127.0.0.1:14550" and ok.gcs.allow_commands is False
    assert parse_mission(_mission_text("gcs: {url: udpin://0.0.0.0:14550, allow_commands: true}"),
                         "m.yaml").gcs.allow_commands is True  # type: ignore[union-attr]
    (tcp,) = _problems(_mission_text('gcs: {url: "tcp://127.0.0.1:14550"}'))
    assert tcp.startswith("m.yaml:") and "gcs.url" in tcp and "udpout://127.0.0.1:14550" in tcp
    (taken,) = _problems(_mission_text('gcs: {url: "udpout://127.0.0.1:14540"}'))
    assert "gcs.url" in taken and "uav1" in taken
    (noport,) = _problems(_mission_text('gcs: {url: "udpout://127.0.0.1"}'))
    assert "gcs.url" in noport and "no port" in noport
    (flag,) = _problems(_mission_text('gcs: {url: "udpout://127.0.0.1:14550", allow_commands: "yes"}'))
    assert "gcs.allow_commands" in flag
    (extra,) = _problems(_mission_text('gcs: {url: "udpout://127.0.0.1:14550", port: 1}'))
    assert "gcs.port" in extra


def test_cli_gcs_goes_over_the_mission_key():
    m = make_mission(1, ports=[14540])
    assert with_gcs(m, None, False).gcs is None
    g = with_gcs(m, "udpout://127.0.0.1:14550", False).gcs
    assert g is not None and (g.url, g.allow_commands) == ("udpout://127.0.0.1:14550", False)
    keyed = with_gcs(m, "udpout://127.0.0.1:14550", False)
    assert with_gcs(keyed, None, True).gcs.allow_commands is True  # type: ignore[union-attr]
    assert with_gcs(keyed, "udpout://10.0.0.9:14550", False).gcs.url == "udpout://10.0.0.9:14550"  # type: ignore[union-attr]
    for url, allow, words in [(None, True, "needs a ground station"), ("tcp://x:1", False, "udpout://"),
                              ("udpout://127.0.0.1:14540", False, "uav1")]:
        with pytest.raises(ValueError, match=words):
            with_gcs(m, url, allow)
    assert gcs_address("udpout://127.0.0.1:14550") == ("udpout", ("127.0.0.1", 14550))


def _heartbeat(sysid: int, compid: int, mav_type: int) -> bytes:
    mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    return _pack(mav, mav.heartbeat_encode(mav_type, 8 if mav_type == 6 else 12, 0, 0, 4))


async def test_census_never_counts_a_ground_station(udp_ports):
    (port,) = udp_ports(1)

    async def send() -> None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for _ in range(12):
                s.sendto(_heartbeat(255, 190, 6), ("127.0.0.1", port))  # QGroundControl
                s.sendto(_heartbeat(245, 190, 6), ("127.0.0.1", port))  # MAVSDK as a ground station
                s.sendto(_heartbeat(255, 1, 6), ("127.0.0.1", port))  # a GCS on component 1 still is one
                s.sendto(_heartbeat(7, 1, 2), ("127.0.0.1", port))  # the vehicle
                await asyncio.sleep(0.1)

    sender = asyncio.create_task(send())
    (c,) = await take_census([("127.0.0.1", port)], timeout_s=3.0, settle_s=0.3)
    await sender
    assert c.sysids == {7}


def test_frames_from_a_ground_station_are_routed_by_their_target():
    qgc = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    arm = _pack(qgc, qgc.command_long_encode(3, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0))
    hb = _pack(qgc, qgc.heartbeat_encode(6, 8, 0, 0, 4))
    pset = _pack(qgc, qgc.param_set_encode(2, 1, b"NAV_DLL_ACT", 3.0, 6))
    assert targets_of(arm + hb + pset) == [(3, arm), (0, hb), (2, pset)]
    assert targets_of(b"junk" + hb) == [(0, hb)]
