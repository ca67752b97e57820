"""The radio medium's shell parts without sockets (sitl_stub/radio_link.py): admit() per datagram,
the counts, the bounded delay lines, RADIO_STATUS, and a RadioPort on a loop whose time moves
only when told to."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import pytest

from sitl_stub.fleet import DEFAULT_HOME
from sitl_stub.radio import sik_noise, sik_rssi
from sitl_stub.radio_link import (
    QUEUE_LIMIT,
    DelayLine,
    Direction,
    RadioMedium,
    RadioPort,
    RadioSettings,
)
from sitl_stub.vehicle.geo import GeoOrigin

GROUND = GeoOrigin(*DEFAULT_HOME)


def at(x_m: float, y_m: float = 0.0, up_m: float = 0.0) -> tuple[float, float, float]:
    return GROUND.to_global(x_m, y_m, up_m)


def medium(count: int = 2, **settings: Any) -> RadioMedium:
    return RadioMedium(RadioSettings(**{"range_m": 30.0, **settings}), {k: at(0.0) for k in range(1, count + 1)})


def test_a_joined_vehicles_datagrams_wait_hops_times_the_hop_latency_and_an_unjoined_ones_are_dropped() -> None:
    m = medium(3, hop_latency_s=0.05)
    m.update({1: at(20.0), 2: at(45.0), 3: at(100.0)})
    assert m.admit(1, Direction.DOWNLINK) == pytest.approx(0.05)
    assert m.admit(2, Direction.UPLINK) == pytest.approx(0.10)  # through vehicle 1
    assert m.admit(3, Direction.UPLINK) is None
    assert m.admit(3, Direction.DOWNLINK) is None
    counts = m.counts
    assert (counts[1].downlink.delivered, counts[2].uplink.delivered) == (1, 1)
    assert (counts[3].uplink.unreachable, counts[3].downlink.unreachable, counts[3].dropped) == (1, 1, 2)


def test_the_base_radio_stands_base_antenna_m_above_the_ground_at_base_lat_lon() -> None:
    lat, lon, _ = at(50.0)
    m = medium(1, base_lat_lon=(lat, lon), base_antenna_m=20.0)
    m.update({1: at(50.0, 0.0, 50.0)})  # 30 m above the antenna: at the edge
    assert m.route(1) is not None
    m.update({1: at(50.0, 0.0, 50.5)})
    assert m.route(1) is None
    m.update({1: at(0.0)})  # home: 50 m along the ground, 20 m below the antenna
    assert m.route(1) is None


def test_a_vehicle_left_out_of_the_update_relays_nothing() -> None:
    m = medium(2)
    m.update({1: at(25.0), 2: at(50.0)})
    assert m.route(2) is not None and m.route(2).hops == 2  # type: ignore[union-attr]
    m.update({2: at(50.0)})  # vehicle 1's radio is off (crashed)
    assert m.route(2) is None


def test_soft_edge_losses_are_seeded_and_near_the_routes_delivery_chance() -> None:
    def losses(seed: int) -> list[bool]:
        m = medium(1, soft_edge=True, shadowing_sigma_db=0.0, seed=seed)
        m.update({1: at(30.0)})  # at the edge: one half
        return [m.admit(1, Direction.DOWNLINK) is None for _ in range(2000)]

    assert losses(3) == losses(3)
    assert losses(3) != losses(4)
    assert 900 < sum(losses(3)) < 1100
    m = medium(1, soft_edge=True, shadowing_sigma_db=0.0, seed=3)
    m.update({1: at(30.0)})
    for _ in range(2000):
        m.admit(1, Direction.DOWNLINK)
    assert m.counts[1].downlink.lost == sum(losses(3))


def test_radio_status_comes_once_a_second_and_only_while_joined() -> None:
    m = medium(2)
    m.update({1: at(10.0), 2: at(39.0)})
    first = m.radio_status(2, 100.0, txbuf_percent=90)
    assert first is not None
    assert m.radio_status(2, 100.5) is None
    assert m.radio_status(2, 101.0) is not None
    # vehicle 2 reaches the base through vehicle 1: the base hears vehicle 1's strong 10 m link,
    # vehicle 2 its own 29 m hop, near the edge
    assert first.rssi == sik_rssi(20.0 * math.log10(30.0 / 10.0))
    assert first.remrssi == sik_rssi(20.0 * math.log10(30.0 / 29.0)) < first.rssi
    assert first.noise == first.remnoise == sik_noise()
    assert first.txbuf_percent == 90
    m.update({1: at(10.0), 2: at(80.0)})
    assert m.radio_status(2, 200.0) is None


def test_a_delay_line_keeps_order_and_its_bound() -> None:
    line: DelayLine[int] = DelayLine(limit=3)
    assert line.push(2.0, 1) and line.push(1.0, 2) and line.push(3.0, 3)
    assert not line.push(0.0, 4)  # full: dropped
    assert line.pop_due(1.5) == []  # the second waits for the first: a radio delivers in order
    assert line.pop_due(2.0) == [1, 2]
    assert line.next_due_s() == 3.0 and len(line) == 1


class StepLoop:
    """The two things a RadioPort asks of its event loop, with a time that moves when told to."""

    def __init__(self) -> None:
        self.now_s = 0.0
        self.timers: list[tuple[float, Callable[..., None], tuple[Any, ...]]] = []

    def time(self) -> float:
        return self.now_s

    def call_at(self, when_s: float, fn: Callable[..., None], *args: Any) -> Any:
        self.timers.append((when_s, fn, args))
        return self

    def cancel(self) -> None:
        pass

    def advance(self, dt_s: float) -> None:
        self.now_s += dt_s
        while due := [t for t in self.timers if t[0] <= self.now_s]:
            for timer in due:
                self.timers.remove(timer)
                timer[1](*timer[2])


def test_a_radio_port_delivers_late_datagrams_when_due_and_counts_overflow() -> None:
    m = medium(2, hop_latency_s=0.1)
    m.update({1: at(20.0), 2: at(45.0)})
    loop = StepLoop()
    port = RadioPort(m, 2, loop)  # type: ignore[arg-type]
    got: list[tuple[bytes, tuple[str, int]]] = []
    gcs = ("127.0.0.1", 14540)
    port.downlink(b"a", gcs, lambda d, a: got.append((d, a)))
    port.downlink(b"b", gcs, lambda d, a: got.append((d, a)))
    loop.advance(0.15)
    assert got == []  # two hops: 0.2 s
    loop.advance(0.05)
    assert got == [(b"a", gcs), (b"b", gcs)]
    for _ in range(QUEUE_LIMIT + 5):
        port.uplink(b"x", gcs, lambda d, a: None)
    assert m.counts[2].uplink.overflow == 5 and m.counts[2].uplink.delivered == QUEUE_LIMIT
    assert port.txbuf_percent() == 100  # the downlink line is empty; the uplink's is full


def test_without_delay_a_datagram_passes_at_once() -> None:
    m = medium(1, hop_latency_s=0.0)
    m.update({1: at(5.0)})
    got: list[bytes] = []
    RadioPort(m, 1, StepLoop()).uplink(b"now", ("127.0.0.1", 1), lambda d, a: got.append(d))  # type: ignore[arg-type]
    assert got == [b"now"]


def test_settings_from_plain_data_and_bad_settings_refused() -> None:
    s = RadioSettings.coerce({"range_m": 50.0, "base_lat_lon": [47.0, 8.0],
                              "boxes": [{"x_min_m": 0, "y_min_m": 0, "x_max_m": 1, "y_max_m": 1}]})
    assert s is not None and s.base_lat_lon == (47.0, 8.0) and s.boxes[0].x_max_m == 1
    for bad in ({"range_m": 0.0}, {"range_m": 10.0, "hop_latency_s": -1.0}, {"range_m": 10.0, "base_antenna_m": -2.0},
                {"range_m": 10.0, "base_lat_lon": (47.0,)}):
        with pytest.raises((ValueError, TypeError)):
            RadioSettings.coerce(bad)
