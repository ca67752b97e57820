"""The manual clock and the fake vehicle that the shell's unit tests stand on."""

from __future__ import annotations

import asyncio
import math

import pytest

from swarmctl.control.clock import ManualClock, ScaledClock
from swarmctl.control.fake import FakeLink
from swarmctl.control.link import LinkError
from swarmctl.core.geo import LocalFrame


async def test_manual_clock_wakes_sleepers_in_deadline_order() -> None:
    clock = ManualClock(speed_factor=10.0)
    woke: list[tuple[str, float]] = []

    async def nap(name: str, wall_s: float) -> None:
        await clock.sleep_wall(wall_s)
        woke.append((name, clock.wall_s()))

    tasks = [asyncio.ensure_future(nap("b", 2.0)), asyncio.ensure_future(nap("a", 1.0)),
             asyncio.ensure_future(nap("c", 2.0))]
    await asyncio.sleep(0)
    clock.advance(1.5)
    await asyncio.sleep(0)
    assert [n for n, _ in woke] == ["a"] and clock.wall_s() == 1.5 and clock.now_s() == 15.0
    clock.advance(10.0)
    await asyncio.gather(*tasks)
    assert [n for n, _ in woke] == ["a", "b", "c"]  # deadline order, ties as they came
    async with clock.running():  # driven, each sleeper wakes at its own deadline
        await nap("d", 0.25)
    assert woke[-1] == ("d", 11.75)


async def test_running_manual_clock_jumps_idle_time_and_refuses_to_spin() -> None:
    clock = ManualClock(speed_factor=5.0)
    async with clock.running():
        await clock.sleep(500.0)  # 100 wall s, in no real time
        assert clock.now_s() == pytest.approx(500.0)
    clock2 = ManualClock()
    with pytest.raises(TimeoutError):
        async with clock2.running(limit_wall_s=10.0):
            await clock2.sleep_wall(11.0)


async def test_scaled_clock_runs_mission_time_faster() -> None:
    clock = ScaledClock(20.0)
    t0, w0 = clock.now_s(), clock.wall_s()
    await clock.sleep(2.0)  # 0.1 wall s
    assert clock.now_s() - t0 >= 2.0 and clock.wall_s() - w0 >= 0.1
    with pytest.raises(ValueError):
        ScaledClock(0.0)


async def test_fake_vehicle_takes_off_flies_returns_and_disarms() -> None:
    clock = ManualClock()
    frame = LocalFrame(44.0, 9.0, 100.0)
    link = FakeLink("u", 1, clock, frame, (0.0, 0.0))
    async with clock.running():
        with pytest.raises(LinkError):
            await link.takeoff()  # not armed
        await link.set_takeoff_altitude(6.0)
        await link.arm()
        await link.takeoff()
        await clock.sleep(1.0)  # 2.5 of 6 m at 2.5 m/s
        assert link.telemetry().in_air and link.telemetry().landed_state == "taking_off"
        await clock.sleep(10.0)
        tel = link.telemetry()
        assert tel.rel_alt_m == pytest.approx(6.0) and tel.flight_mode == "hold" and tel.landed_state == "in_air"
        lat, lon, alt = frame.to_global(20.0, 0.0, 6.0)
        await link.goto(lat, lon, alt, 0.0)
        await clock.sleep(2.0)
        x, _, _ = frame.to_local(link.telemetry().lat_deg or 0, link.telemetry().lon_deg or 0,
                                 link.telemetry().alt_amsl_m or 0)
        assert x == pytest.approx(10.0, abs=0.01)  # 5 m/s
        await clock.sleep(3.0)
        assert link.truth().x_m == pytest.approx(20.0)
        await link.return_to_launch()
        await clock.sleep(60.0)
        body = link.truth()
        assert not body.armed and body.h_m == 0.0 and math.hypot(body.x_m, body.y_m) < 0.02
        assert not link.telemetry().in_air


async def test_fake_link_faults() -> None:
    clock = ManualClock()
    link = FakeLink("u", 1, clock, LocalFrame(44.0, 9.0, 0.0), (0.0, 0.0))
    async with clock.running():
        link.refuse["arm"] = "denied"
        with pytest.raises(LinkError, match="command_denied"):
            await link.arm()
        link.refuse["arm"] = "no_ack"
        t = clock.wall_s()
        with pytest.raises(LinkError, match="timeout"):
            await link.arm()
        assert clock.wall_s() - t == pytest.approx(2.0)
        del link.refuse["arm"]
        await clock.sleep(1.0)
        cut_s = clock.now_s()
        link.cut_link()
        await clock.sleep(5.0)
        tel = link.telemetry()
        assert not tel.connected and tel.position_t_s == cut_s and tel.connected_t_s == cut_s
        with pytest.raises(LinkError, match="timeout"):
            await link.hold()
        link.restore_link()
        assert link.telemetry().connected and link.telemetry().position_t_s == clock.now_s()
        link.gps_ok = False
        seen = link.telemetry().position_t_s
        await clock.sleep(10.0)
        assert link.telemetry().position_t_s == seen
