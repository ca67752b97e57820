"""A ground station watching the swarm (`gcs:` / `--gcs`): a pymavlink GCS on the mirrored port,
against the real controller (MAVSDK's forwarding, the guards) and the real stub; and the stub
alone (`swarmctl sitl --gcs`). It sees every vehicle at the stream rate; read-only, its commands
never reach a vehicle (the vehicle's true state and what it answered say so); allowed, they do;
and nothing it sends ever becomes a vehicle for the controller."""

from __future__ import annotations

import asyncio
import collections
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from pymavlink.dialects.v20 import common as mavlink2

from sitl_stub import Fleet
from sitl_stub.services.telemetry import DEFAULT_STREAM_PROFILE, STREAM_PROFILES
from swarmctl.control.mavlink.gcs import FleetMirror
from swarmctl.control.sitl import fleet_for_mission
from swarmctl.mission.gcs import Gcs

from ..harness import SMALL, flight, make_mission

pytestmark = [pytest.mark.slow, pytest.mark.timeout(180)]

ARM, TAKEOFF = 400, 22
POSITION, ATTITUDE, GPS_RAW, HOME = 33, 30, 24, 242  # message ids
QUADROTOR, GCS_TYPE = 2, 6


class Station(asyncio.DatagramProtocol):
    """A pymavlink ground station listening where the mirror sends (as QGC on 14550)."""

    def __init__(self, sysid: int = 255, compid: int = 190) -> None:
        self.mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.msgs: list[Any] = []
        self.peer: tuple[str, int] | None = None
        self.transport: asyncio.DatagramTransport | None = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self.transport = transport  # type: ignore[assignment]

    def datagram_received(self, data: bytes, addr: tuple[str | bytes | int, ...]) -> None:
        self.peer = (str(addr[0]), int(addr[1]))
        parser = mavlink2.MAVLink(None)
        parser.robust_parsing = True
        self.msgs += [m for m in parser.parse_buffer(data) or [] if m.get_type() != "BAD_DATA"]

    def send(self, msg: Any, mav: Any = None) -> None:
        assert self.transport is not None and self.peer is not None, "nothing heard from the mirror yet"
        self.transport.sendto(bytes(msg.pack(mav or self.mav)), self.peer)

    def count(self, kind: str, sysid: int) -> int:
        return sum(1 for m in self.msgs if m.get_type() == kind and m.get_srcSystem() == sysid)

    def vehicles(self) -> set[tuple[int, int]]:
        """(sysid, compid) of every vehicle HEARTBEAT heard (not ground stations)."""
        return {(m.get_srcSystem(), m.get_srcComponent()) for m in self.msgs
                if m.get_type() == "HEARTBEAT" and m.type != GCS_TYPE}

    def acks(self, sysid: int, command: int) -> list[int]:
        return [m.result for m in self.msgs if m.get_type() == "COMMAND_ACK" and m.get_srcSystem() == sysid
                and m.command == command]


async def station(port: int) -> Station:
    loop = asyncio.get_running_loop()
    _, s = await loop.create_datagram_endpoint(Station, local_addr=("127.0.0.1", port))
    return s


async def until(check: Callable[[], bool], timeout_s: float = 15.0) -> None:
    async def poll() -> None:
        while not check():
            await asyncio.sleep(0.05)

    await asyncio.wait_for(poll(), timeout_s)


def command(gcs: Station, sysid: int, cmd: int, *params: float) -> None:
    p = [*params, *[0.0] * (7 - len(params))]
    gcs.send(gcs.mav.command_long_encode(sysid, 1, cmd, 0, *p))


async def stream_rate_seen(gcs: Station, fixes: Callable[[], dict[int, int]], wait_s: float = 3.0) -> None:
    """Over a stretch, the station gets each UAV's positions as fast as the controller does."""
    before, seen = fixes(), {s: gcs.count("GLOBAL_POSITION_INT", s) for s in fixes()}
    await asyncio.sleep(wait_s)
    after = fixes()
    for s in before:
        sent = after[s] - before[s]
        assert sent >= 10, (s, sent)  # the stream runs
        got = gcs.count("GLOBAL_POSITION_INT", s) - seen[s]
        assert got >= sent - 3, (s, got, sent)  # a datagram or two still on its way


def _mission(n: int, udp_ports: Callable[[int], list[int]], allow: bool) -> tuple[Any, int]:
    *ports, gcs_port = udp_ports(n + 1)
    m = make_mission(n, ports=ports)
    return m.model_copy(update={"gcs": Gcs(url=f"udpout://127.0.0.1:{gcs_port}", allow_commands=allow)}), gcs_port


async def test_read_only_station_sees_every_vehicle_at_the_stream_rate_and_commands_nothing(udp_ports, tmp_path):
    mission, gcs_port = _mission(3, udp_ports, allow=False)
    gcs = await station(gcs_port)
    async with flight(mission, tmp_path, speed_factor=1.0) as (fleet, swarm):
        await until(lambda: gcs.vehicles() >= {(1, 1), (2, 1), (3, 1)})
        assert gcs.vehicles() == {(1, 1), (2, 1), (3, 1)}  # one vehicle per sysid, component 1
        hb = next(m for m in gcs.msgs if m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 2)
        assert (hb.type, hb.autopilot) == (QUADROTOR, 12)  # a PX4 quadrotor, as QGC wants it
        links = {u: swarm.mission.uav(u).sysid for u in swarm.table}
        await stream_rate_seen(gcs, lambda: {s: swarm._fc.telemetry(u).position_fixes  # type: ignore[union-attr]
                                             for u, s in links.items()})
        nav_dll = fleet.vehicle(2).params["NAV_DLL_ACT"]
        for _ in range(3):  # as a ground station retransmits
            gcs.send(gcs.mav.heartbeat_encode(GCS_TYPE, 8, 0, 0, 4))
            command(gcs, 2, ARM, 1.0)
            command(gcs, 3, TAKEOFF, *[float("nan")] * 7)
            command(gcs, 0, ARM, 1.0)  # to everyone
            gcs.send(gcs.mav.param_set_encode(2, 1, b"NAV_DLL_ACT", 3.0, 6))
            await asyncio.sleep(0.5)
        await asyncio.sleep(1.0)
        assert not any(fleet.state(s).armed for s in (1, 2, 3))
        assert fleet.state(3).landed_state.name == "ON_GROUND"
        assert fleet.vehicle(2).params["NAV_DLL_ACT"] == nav_dll
        assert gcs.acks(2, ARM) == [] and gcs.acks(3, TAKEOFF) == []  # no vehicle ever heard them
        # its HEARTBEATs never reached MAVSDK: no system but the mission's
        systems = {await s.get_system_id() for s in await swarm._hub._instances[0].get_systems()}  # type: ignore[union-attr]
        assert systems == {1, 2, 3}


async def test_allowed_station_commands_reach_their_vehicle_only_and_never_become_a_vehicle(udp_ports, tmp_path):
    mission, gcs_port = _mission(3, udp_ports, allow=True)
    gcs = await station(gcs_port)
    async with flight(mission, tmp_path, speed_factor=1.0) as (fleet, swarm):
        await until(lambda: gcs.vehicles() >= {(1, 1), (2, 1), (3, 1)})
        impostor = mavlink2.MAVLink(None, srcSystem=200, srcComponent=1)  # a "vehicle" on the GCS link
        for _ in range(3):
            gcs.send(gcs.mav.heartbeat_encode(GCS_TYPE, 8, 0, 0, 4))
            gcs.send(mavlink2.MAVLink(None, srcSystem=245, srcComponent=190).heartbeat_encode(GCS_TYPE, 8, 0, 0, 4),
                     mavlink2.MAVLink(None, srcSystem=245, srcComponent=190))
            gcs.send(impostor.heartbeat_encode(QUADROTOR, 12, 0, 0, 4), impostor)
            await asyncio.sleep(0.3)
        command(gcs, 2, ARM, 1.0)
        await until(lambda: fleet.state(2).armed, 10.0)
        await until(lambda: gcs.acks(2, ARM) != [], 5.0)
        assert gcs.acks(2, ARM)[0] == 0  # MAV_RESULT_ACCEPTED, the vehicle's answer, forwarded
        assert not fleet.state(1).armed and not fleet.state(3).armed
        command(gcs, 2, ARM, 0.0)
        await until(lambda: not fleet.state(2).armed, 10.0)
        systems = {await s.get_system_id() for s in await swarm._hub._instances[0].get_systems()}  # type: ignore[union-attr]
        assert systems == {1, 2, 3}
        assert set(swarm.table) == {"uav1", "uav2", "uav3"}


async def test_a_mirrored_link_keeps_the_streams_a_ground_station_wants(udp_ports, tmp_path):
    *ports, gcs_port = udp_ports(2)
    mission = make_mission(1, ports=ports).model_copy(update={"gcs": Gcs(url=f"udpout://127.0.0.1:{gcs_port}")})
    gcs = await station(gcs_port)
    async with fleet_for_mission(mission, speed_factor=1.0) as fleet:
        streams = fleet.vehicle(1).streams
        streams.set_interval(POSITION, 500_000, 0.0)  # off their defaults: their change shows the plan
        streams.set_interval(HOME, 5_000_000, 0.0)  # was asked for (home comes last of what is read)
        async with flight(mission, tmp_path, fleet=fleet):
            await until(lambda: streams.interval_s(POSITION) == pytest.approx(0.1)
                        and streams.interval_s(HOME) == pytest.approx(2.0))
            await asyncio.sleep(1.0)  # unmirrored, attitude and GPS would be off by now
            attitude_default_s = 1.0 / STREAM_PROFILES[DEFAULT_STREAM_PROFILE][ATTITUDE]  # the vehicle's own
            assert streams.interval_s(ATTITUDE) == pytest.approx(attitude_default_s)
            assert streams.interval_s(GPS_RAW) is not None
            # and the guard lets them through to the station (unmirrored, the kernel drops them)
            await until(lambda: gcs.count("ATTITUDE", 1) >= 5 and gcs.count("GPS_RAW_INT", 1) >= 5)


async def _mirror(fleet: Fleet, mission: Any, allow: bool) -> tuple[FleetMirror, asyncio.Task[None]]:
    g = mission.gcs.model_copy(update={"allow_commands": allow})
    mirror = FleetMirror({u.sysid: fleet.local_address(u.sysid) for u in mission.uavs}, g.url, g.allow_commands)
    await mirror.open()
    return mirror, asyncio.create_task(mirror.run())


class Peer(asyncio.DatagramProtocol):
    """Counts what a vehicle streams to one more peer: the rate to compare the mirror with."""

    def __init__(self) -> None:
        self.positions = 0

    def datagram_received(self, data: bytes, addr: tuple[str | bytes | int, ...]) -> None:
        parser = mavlink2.MAVLink(None)
        parser.robust_parsing = True
        self.positions += sum(1 for m in parser.parse_buffer(data) or [] if m.get_type() == "GLOBAL_POSITION_INT")


@pytest.mark.parametrize("allow", [False, True])
async def test_stub_alone_mirrored_read_only_or_allowed(udp_ports, allow):
    mission, gcs_port = _mission(3, udp_ports, allow=allow)
    gcs = await station(gcs_port)
    loop = asyncio.get_running_loop()
    async with fleet_for_mission(mission, speed_factor=1.0) as fleet:
        mirror, task = await _mirror(fleet, mission, allow)
        peer_t, peer = await loop.create_datagram_endpoint(Peer, local_addr=("127.0.0.1", 0))
        try:
            await until(lambda: gcs.vehicles() >= {(1, 1), (2, 1), (3, 1)})
            assert gcs.vehicles() == {(1, 1), (2, 1), (3, 1)}

            async def keep_peer() -> None:
                while True:
                    peer_t.sendto(b"\xfd\x00", fleet.local_address(1))  # any datagram makes a peer
                    await asyncio.sleep(1.0)

            keeper = asyncio.create_task(keep_peer())
            await asyncio.sleep(1.0)
            base, seen = peer.positions, gcs.count("GLOBAL_POSITION_INT", 1)
            await asyncio.sleep(3.0)
            sent = peer.positions - base
            assert sent >= 10 and gcs.count("GLOBAL_POSITION_INT", 1) - seen >= sent - 3
            keeper.cancel()
            command(gcs, 2, ARM, 1.0)
            if allow:
                await until(lambda: fleet.state(2).armed, 10.0)
                await until(lambda: gcs.acks(2, ARM) == [0] or 0 in gcs.acks(2, ARM), 5.0)
            else:
                await asyncio.sleep(2.0)
                assert not fleet.state(2).armed and gcs.acks(2, ARM) == []
            assert not fleet.state(1).armed and not fleet.state(3).armed
        finally:
            task.cancel()
            with pytest.raises(asyncio.CancelledError):
                await task
            peer_t.close()
            mirror.close()


def test_sitl_cli_mirrors_to_the_ground_station_and_refuses_bad_options(udp_ports, tmp_path):
    *ports, gcs_port = udp_ports(3)
    path = tmp_path / "m.yaml"
    data = yaml.safe_load(SMALL)
    data["uavs"] = [{"id": f"uav{i + 1}", "sysid": i + 1, "url": f"udpin://127.0.0.1:{p}"} for i, p in enumerate(ports)]
    path.write_text(yaml.safe_dump(data))
    root = Path(__file__).resolve().parents[3]
    bad = subprocess.run([sys.executable, "-m", "swarmctl", "sitl", str(path), "--gcs", "tcp://127.0.0.1:1"],
                         capture_output=True, text=True, cwd=root, timeout=60)
    assert bad.returncode == 2 and "--gcs tcp://127.0.0.1:1" in bad.stderr and "udpout://" in bad.stderr
    lonely = subprocess.run([sys.executable, "-m", "swarmctl", "sitl", str(path), "--gcs-allow-commands"],
                            capture_output=True, text=True, cwd=root, timeout=60)
    assert lonely.returncode == 2 and "needs a ground station" in lonely.stderr
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", gcs_port))
    sock.settimeout(0.5)
    proc = subprocess.Popen([sys.executable, "-m", "swarmctl", "sitl", str(path), "--gcs",
                             f"udpout://127.0.0.1:{gcs_port}"], cwd=root, stderr=subprocess.PIPE, text=True)
    heard: collections.Counter[tuple[int, int]] = collections.Counter()
    try:
        parser = mavlink2.MAVLink(None)
        parser.robust_parsing = True
        end = time.monotonic() + 30.0
        while time.monotonic() < end and not (heard[(1, 1)] >= 2 and heard[(2, 1)] >= 2):
            try:
                data = sock.recv(65536)
            except TimeoutError:
                continue
            for m in parser.parse_buffer(data) or []:
                if m.get_type() == "HEARTBEAT":
                    heard[(m.get_srcSystem(), m.get_srcComponent())] += 1
    finally:
        proc.send_signal(2)
        _, err = proc.communicate(timeout=20)
        sock.close()
    assert heard[(1, 1)] >= 2 and heard[(2, 1)] >= 2, (heard, err)
    assert proc.returncode == 0 and "read-only" in err
