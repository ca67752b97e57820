"""The per-port MAVLink guard in front of MAVSDK (the rules are `decide.pinning`'s).

For each UAV with a `udpin://` URL the guard binds the UAV's port itself (without
SO_REUSEADDR: a port someone else holds fails loudly) and a private loopback port that MAVSDK
connects to with `udpout://`. Datagrams from the vehicle are screened by the UAV's `PortPin` and
only its own frames go on to MAVSDK; MAVSDK's datagrams go back to the pinned vehicle only.
Each datagram is cut into frames on its own, so a torn frame never swallows the next one.

MAVSDK pings "to all" once per 5 s from every System it knows, on every connection: with N
vehicles each one is pinged N times per 5 s and answers each (2,000 PINGs a second each way at
100 UAVs, more than all their telemetry). Pings only measure latency (liveness is the
HEARTBEAT's), so the guard passes one ping request per `PING_EVERY_WALL_S` to its vehicle.
Once it has passed one, the rest of that interval's are dropped in the kernel (socket_filter.py:
12,500 requests a second at 250 UAVs, each else a wake-up of the event loop); the next other
datagram from MAVSDK after the interval (its HEARTBEAT comes every second) lifts the filter.

From the vehicle, the streams no decision reads (`drop_msg_ids`: telemetry.UNREAD_MSG_IDS unless
a ground station mirrors the link) are dropped in the kernel from the first datagram on: the
controller switches them off once connected, and until then a PX4's onboard link sends them at
full rate to a controller that is still connecting the rest of the fleet.

The guard reads the position fixes (GLOBAL_POSITION_INT) itself (position.py): it counts them,
keeps the last and when it came, and passes them on to MAVSDK only when a ground station mirrors
the link (`positions_to_mavsdk`); nothing else of MAVSDK's needs them, and they are most of what
MAVSDK's threads would parse. It notes when the last HEARTBEAT went (a link MAVSDK calls down
while heartbeats still pass is MAVSDK's loss, not the vehicle's silence) and when the last frame
of each message a state getter reads from went (`news_wall_s`, telemetry.STATE_MSG_IDS):
MAVSDK's latest value says what the UAV is doing, this says whether that is news (telemetry.py
reads the two together). And it answers the commands a link awaits in `acks` (decide.acks) as
soon as the vehicle's final ack for one it passed goes by: the future ends, or fails with
`Refused` and the ack's MAV_RESULT.
A guarded link sends its gotos and speed changes with no MAVSDK callback (quiet.py), so for
them this is the only answer.
"""

from __future__ import annotations

import asyncio
import logging
import socket
from collections.abc import Callable, Collection

from ..clock import Clock
from ..decide.acks import MAV_RESULT_ACCEPTED, AwaitedAcks, Refused
from ..decide.pinning import Alert, PortPin, split_frames
from .position import GLOBAL_POSITION_INT, Fix, read_fix
from .signing import LinkSigner
from .socket_filter import SocketFilter, ping_filter, stream_filter
from .telemetry import STATE_MSG_IDS

__all__ = ["LinkGuard", "is_ping_request", "PING_EVERY_WALL_S"]

_log = logging.getLogger(__name__)
Address = tuple[str, int]
PING_EVERY_WALL_S = 4.0  # a little less than one System's 5 s, so the vehicle is still pinged that often
_PING = 4
_HEARTBEAT = 0


def _msgid(raw: bytes) -> int:
    return raw[7] | raw[8] << 8 | raw[9] << 16 if raw[0] == 0xFD else raw[5]


def is_ping_request(data: bytes) -> bool:
    """One MAVLink 2 PING addressed to everyone (target 0/0), alone in its datagram (as MAVSDK
    sends every message). A reply (a target set) is not a request."""
    if len(data) < 12 or data[0] != 0xFD:
        return False
    length = data[1]
    if len(data) != 12 + length + (13 if data[2] & 0x01 else 0):
        return False
    if data[7] | data[8] << 8 | data[9] << 16 != _PING:
        return False
    target = data[10 + 12:10 + min(length, 14)]  # after time_usec (8) and seq (4); trailing zeros trimmed
    return not any(target)


class _Outer(asyncio.DatagramProtocol):
    def __init__(self, guard: LinkGuard):
        self.guard = guard

    def datagram_received(self, data: bytes, addr: tuple[str | bytes | int, ...]) -> None:
        self.guard.from_vehicle(data, (str(addr[0]), int(addr[1])))


class _Inner(asyncio.DatagramProtocol):
    def __init__(self, guard: LinkGuard):
        self.guard = guard

    def datagram_received(self, data: bytes, addr: tuple[str | bytes | int, ...]) -> None:
        self.guard.from_mavsdk(data, (str(addr[0]), int(addr[1])))


class LinkGuard:
    def __init__(self, uav: str, sysid: int, listen: Address, clock: Clock,
                 on_alert: Callable[[str, Alert], None] | None = None, signer: LinkSigner | None = None,
                 drop_msg_ids: Collection[int] = (), positions_to_mavsdk: bool = True):
        self.uav, self.listen, self.clock = uav, listen, clock
        self.pin = PortPin(sysid)
        self.signer = signer
        self.on_alert = on_alert
        self._outer: asyncio.DatagramTransport | None = None
        self._inner: asyncio.DatagramTransport | None = None
        self._mavsdk: Address | None = None
        self.inner_port = 0
        self._ping_wall_s = -1e18
        self.pings_held = 0  # ping requests from MAVSDK dropped here, not in the kernel
        self._ping_filter: SocketFilter | None = None
        self._drop_msg_ids = frozenset(drop_msg_ids)
        self.stream_filter: SocketFilter | None = None  # on the vehicle's socket while `on`
        self.positions = 0  # position fixes taken in, and when the last came (mission s), and what it said
        self.position_t_s: float | None = None
        self.fix: Fix | None = None
        self._positions_to_mavsdk = positions_to_mavsdk
        self.news_wall_s: dict[int, float] = {}  # msg id -> wall s its last frame was passed on
        self.heartbeat_t_s: float | None = None  # the last HEARTBEAT passed on (mission s)
        self.acks: AwaitedAcks[asyncio.Future[None]] = AwaitedAcks()

    async def start(self) -> str:
        """Bind both ends; returns the URL MAVSDK should connect with. OSError when the UAV's
        port is taken."""
        loop = asyncio.get_running_loop()
        outer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            outer.bind(self.listen)  # no SO_REUSEADDR: a second bind must fail, not share
        except OSError:
            outer.close()
            raise
        outer.setblocking(False)
        if self._drop_msg_ids:  # before the first datagram can be queued
            self.stream_filter = stream_filter(outer, self._drop_msg_ids)
            self.stream_filter.set(True)
        self._outer, _ = await loop.create_datagram_endpoint(lambda: _Outer(self), sock=outer)
        self._inner, _ = await loop.create_datagram_endpoint(lambda: _Inner(self), local_addr=("127.0.0.1", 0))
        self.inner_port = int(self._inner.get_extra_info("sockname")[1])
        self._ping_filter = ping_filter(self._inner.get_extra_info("socket"))
        return f"udpout://127.0.0.1:{self.inner_port}"

    def close(self) -> None:
        for t in (self._outer, self._inner):
            if t is not None:
                t.close()
        self._outer = self._inner = None

    def _alert(self, alerts: list[Alert]) -> None:
        for a in alerts:
            level = logging.INFO if a.kind == "pinned" else logging.WARNING
            _log.log(level, "%s port %s: %s from %s (sysid %s, %d dropped)", self.uav, self.listen[1], a.kind,
                     a.source, a.sysid, a.dropped)
            if self.on_alert is not None:
                self.on_alert(self.uav, a)

    def from_vehicle(self, data: bytes, source: Address) -> None:
        now = self.clock.wall_s()
        if self.pin.screens_out(source, now):
            return
        alone = self.pin.admit_alone(source, data, now) if self.signer is None else None
        if alone is not None:  # the common case: one frame of ours, as it came
            passed, alerts = alone
            raws = [data]
        else:
            frames = split_frames(data)
            if self.signer is not None:  # only what the vehicle signed with our key, and fresh
                kept = []
                for f in frames:
                    why = self.signer.verify(f.raw, f.sysid, f.compid)
                    if why is None:
                        kept.append(f)
                    else:
                        self.pin.count(why, source, f.sysid, 1)
                frames = kept
            passed, alerts = self.pin.admit(source, frames, now)
            raws = [f.raw for f in frames if f.sysid == self.pin.sysid]
        if alerts:
            self._alert(alerts)
        if passed and self._inner is not None and self._mavsdk is not None:
            onward: list[bytes] | None = None  # the frames left for MAVSDK, once a position is held back
            for i, raw in enumerate(raws):
                msgid = _msgid(raw)
                if msgid == GLOBAL_POSITION_INT:
                    fix = read_fix(raw)
                    if fix is not None:  # a bad checksum is no fix (MAVSDK would drop it too)
                        self.positions += 1
                        self.position_t_s = self.clock.now_s()
                        self.fix = fix
                    if not self._positions_to_mavsdk and onward is None:
                        onward = raws[:i]
                    continue
                if msgid in STATE_MSG_IDS:
                    self.news_wall_s[msgid] = now
                    if msgid == _HEARTBEAT:
                        self.heartbeat_t_s = self.clock.now_s()
                if onward is not None:
                    onward.append(raw)
            if onward is not None:
                passed = b"".join(onward)
            if passed:
                self._inner.sendto(passed, self._mavsdk)
            if self.acks.waiting:
                for raw in raws:
                    answered = self.acks.incoming(raw)
                    if answered is not None and not answered[0].done():
                        future, result = answered
                        if result == MAV_RESULT_ACCEPTED:
                            future.set_result(None)
                        else:
                            future.set_exception(Refused(result))

    def to_vehicle(self, data: bytes) -> None:
        """Frames of an allowed ground station (gcs.py), sent as MAVSDK's are: signed if the swarm
        signs, to the pinned vehicle only."""
        if self.signer is not None:
            signed = [self.signer.sign(f.raw) for f in split_frames(data)]
            data = b"".join(s for s in signed if s is not None)
        if data and self.pin.pinned is not None and self._outer is not None:
            self._outer.sendto(data, self.pin.pinned)

    def from_mavsdk(self, data: bytes, source: Address) -> None:
        if self._mavsdk is None:
            self._mavsdk = source  # MAVSDK's own socket: the first to speak on our private port
        elif source != self._mavsdk:
            return
        now = self.clock.wall_s()
        if is_ping_request(data):
            if now - self._ping_wall_s < PING_EVERY_WALL_S:
                self.pings_held += 1
                return
            self._ping_wall_s = now
            if self._ping_filter is not None:
                self._ping_filter.set(True)
        elif self._ping_filter is not None and self._ping_filter.on and now - self._ping_wall_s >= PING_EVERY_WALL_S:
            self._ping_filter.set(False)
        if self.acks.waiting and self.pin.pinned is not None:
            for f in split_frames(data):
                self.acks.outgoing(f.raw, now)
        self.to_vehicle(data)
