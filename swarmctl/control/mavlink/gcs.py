"""A ground station (QGroundControl) shown the swarm on one UDP link, read-only unless allowed.

QGroundControl makes one vehicle per HEARTBEAT with a distinct sysid and component 1, so one
link that carries every UAV's MAVLink shows the whole swarm. Two ways the traffic gets there:

- `swarmctl run`: MAVSDK forwards it. The controller's Mavsdk gets one more connection, to this
  module's relay, with `ForwardingOption.ON` (mavsdk 4.1 `add_any_connection(url,
  forwarding_option=...)`); MAVSDK then forwards every message it receives from a vehicle
  connection to it (C++, no Python per message), except those addressed to MAVSDK itself.
  MAVSDK forwards between *forwarding* connections only, and the vehicle connections are not:
  so nothing the ground station sends is forwarded to a vehicle. That is read-only for free.
  Letting its commands through with MAVSDK would mean forwarding on every vehicle connection
  too, and MAVSDK would then forward every vehicle's telemetry to every other vehicle (N x N
  datagrams: a million a second at 100 UAVs) with no filter to stop it; so the allowed path is
  ours: each frame from the ground station goes to its target UAV's guard (guard.py), which
  signs it if the swarm signs and sends it to the pinned vehicle, or to every guard when it
  targets no one (a HEARTBEAT). The vehicles' answers come back the usual way: guard, MAVSDK,
  forwarded.
- `swarmctl sitl`: no controller and no MAVSDK; `FleetMirror` talks to each stub vehicle from
  a socket of its own (the stub streams to every peer it has heard from lately, as it answers
  a second ground station) and relays both ways with the same filter.

The relay never hands the ground station's frames to MAVSDK, so its HEARTBEATs (sysid 255,
MAV_TYPE_GCS) can never become a vehicle for the controller. Frames dropped in read-only mode
are counted and logged (once per `REPORT_EVERY_S`).
"""

from __future__ import annotations

import asyncio
import logging
import socket
import time
from collections.abc import Callable
from functools import partial
from urllib.parse import urlsplit

from pymavlink.dialects.v20 import common as mavlink2

from ..decide.pinning import split_frames
from .guard import PING_EVERY_WALL_S, is_ping_request

__all__ = ["GcsPort", "MavsdkRelay", "FleetMirror", "gcs_address", "targets_of", "REPORT_EVERY_S"]

_log = logging.getLogger(__name__)
Address = tuple[str, int]
REPORT_EVERY_S = 10.0
KEEPALIVE_WALL_S = 1.0  # the stub streams to a peer heard from in the last 10 s
BRIDGE_SYSID, BRIDGE_COMPID = 255, 240  # MAV_COMP_ID_UDP_BRIDGE of the ground station's system


def gcs_address(url: str) -> tuple[str, Address]:
    """("udpout" | "udpin", (host, port)) of a validated mission `gcs.url`."""
    parts = urlsplit(url)
    if parts.scheme not in ("udpout", "udpin") or parts.port is None:
        raise ValueError(f"{url!r}: expected udpout://HOST:PORT or udpin://HOST:PORT")
    return parts.scheme, (parts.hostname or "0.0.0.0", parts.port)


def targets_of(data: bytes) -> list[tuple[int, bytes]]:
    """(target sysid, frame) for each frame of a datagram; 0 when it targets no one."""
    out = []
    for f in split_frames(data):
        parser = mavlink2.MAVLink(None)
        parser.robust_parsing = True
        try:
            msgs = parser.parse_buffer(f.raw) or []
        except Exception:  # noqa: BLE001 - a frame pymavlink cannot read goes nowhere
            continue
        for m in msgs:
            if m.get_type() != "BAD_DATA":
                out.append((int(getattr(m, "target_system", 0) or 0), f.raw))
    return out


class _Protocol(asyncio.DatagramProtocol):
    def __init__(self, on_datagram: Callable[[bytes, Address], None]):
        self.on_datagram = on_datagram

    def datagram_received(self, data: bytes, addr: tuple[str | bytes | int, ...]) -> None:
        self.on_datagram(data, (str(addr[0]), int(addr[1])))

    def error_received(self, exc: Exception) -> None:
        pass  # no ground station listening yet (ICMP port unreachable): keep sending


class GcsPort:
    """The socket towards the ground station. udpout: we send to HOST:PORT (QGC listens on
    14550) and hear only from there; udpin: we listen on HOST:PORT and answer the last sender."""

    def __init__(self, url: str, allow_commands: bool, route: Callable[[int, bytes], None]):
        self.kind, self.address = gcs_address(url)
        self.allow_commands = allow_commands
        self.route = route  # (target sysid, frame): where an allowed frame goes
        self.peer: Address | None = None if self.kind == "udpin" else self.address
        self.held = 0  # frames from the ground station not let through (read-only)
        self._reported_s = -1e18
        self._transport: asyncio.DatagramTransport | None = None

    async def start(self) -> None:
        loop = asyncio.get_running_loop()
        if self.kind == "udpout":
            host = socket.gethostbyname(self.address[0])
            self.address = self.peer = (host, self.address[1])
            bind: Address = ("0.0.0.0", 0)
        else:
            bind = self.address
        self._transport, _ = await loop.create_datagram_endpoint(lambda: _Protocol(self._from_gcs), local_addr=bind)

    def close(self) -> None:
        if self._transport is not None:
            self._transport.close()
            self._transport = None

    def send(self, data: bytes) -> None:
        if self._transport is not None and self.peer is not None:
            self._transport.sendto(data, self.peer)

    def _from_gcs(self, data: bytes, source: Address) -> None:
        if self.kind == "udpin":
            self.peer = source
        elif source != self.peer:
            return  # udpout: only the ground station we send to speaks for it
        if not self.allow_commands:
            self.held += 1
            now = time.monotonic()
            if now - self._reported_s >= REPORT_EVERY_S:
                self._reported_s = now
                _log.info("ground station %s:%s is read-only: %d datagrams from it held back so far "
                          "(gcs.allow_commands: true lets its commands through)", *source, self.held)
            return
        for target, frame in targets_of(data):
            self.route(target, frame)


class MavsdkRelay:
    """The connection MAVSDK forwards to (`udpout://127.0.0.1:<port>`), relayed to the GCS.
    MAVSDK's own ping requests (one per System, to all) are held back like the guards do."""

    def __init__(self, gcs: GcsPort):
        self.gcs = gcs
        self._mavsdk: Address | None = None
        self._transport: asyncio.DatagramTransport | None = None
        self._ping_wall_s = -1e18
        self.port = 0

    async def start(self) -> str:
        loop = asyncio.get_running_loop()
        await self.gcs.start()
        self._transport, _ = await loop.create_datagram_endpoint(lambda: _Protocol(self._from_mavsdk),
                                                                 local_addr=("127.0.0.1", 0))
        self.port = int(self._transport.get_extra_info("sockname")[1])
        return f"udpout://127.0.0.1:{self.port}"

    def close(self) -> None:
        if self._transport is not None:
            self._transport.close()
            self._transport = None
        self.gcs.close()

    def _from_mavsdk(self, data: bytes, source: Address) -> None:
        if self._mavsdk is None:
            self._mavsdk = source  # MAVSDK's own socket: the first to speak on our private port
        elif source != self._mavsdk:
            return
        if is_ping_request(data):
            now = time.monotonic()
            if now - self._ping_wall_s < PING_EVERY_WALL_S:
                return
            self._ping_wall_s = now
        self.gcs.send(data)


class FleetMirror:
    """`swarmctl sitl --gcs`: the stub's vehicles shown to a ground station without a controller.
    `vehicles` maps sysid to the vehicle's own UDP address (`Fleet.local_address`)."""

    def __init__(self, vehicles: dict[int, Address], url: str, allow_commands: bool):
        self.vehicles = vehicles
        self.gcs = GcsPort(url, allow_commands, self._to_vehicle)
        self._peers: dict[int, asyncio.DatagramTransport] = {}
        self._mav = mavlink2.MAVLink(None, srcSystem=BRIDGE_SYSID, srcComponent=BRIDGE_COMPID)

    async def open(self) -> None:
        """The sockets (OSError when the ground station's address cannot be used)."""
        loop = asyncio.get_running_loop()
        try:
            await self.gcs.start()
            for sysid, address in self.vehicles.items():
                self._peers[sysid], _ = await loop.create_datagram_endpoint(
                    partial(_Protocol, partial(self._from_vehicle, address)), local_addr=("127.0.0.1", 0))
        except OSError:
            self.close()
            raise

    def close(self) -> None:
        for t in self._peers.values():
            t.close()
        self._peers.clear()
        self.gcs.close()

    async def run(self) -> None:
        """Relay until cancelled (the caller's task group runs it), then close."""
        try:
            await self._introduce()
        finally:
            self.close()

    async def _introduce(self) -> None:
        """A HEARTBEAT of the bridge component (not MAV_TYPE_GCS: it must not count as a ground
        station for the vehicles' data-link-loss failsafe) keeps each vehicle streaming to us."""
        heartbeat = self._mav.heartbeat_encode(mavlink2.MAV_TYPE_GENERIC, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0,
                                               mavlink2.MAV_STATE_ACTIVE)
        while True:
            data = bytes(heartbeat.pack(self._mav))
            for sysid, t in self._peers.items():
                t.sendto(data, self.vehicles[sysid])
            await asyncio.sleep(KEEPALIVE_WALL_S)

    def _from_vehicle(self, vehicle: Address, data: bytes, source: Address) -> None:
        if source == vehicle:
            self.gcs.send(data)

    def _to_vehicle(self, target: int, frame: bytes) -> None:
        for sysid, t in self._peers.items():
            if target in (0, sysid):
                t.sendto(frame, self.vehicles[sysid])
