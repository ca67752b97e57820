"""The radio medium's shell: the rule (`radio.py`) applied to the fleet's datagrams.

Each tick the fleet hands in where the vehicles are; every datagram between a vehicle and its
ground station (either way) then asks `admit()` whether it gets through and how late: dropped
if the vehicle is not joined to the base, or (soft edge) by a seeded draw against its route's
delivery chance, else delayed by hops x hop_latency_s. Late datagrams wait in a bounded
`DelayLine` per vehicle and direction, which the fleet's courier task empties when they are due.

Delays are in wall seconds, as all of the stub's link timing is (clock.py: a GCS heartbeats at
1 Hz of wall time and MAVSDK's timeouts are wall-clock at any speed factor); where the vehicles
are follows the simulated world.
"""

from __future__ import annotations

import asyncio
import math
import random
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Generic, TypeVar

from .radio import Box, Point, RadioModel, Route, routes, sik_noise, sik_rssi
from .vehicle.geo import GeoOrigin
from .wire.stream_messages import RadioStatus

T = TypeVar("T")
QUEUE_LIMIT = 512  # datagrams in flight per vehicle and direction; more are dropped (overflow)
MOVED_M = 0.01  # routes are recomputed once a radio moved this far: the edge's resolution
RADIO_STATUS_PERIOD_S = 1.0  # wall seconds, as a SiK radio reports
# MAV_COMP_ID_TELEMETRY_RADIO, as SiK's 'D'. SiK's system id is '3' (51); the stub's radio reports
# under its vehicle's sysid instead, so that MAVSDK sees no system 51 on every vehicle's port.
RADIO_COMPONENT_ID = 68


class Direction(Enum):
    UPLINK = "uplink"  # ground station -> vehicle
    DOWNLINK = "downlink"  # vehicle -> ground station


@dataclass(frozen=True)
class RadioSettings:
    """A fleet's radio medium, as plain data (`Fleet(radio=...)`, `px4_stub(radio=...)`).

    The base station's radio stands `base_antenna_m` above the ground at `base_lat_lon`
    (lat_deg, lon_deg), by default over the first vehicle's home. The ground is the first
    vehicle's home altitude (the stub's world is flat). Boxes are metres in a local frame (x
    east, y north) around `frame_origin` (lat_deg, lon_deg; default: the base radio's spot)."""

    range_m: float
    base_lat_lon: tuple[float, float] | None = None
    base_antenna_m: float = 0.0
    hop_latency_s: float = 0.01
    soft_edge: bool = False
    path_loss_exponent: float = 2.0
    obstacle_loss_db: float = 20.0
    shadowing_sigma_db: float = 4.0
    fade_width_db: float = 2.0
    seed: int = 0
    boxes: tuple[Box, ...] = ()
    frame_origin: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.hop_latency_s) and 0 <= self.hop_latency_s <= 10.0):
            raise ValueError(f"radio hop_latency_s must be in 0..10, got {self.hop_latency_s!r}")
        if not (math.isfinite(self.base_antenna_m) and self.base_antenna_m >= 0):
            raise ValueError(f"radio base_antenna_m must be >= 0, got {self.base_antenna_m!r}")
        for name in ("base_lat_lon", "frame_origin"):
            spot = getattr(self, name)
            if spot is not None and not (len(spot) == 2 and all(math.isfinite(v) for v in spot)):
                raise ValueError(f"radio {name} must be (lat_deg, lon_deg), got {spot!r}")
        self.model()  # the model's own checks (range, exponents, ...)

    def model(self) -> RadioModel:
        return RadioModel(
            self.range_m, self.path_loss_exponent, self.obstacle_loss_db, tuple(self.boxes), self.soft_edge,
            self.shadowing_sigma_db, self.fade_width_db, self.seed,
        )

    @classmethod
    def coerce(cls, raw: RadioSettings | Mapping[str, Any] | None) -> RadioSettings | None:
        """Settings as given, or from a plain mapping (boxes as mappings or Box)."""
        if raw is None or isinstance(raw, RadioSettings):
            return raw
        fields = dict(raw)
        boxes = fields.pop("boxes", ())
        fields["boxes"] = tuple(b if isinstance(b, Box) else Box(**b) for b in boxes)
        for name in ("base_lat_lon", "frame_origin"):
            if fields.get(name) is not None:
                fields[name] = tuple(fields[name])
        return cls(**fields)


@dataclass
class DirectionCounts:
    delivered: int = 0
    unreachable: int = 0  # no path of radios in range to the base
    lost: int = 0  # soft edge: the draw against the route's delivery chance failed
    overflow: int = 0  # the delay line was full

    @property
    def dropped(self) -> int:
        return self.unreachable + self.lost + self.overflow


@dataclass
class RadioCounts:
    """What the medium did with one vehicle's datagrams since the fleet started."""

    uplink: DirectionCounts = field(default_factory=DirectionCounts)
    downlink: DirectionCounts = field(default_factory=DirectionCounts)

    @property
    def dropped(self) -> int:
        return self.uplink.dropped + self.downlink.dropped

    def of(self, direction: Direction) -> DirectionCounts:
        return self.uplink if direction == Direction.UPLINK else self.downlink

    def copy(self) -> RadioCounts:
        return RadioCounts(DirectionCounts(**vars(self.uplink)), DirectionCounts(**vars(self.downlink)))


class DelayLine(Generic[T]):
    """Datagrams in flight, first in first out: a radio delivers in order, so one sent later
    is never due earlier (when the route shortens, it waits for the one before it)."""

    def __init__(self, limit: int = QUEUE_LIMIT) -> None:
        self._items: deque[tuple[float, T]] = deque()
        self._limit = limit

    def __len__(self) -> int:
        return len(self._items)

    def push(self, due_s: float, item: T) -> bool:
        """False when full (the item is dropped)."""
        if len(self._items) >= self._limit:
            return False
        if self._items:
            due_s = max(due_s, self._items[-1][0])
        self._items.append((due_s, item))
        return True

    def pop_due(self, now_s: float) -> list[T]:
        out = []
        while self._items and self._items[0][0] <= now_s:
            out.append(self._items.popleft()[1])
        return out

    def next_due_s(self) -> float | None:
        return self._items[0][0] if self._items else None

    def clear(self) -> None:
        self._items.clear()


class RadioMedium:
    def __init__(self, settings: RadioSettings, homes: Mapping[int, tuple[float, float, float]]) -> None:
        """`homes`: sysid -> (lat_deg, lon_deg, alt_amsl_m) where each vehicle stands at start."""
        if not homes:
            raise ValueError("a radio medium needs at least one vehicle")
        self.settings = settings
        self.model = settings.model()
        first = next(iter(homes.values()))
        ground_alt_m = first[2]
        base_lat, base_lon = settings.base_lat_lon or (first[0], first[1])
        lat, lon = settings.frame_origin or (base_lat, base_lon)
        self.frame = GeoOrigin(lat, lon, ground_alt_m)
        self.base_m: Point = self.frame.to_local(base_lat, base_lon, ground_alt_m + settings.base_antenna_m)
        self.counts: dict[int, RadioCounts] = {sysid: RadioCounts() for sysid in homes}
        self._routes: dict[int, Route] = {}
        self._positions: dict[int, Point] = {}
        # one stream of draws per vehicle, so a vehicle's losses do not depend on another's traffic
        self._rng = {sysid: random.Random(settings.seed * 1_000_003 + sysid) for sysid in homes}
        self._status_due_s: dict[int, float] = {}

    def update(self, positions: Mapping[int, tuple[float, float, float]]) -> None:
        """positions: sysid -> (lat_deg, lon_deg, alt_amsl_m) of every vehicle whose radio is on."""
        local = {sysid: self.frame.to_local(*where) for sysid, where in positions.items()}
        # a fleet standing still keeps its routes: the mesh costs nothing until something moves
        last = self._positions
        if last.keys() == local.keys() and all(math.dist(p, last[k]) < MOVED_M for k, p in local.items()):
            return
        self._positions = local
        self._routes = routes(self.model, self.base_m, local)

    def route(self, sysid: int) -> Route | None:
        return self._routes.get(sysid)

    def routes(self) -> dict[int, Route]:
        return dict(self._routes)

    def admit(self, sysid: int, direction: Direction) -> float | None:
        """The delay (wall s) one datagram of this vehicle's takes, or None: dropped (and counted)."""
        counts = self.counts[sysid].of(direction)
        route = self._routes.get(sysid)
        if route is None:
            counts.unreachable += 1
            return None
        if route.delivery_p < 1.0 and self._rng[sysid].random() >= route.delivery_p:
            counts.lost += 1
            return None
        counts.delivered += 1
        return route.hops * self.settings.hop_latency_s

    def overflowed(self, sysid: int, direction: Direction) -> None:
        counts = self.counts[sysid].of(direction)
        counts.delivered -= 1
        counts.overflow += 1

    def radio_status(self, sysid: int, now_wall_s: float, txbuf_percent: int = 100) -> RadioStatus | None:
        """What the base's radio reports on this vehicle's link when a report is due (1 Hz), or
        None. SiK injects RADIO_STATUS only while it hears its peer, so none while unjoined.
        rssi: the power the base receives (its last hop); remrssi: the vehicle's (its first)."""
        due_s = self._status_due_s.get(sysid)
        if due_s is not None and now_wall_s < due_s:
            return None
        route = self._routes.get(sysid)
        if route is None:
            return None
        self._status_due_s[sysid] = now_wall_s + RADIO_STATUS_PERIOD_S
        noise = sik_noise()
        return RadioStatus(
            rssi=sik_rssi(route.last_hop.margin_db), remrssi=sik_rssi(route.first_hop.margin_db),
            txbuf_percent=txbuf_percent, noise=noise, remnoise=noise,
            rxerrors=self.counts[sysid].downlink.lost & 0xFFFF, fixed=0,
        )


def homes_of(specs: Sequence[Any]) -> dict[int, tuple[float, float, float]]:
    return {s.sysid: (s.home_lat_deg, s.home_lon_deg, s.home_alt_amsl_m) for s in specs}


Deliver = Callable[[bytes, tuple[str, int]], None]


class RadioPort:
    """One vehicle's datagrams through the medium, on the fleet's event loop: each is admitted
    or dropped at once, and a late one waits in its direction's delay line until a timer
    delivers it. Times are the loop's (monotonic wall) clock."""

    def __init__(self, medium: RadioMedium, sysid: int, loop: asyncio.AbstractEventLoop) -> None:
        self.medium = medium
        self.sysid = sysid
        self._loop = loop
        self._lines: dict[Direction, DelayLine[tuple[Deliver, bytes, tuple[str, int]]]] = {
            d: DelayLine() for d in Direction
        }
        self._timers: dict[Direction, asyncio.TimerHandle] = {}

    def uplink(self, data: bytes, sender: tuple[str, int], deliver: Deliver) -> None:
        self._pass(Direction.UPLINK, deliver, data, sender)

    def downlink(self, data: bytes, address: tuple[str, int], deliver: Deliver) -> None:
        self._pass(Direction.DOWNLINK, deliver, data, address)

    def txbuf_percent(self) -> int:
        """Free space in the vehicle's transmit queue, as RADIO_STATUS.txbuf says it."""
        used = len(self._lines[Direction.DOWNLINK])
        return max(0, 100 - (100 * used) // QUEUE_LIMIT)

    def close(self) -> None:
        for timer in self._timers.values():
            timer.cancel()
        self._timers.clear()
        for line in self._lines.values():
            line.clear()

    def _pass(self, direction: Direction, deliver: Deliver, data: bytes, peer: tuple[str, int]) -> None:
        delay_s = self.medium.admit(self.sysid, direction)
        if delay_s is None:
            return
        line = self._lines[direction]
        if delay_s == 0.0 and not len(line):
            deliver(data, peer)
            return
        if not line.push(self._loop.time() + delay_s, (deliver, data, peer)):
            self.medium.overflowed(self.sysid, direction)
            return
        self._arm(direction)

    def _arm(self, direction: Direction) -> None:
        due_s = self._lines[direction].next_due_s()
        if due_s is not None and direction not in self._timers:
            self._timers[direction] = self._loop.call_at(due_s, self._drain, direction)

    def _drain(self, direction: Direction) -> None:
        del self._timers[direction]
        for deliver, data, peer in self._lines[direction].pop_due(self._loop.time()):
            deliver(data, peer)
        self._arm(direction)
