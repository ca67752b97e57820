"""Who is really behind each UDP port, heard before MAVSDK takes the ports.

MAVSDK merges two vehicles with the same sysid into one System without a word, and cannot
say which connection a System came from. So before handing the ports to MAVSDK we listen on
each mission port ourselves for a moment and note which sysids send autopilot HEARTBEATs
there. That proves the sysid <-> port pinning of the mission, and catches a port already bound
by another program (our bind fails instead of silently sharing the traffic). Only HEARTBEATs
are read, and the kernel drops the rest where it can (socket_filter.heartbeat_filter): the
census listens before any stream can be switched off.
"""

from __future__ import annotations

import asyncio
import socket
from dataclasses import dataclass, field
from functools import partial
from urllib.parse import urlsplit

from pymavlink.dialects.v20 import common as mavlink2

from .socket_filter import heartbeat_filter

__all__ = ["PortCensus", "take_census", "udp_listen_address"]

_GCS_TYPE = 6  # MAV_TYPE_GCS: other ground stations on the port are not vehicles


def udp_listen_address(url: str) -> tuple[str, int] | None:
    """(host, port) a `udpin://` (or legacy `udp://`) URL listens on; None for other kinds."""
    parts = urlsplit(url)
    if parts.scheme not in ("udpin", "udp"):
        return None
    host = parts.hostname or "0.0.0.0"
    if parts.port is None:
        return None
    return host, parts.port


@dataclass
class PortCensus:
    address: tuple[str, int]
    sysids: set[int] = field(default_factory=set)
    bind_error: str | None = None


class _Listener(asyncio.DatagramProtocol):
    def __init__(self, census: PortCensus, heard: asyncio.Event):
        self.census, self.heard = census, heard

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        # a fresh parser per datagram: a torn frame must not swallow the next one
        parser = mavlink2.MAVLink(None)
        parser.robust_parsing = True
        try:
            msgs = parser.parse_buffer(data) or []
        except Exception:  # noqa: BLE001 - garbage on the port is not our problem here
            return
        for msg in msgs:
            if msg.get_type() == "HEARTBEAT" and msg.type != _GCS_TYPE and msg.get_srcComponent() == 1:
                self.census.sysids.add(msg.get_srcSystem())
                self.heard.set()


async def take_census(addresses: list[tuple[str, int]], *, timeout_s: float, settle_s: float = 1.3) -> list[PortCensus]:
    """Listen on every address at once until each heard a vehicle (plus `settle_s` to catch a
    second one: heartbeats come at 1 Hz) or `timeout_s` passes. Wall-clock seconds."""
    loop = asyncio.get_running_loop()
    results = [PortCensus(a) for a in addresses]
    transports = []
    events = []
    try:
        for census in results:
            heard = asyncio.Event()
            events.append(heard)
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            # before the bind, so nothing is queued unfiltered: the census reads HEARTBEATs only,
            # and a fleet on PX4's onboard rates floods it (socket_filter.py)
            heartbeat_filter(sock).set(True)
            try:
                sock.bind(census.address)  # no SO_REUSEADDR: fail loudly if someone holds it
            except OSError as exc:
                sock.close()
                census.bind_error = exc.strerror or str(exc)
                heard.set()
                continue
            sock.setblocking(False)
            transport, _ = await loop.create_datagram_endpoint(partial(_Listener, census, heard), sock=sock)
            transports.append(transport)

        async def all_heard() -> None:
            await asyncio.gather(*(e.wait() for e in events))
            await asyncio.sleep(settle_s)

        try:
            await asyncio.wait_for(all_heard(), timeout_s)
        except TimeoutError:
            pass
    finally:
        for t in transports:
            t.close()
        await asyncio.sleep(0)  # the sockets close on the loop's next turn: the guards bind next
    return results
