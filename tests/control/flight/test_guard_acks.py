"""A goto or speed change ends when its vehicle's answer passes the guard, and goes to MAVSDK with no
Python callback (quiet.py): the guard's answer, a refusal named as MAVSDK names it, or a timeout.
Real mavsdk, real stub, loopback."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

import pytest

from swarmctl.control.clock import ScaledClock
from swarmctl.control.link import LinkError
from swarmctl.control.mavlink.mavsdk_link import MavsdkHub, MavsdkUavLink
from swarmctl.control.sitl import fleet_for_mission

from ..harness import flight, make_mission

pytestmark = pytest.mark.timeout(120)


@asynccontextmanager
async def one_uav() -> AsyncIterator[tuple[Any, Any, MavsdkHub, MavsdkUavLink]]:
    mission = make_mission(1)
    async with fleet_for_mission(mission, speed_factor=10, radio=False) as fleet, \
            MavsdkHub(mission, ScaledClock(10.0)) as hub:
        links, missing = await asyncio.wait_for(hub.connect(), 30)
        link = links["uav1"]
        assert isinstance(link, MavsdkUavLink) and not missing
        yield mission, fleet, hub, link


async def take_off(link: MavsdkUavLink, fleet: Any) -> None:
    await link.arm()
    await link.takeoff()

    async def airborne() -> None:
        while fleet.state(link.sysid).landed_state.name != "IN_AIR":
            await asyncio.sleep(0.05)
    await asyncio.wait_for(airborne(), 30)


async def test_refused_and_accepted_gotos_are_answered_at_the_guard_with_no_callback_to_mavsdk():
    async with one_uav() as (mission, fleet, hub, link):
        # the pinned MAVSDK-Python offers the C calls (else the link would go through the plugin)
        assert link._quiet_goto is not None and link._quiet_speed is not None
        callbacks = link._action._callbacks  # what the plugin keeps of every callback it wrapped
        held = len(callbacks)
        guard = hub._guards["uav1"]
        lat, lon = mission.origin.lat_deg, mission.origin.lon_deg
        alt = mission.origin.alt_amsl_m + 6.0

        # on the ground a PX4 denies DO_REPOSITION: MAVSDK's name for that, read at the guard
        with pytest.raises(LinkError) as refused:
            await link.goto(lat, lon, alt, 0.0)
        assert refused.value.reason == "command_denied"
        assert guard.acks.answered == 1 and not guard.acks.waiting

        await take_off(link, fleet)
        await link.set_speed(3.0)
        await link.goto(lat + 1e-5, lon, alt, 0.0)
        assert guard.acks.answered == 3 and not guard.acks.waiting  # and the speed change, the goto
        assert len(callbacks) == held  # MAVSDK was handed no Python callback
        # and the vehicle took it: the stub's own target (not its telemetry)
        vehicle = fleet.vehicle(1)
        x_m, y_m, _ = vehicle.origin.to_local(lat + 1e-5, lon, 0.0)
        target = vehicle.commander.target
        assert (target.x_m, target.y_m) == (pytest.approx(x_m, abs=0.01), pytest.approx(y_m, abs=0.01))


async def test_every_goto_of_a_flight_is_answered_at_the_guard(tmp_path):
    mission = make_mission(2)
    async with flight(mission, tmp_path, max_rounds=2) as (_, swarm):
        summary = await asyncio.wait_for(swarm.run(), 90)
        guards = swarm._hub._guards  # type: ignore[union-attr]
        answered = {u: g.acks.answered for u, g in guards.items()}
        waiting = [u for u, g in guards.items() if g.acks.waiting]
    assert set(summary.landed) == {"uav1", "uav2"} and not summary.lost
    assert all(n >= 1 for n in answered.values()) and not waiting, answered


async def test_a_goto_the_vehicle_refuses_or_never_answers_fails_as_mavsdks_would():
    async with one_uav() as (mission, fleet, hub, link):
        guard = hub._guards["uav1"]
        await take_off(link, fleet)
        lat, lon = mission.origin.lat_deg + 2e-5, mission.origin.lon_deg
        alt = mission.origin.alt_amsl_m + 6.0
        fleet.inject(1, "refuse_commands", mode="nack")
        with pytest.raises(LinkError) as refused:
            await link.goto(lat, lon, alt, 0.0)
        assert refused.value.reason == "command_denied" and not guard.acks.waiting
        fleet.clear(1, "refuse_commands")
        fleet.inject(1, "refuse_commands", mode="no_ack")
        with pytest.raises(LinkError) as silent:
            await link.set_speed(2.0)
        assert silent.value.reason == "timeout" and not guard.acks.waiting
        fleet.clear(1, "refuse_commands")
        await link.goto(lat, lon, alt, 0.0)  # and the link goes on: answered again
        vehicle = fleet.vehicle(1)
        x_m, y_m, _ = vehicle.origin.to_local(lat, lon, 0.0)
        assert (vehicle.commander.target.x_m, vehicle.commander.target.y_m) == \
            (pytest.approx(x_m, abs=0.01), pytest.approx(y_m, abs=0.01))
