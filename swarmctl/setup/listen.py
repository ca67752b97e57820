"""Listen on UDP ports for autopilots (the I/O of `init` and `doctor`): bounded, wall-clock.

Each port is bound as MAVSDK would bind it (udpin: the vehicle sends to us), without
SO_REUSEADDR, so a port another program holds fails loudly instead of sharing its traffic.
A vehicle that has not sent its home yet is asked for it (MAV_CMD_REQUEST_MESSAGE), as PX4
answers it on any link.
"""

from __future__ import annotations

import asyncio
import socket
import time
from functools import partial
from typing import cast

from pymavlink.dialects.v20 import common as mavlink2

from ..mission.model import GROUND_SYSID
from .heard import PortHeard, note

__all__ = ["listen"]

_OUR_SYSID, _OUR_COMPID = GROUND_SYSID, 190  # the controller's own ids (MAV_COMP_ID_MISSIONPLANNER)
_ASK_EVERY_S = 1.0


class _Port(asyncio.DatagramProtocol):
    def __init__(self, heard: PortHeard):
        self.heard = heard
        self.transport: asyncio.DatagramTransport | None = None
        self.senders: dict[int, tuple[str, int]] = {}
        self.mav = mavlink2.MAVLink(None, srcSystem=_OUR_SYSID, srcComponent=_OUR_COMPID)

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self.transport = cast(asyncio.DatagramTransport, transport)

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        parser = mavlink2.MAVLink(None)  # one per datagram: a torn frame must not eat the next
        parser.robust_parsing = True
        try:
            msgs = parser.parse_buffer(data) or []
        except Exception:  # noqa: BLE001 - garbage on the port is no vehicle
            return
        for msg in msgs:
            if msg.get_type() == "BAD_DATA":
                continue
            note(self.heard, msg)
            if msg.get_srcSystem() in self.heard.vehicles:
                self.senders[msg.get_srcSystem()] = addr

    def ask_for_homes(self) -> None:
        for sysid, addr in self.senders.items():
            v = self.heard.vehicles.get(sysid)
            if self.transport is None or v is None or v.home_deg_m is not None:
                continue
            msg = self.mav.command_long_encode(sysid, 1, mavlink2.MAV_CMD_REQUEST_MESSAGE, 0,
                                               mavlink2.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0)
            self.transport.sendto(msg.pack(self.mav), addr)


async def listen(ports: list[int], *, host: str = "0.0.0.0", timeout_s: float = 8.0,
                 quiet_s: float = 2.5) -> list[PortHeard]:
    """What each port heard: listens at least `quiet_s` (two heartbeat periods: a silent port is
    empty, a second vehicle on a port has spoken), then until every vehicle heard has sent all
    that `Vehicle.complete` needs, at most `timeout_s`."""
    loop = asyncio.get_running_loop()
    heard = [PortHeard(p) for p in ports]
    protocols: list[_Port] = []
    transports: list[asyncio.BaseTransport] = []
    try:
        for h in heard:
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            try:
                sock.bind((host, h.port))
            except OSError as exc:
                sock.close()
                h.bind_error = exc.strerror or str(exc)
                continue
            sock.setblocking(False)
            transport, proto = await loop.create_datagram_endpoint(partial(_Port, h), sock=sock)
            transports.append(transport)
            protocols.append(proto)
        start = time.monotonic()
        while (elapsed := time.monotonic() - start) < timeout_s:
            done = all(v.complete for h in heard for v in h.vehicles.values())
            if elapsed >= quiet_s and done:
                break
            for proto in protocols:
                proto.ask_for_homes()
            await asyncio.sleep(min(_ASK_EVERY_S, max(0.05, timeout_s - elapsed)))
    finally:
        for t in transports:
            t.close()
        await asyncio.sleep(0)  # the sockets close on the loop's next turn
    return heard
