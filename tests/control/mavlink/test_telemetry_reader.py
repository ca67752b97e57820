"""When `Reader` calls MAVSDK's state getters: after a frame they come from has passed the guard
and settled, or once a second with no news; every look when there is no guard to say. A fake
MAVSDK counts the calls; a manual clock moves time."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import pytest

from swarmctl.control.clock import ManualClock
from swarmctl.control.mavlink.telemetry import (
    SETTLE_WALL_S,
    SLOW_WALL_S,
    STATE_REFRESH_WALL_S,
    Reader,
)


class _Named:
    def __init__(self, name: str):
        self.name = name


class FakeTelemetry:
    """MAVSDK's synchronous Telemetry getters, each call counted; `values` is what they return."""

    def __init__(self) -> None:
        self.calls: dict[str, int] = {}
        self.values: dict[str, Any] = {
            "landed_state": _Named("ON_GROUND"), "armed": False, "flight_mode": _Named("HOLD"), "health_all_ok": True,
            "battery": SimpleNamespace(remaining_percent=90.0),
            "home": SimpleNamespace(latitude_deg=44.4056, longitude_deg=8.9463, absolute_altitude_m=50.0),
            "position": SimpleNamespace(latitude_deg=44.4056, longitude_deg=8.9463, absolute_altitude_m=50.0,
                                        relative_altitude_m=0.0)}

    def __getattr__(self, name: str) -> Any:
        values = self.__dict__["values"]
        if name not in values:
            raise AttributeError(name)

        def getter() -> Any:
            self.calls[name] = self.calls.get(name, 0) + 1
            return values[name]
        return getter


class FakeSystem:
    def is_connected(self) -> bool:
        return True


class Guard:
    """What a LinkGuard hands the Reader: counted fixes and the states' news."""

    def __init__(self) -> None:
        self.positions = 0
        self.position_t_s: float | None = None
        self.news_wall_s: dict[int, float] = {}
        self.heartbeat_t_s: float | None = None
        self.fix: tuple[float, float, float, float] | None = None


def _reader(source: Any) -> tuple[Reader, FakeTelemetry, ManualClock]:
    clock = ManualClock()
    tel = FakeTelemetry()
    return Reader("uav1", FakeSystem(), tel, RuntimeError, clock, source), tel, clock


def _look_for(reader: Reader, clock: ManualClock, wall_s: float, step_s: float = 0.125) -> None:
    """Look as the round watch does, every `step_s` (exact in binary, so no look falls a hair short
    of an interval), for `wall_s`."""
    for _ in range(round(wall_s / step_s)):
        reader.telemetry()
        clock.advance(step_s)


def test_with_no_news_the_states_are_read_once_a_second():
    reader, tel, clock = _reader(Guard())
    _look_for(reader, clock, 4.0)
    # at 0, 1, 2, 3 s: four reads in four seconds (the looks at 4 Hz would have read 16)
    assert tel.calls == {"landed_state": 4, "armed": 4, "flight_mode": 4, "health_all_ok": 4, "battery": 4,
                         "home": 4}
    assert STATE_REFRESH_WALL_S == 1.0 and SLOW_WALL_S < STATE_REFRESH_WALL_S


def test_news_of_a_message_reads_its_getters_only_and_only_once_it_has_settled():
    guard = Guard()
    reader, tel, clock = _reader(guard)
    reader.telemetry()  # the first look reads everything
    first = dict(tel.calls)
    clock.advance(0.3)
    tel.values["landed_state"] = _Named("IN_AIR")
    guard.news_wall_s[245] = clock.wall_s()  # EXTENDED_SYS_STATE just passed: MAVSDK may not have it yet
    assert reader.telemetry().landed_state == "on_ground"
    assert tel.calls == first
    clock.advance(SLOW_WALL_S)
    s = reader.telemetry()  # settled: the landed state alone is read
    assert s.landed_state == "in_air" and s.in_air is True
    assert tel.calls == {**first, "landed_state": 2}
    clock.advance(SLOW_WALL_S)
    reader.telemetry()  # the same news is not read twice
    assert tel.calls == {**first, "landed_state": 2}


@pytest.mark.parametrize(("msgid", "getters"), [
    (0, {"armed", "flight_mode"}), (1, {"battery", "health_all_ok"}), (147, {"battery"}),
    (242, {"home", "health_all_ok"}), (245, {"landed_state"}), (24, {"health_all_ok"})])
def test_each_message_reads_the_getters_mavsdk_sets_from_it(msgid, getters):
    guard = Guard()
    reader, tel, clock = _reader(guard)
    reader.telemetry()
    first = dict(tel.calls)
    clock.advance(0.3)
    guard.news_wall_s[msgid] = clock.wall_s() - SETTLE_WALL_S
    clock.advance(SLOW_WALL_S)
    reader.telemetry()
    assert {k for k, n in tel.calls.items() if n > first[k]} == getters


def test_news_each_second_is_read_each_second_not_at_every_look():
    guard = Guard()
    reader, tel, clock = _reader(guard)
    for i in range(40):  # 4 s, looked at every 0.1 s, a HEARTBEAT each second
        if i % 10 == 3:
            guard.news_wall_s[0] = clock.wall_s()
        reader.telemetry()
        clock.advance(0.1)
    assert tel.calls["armed"] == 5  # the first look, then each heartbeat once
    assert tel.calls["landed_state"] == 4  # no news: once a second


def test_with_no_guard_every_slow_look_reads_every_state():
    reader, tel, clock = _reader(None)
    _look_for(reader, clock, 2.0)
    looks = round(2.0 / SLOW_WALL_S)  # as before the news: at 4 Hz, whatever the stream's rate
    assert tel.calls == dict.fromkeys(("landed_state", "armed", "flight_mode", "health_all_ok", "battery", "home"),
                                      looks)


def test_the_guards_last_heartbeat_reaches_the_snapshot_on_a_slow_look():
    guard = Guard()
    reader, _, clock = _reader(guard)
    assert reader.telemetry().heartbeat_t_s is None  # none passed yet
    guard.heartbeat_t_s = 0.05
    clock.advance(0.125)  # a fast look only: the states (this among them) wait for a slow one
    assert reader.telemetry().heartbeat_t_s is None
    clock.advance(SLOW_WALL_S)
    assert reader.telemetry().heartbeat_t_s == 0.05


def test_without_a_guard_no_heartbeat_time_is_claimed():
    reader, _, clock = _reader(SimpleNamespace(positions=0, position_t_s=None))
    for _ in range(3):
        assert reader.telemetry().heartbeat_t_s is None
        clock.advance(SLOW_WALL_S)


def test_a_guarded_uavs_position_is_the_guards_fix_and_mavsdk_is_never_asked():
    guard = Guard()
    reader, tel, clock = _reader(guard)
    assert reader.telemetry().position_t_s is None
    guard.positions, guard.position_t_s, guard.fix = 1, 0.1, (44.4057, 8.9464, 55.0, 5.0)
    clock.advance(0.125)
    s = reader.telemetry()
    assert (s.lat_deg, s.lon_deg, s.alt_amsl_m, s.rel_alt_m, s.position_t_s) == (44.4057, 8.9464, 55.0, 5.0, 0.1)
    assert s.position_fixes == 1 and "position" not in tel.calls


def test_without_a_guard_the_position_is_mavsdks():
    source = SimpleNamespace(positions=0, position_t_s=None)
    reader, tel, clock = _reader(source)
    source.positions, source.position_t_s = 1, 0.1
    clock.advance(0.125)
    s = reader.telemetry()
    assert (s.lat_deg, s.alt_amsl_m) == (44.4056, 50.0) and tel.calls["position"] == 1
