"""The sockets: one UDP endpoint per vehicle on 127.0.0.1, all on one asyncio loop.

A vehicle sends its streams to its ground-station address (PX4 SITL: UDP 14540+i on localhost)
and to every other peer it heard from recently; replies (ACKs, PARAM_VALUEs) go to the address
the request came from, so both `udpin` clients (MAVSDK) and `udpout` clients work. With a radio
medium (`radio_link.py`) every datagram either way goes through the vehicle's RadioPort: every
ground-side client sits at the base station.
"""

from __future__ import annotations

import asyncio
import logging
import time

from .autopilot import Vehicle
from .radio_link import RadioPort
from .wire.messages import Address, Send

_log = logging.getLogger(__name__)
# A peer that sent nothing for this long stops getting streams (the GCS address always gets them).
PEER_TIMEOUT_S = 10.0


class VehicleEndpoint(asyncio.DatagramProtocol):
    def __init__(self, vehicle: Vehicle, gcs_address: Address) -> None:
        self.vehicle = vehicle
        self.gcs_address = gcs_address
        self._peers: dict[Address, float] = {}
        self._transport: asyncio.DatagramTransport | None = None
        self.radio: RadioPort | None = None
        self.sent_datagrams = 0
        self.received_datagrams = 0

    @classmethod
    async def open(cls, vehicle: Vehicle, gcs_address: Address, bind_host: str = "127.0.0.1") -> VehicleEndpoint:
        loop = asyncio.get_running_loop()
        _, protocol = await loop.create_datagram_endpoint(lambda: cls(vehicle, gcs_address), local_addr=(bind_host, 0))
        return protocol

    @property
    def local_address(self) -> Address:
        assert self._transport is not None
        host, port = self._transport.get_extra_info("sockname")[:2]
        return host, port

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self._transport = transport  # type: ignore[assignment]  # a DatagramTransport at runtime

    def datagram_received(self, data: bytes, addr: Address) -> None:
        self.received_datagrams += 1
        sender = (addr[0], addr[1])
        if self.radio is not None:
            self.radio.uplink(data, sender, self._arrived)
        else:
            self._arrived(data, sender)

    def _arrived(self, data: bytes, sender: Address) -> None:
        if self._transport is None or self._transport.is_closing():
            return
        if sender != self.gcs_address:
            self._peers[sender] = time.monotonic()
        try:
            sends = self.vehicle.on_datagram(data, sender)
        except Exception:  # noqa: BLE001 - one bad datagram must not stop the fleet's loop
            _log.exception("sitl_stub: vehicle %d failed on a datagram from %s", self.vehicle.sysid, sender)
            return
        self.send(sends)

    def error_received(self, exc: Exception) -> None:
        # ICMP port-unreachable while no GCS listens yet: normal, keep sending.
        pass

    def send(self, sends: list[Send]) -> None:
        if not self._open() or not sends:
            return
        everyone = self._everyone()
        codec = self.vehicle.codec
        for item in sends:
            data = codec.encode(item.msg)
            for address in [item.reply_to] if item.reply_to is not None else everyone:
                if self.radio is not None:
                    self.radio.downlink(data, address, self._sendto)
                else:
                    self._sendto(data, address)

    def send_at_base(self, data: bytes) -> None:
        """Bytes that start at the base station (its radio's RADIO_STATUS), to every client:
        they cross no radio link."""
        if self._open():
            for address in self._everyone():
                self._sendto(data, address)

    def _open(self) -> bool:
        return self._transport is not None and not self._transport.is_closing()

    def _everyone(self) -> list[Address]:
        now_s = time.monotonic()
        stale = [p for p, heard_s in self._peers.items() if now_s - heard_s > PEER_TIMEOUT_S]
        for peer in stale:
            del self._peers[peer]
        return [self.gcs_address, *self._peers]

    def _sendto(self, data: bytes, address: Address) -> None:
        transport = self._transport
        if transport is None or transport.is_closing():
            return  # a late datagram of the delay line after the fleet stopped
        try:
            transport.sendto(data, address)
            self.sent_datagrams += 1
        except OSError:
            pass

    def close(self) -> None:
        if self.radio is not None:
            self.radio.close()
        if self._transport is not None:
            self._transport.close()
