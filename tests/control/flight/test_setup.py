"""The vehicles must be the mission's: wrong sysids, duplicates, silent UAVs and stolen ports
give one clear line each, naming the UAV and its port. Real mavsdk, real stub, loopback."""

from __future__ import annotations

import asyncio
import socket

import pytest

from swarmctl.control.clock import Clock, ScaledClock
from swarmctl.control.link import SetupError
from swarmctl.control.mavlink.mavsdk_link import MavsdkHub, mavsdk_groups
from swarmctl.control.sitl import fleet_for_mission
from swarmctl.control.swarm import Swarm
from swarmctl.mission import Mission

from ..harness import flight, make_mission

pytestmark = pytest.mark.timeout(120)


def _with_uavs(mission: Mission, **changes: dict) -> Mission:
    """A copy whose UAVs have some fields changed: {uav_id: {field: value}}."""
    uavs = tuple(u.model_copy(update=changes.get(u.id, {})) for u in mission.uavs)
    return mission.model_copy(update={"uavs": uavs})


def _short(mission: Mission, connect_timeout_s: float = 3.0, **flight: object) -> Mission:
    return mission.model_copy(update={"flight": mission.flight.model_copy(
        update={"connect_timeout_s": connect_timeout_s, **flight})})


async def _enter(mission: Mission) -> Swarm:
    swarm = Swarm(mission, clock=ScaledClock(10.0))
    await asyncio.wait_for(swarm.__aenter__(), 30)
    return swarm


async def test_wrong_sysid_names_the_uav_its_port_and_both_sysids():
    mission = _short(make_mission(3))
    vehicles = _with_uavs(mission, uav3={"sysid": 7})  # the vehicle on uav3's port is sysid 7
    async with fleet_for_mission(vehicles, speed_factor=10):
        with pytest.raises(SetupError) as err:
            await _enter(mission)
    text = str(err.value)
    port = mission.uav("uav3").url.rsplit(":", 1)[1]
    assert "uav3" in text and port in text and "sysid 7" in text and "expects sysid 3" in text
    assert "uav1" not in text and "uav2" not in text


async def test_uav_that_never_appears_fails_the_quorum_with_its_name_and_port():
    mission = _short(make_mission(3))
    two = mission.model_copy(update={"uavs": mission.uavs[:2]})
    async with fleet_for_mission(two, speed_factor=10):
        with pytest.raises(SetupError) as err:
            await _enter(mission)
    text = str(err.value)
    assert "only 2 of 3" in text
    assert f"uav3 ({mission.uav('uav3').url}, sysid 3)" in text


async def test_same_sysid_on_two_ports_is_refused_before_mavsdk_merges_them():
    mission = _short(make_mission(3))
    main = mission.model_copy(update={"uavs": mission.uavs[:2]})
    impostor = _with_uavs(mission.model_copy(update={"uavs": mission.uavs[2:]}), uav3={"sysid": 2})
    async with fleet_for_mission(main, speed_factor=10), fleet_for_mission(impostor, speed_factor=10):
        with pytest.raises(SetupError) as err:
            await _enter(mission)
    text = str(err.value)
    assert "sysid 2 answers on two ports" in text and "uav2" in text and "uav3" in text


async def test_port_already_held_by_another_program_is_reported_not_shared():
    mission = _short(make_mission(2))
    port = int(mission.uav("uav2").url.rsplit(":", 1)[1])
    thief = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    thief.bind(("127.0.0.1", port))
    try:
        async with fleet_for_mission(mission, speed_factor=10):
            with pytest.raises(SetupError) as err:
                await _enter(mission)
    finally:
        thief.close()
    assert f"cannot listen on port {port}" in str(err.value) and "uav2" in str(err.value)


def _two_per_mavsdk(mission: Mission, clock: Clock) -> MavsdkHub:
    return MavsdkHub(mission, clock, systems_per_mavsdk=2)


def test_mavsdk_instances_take_consecutive_blocks_of_at_most_their_size():
    for n in range(1, 260):
        for per in (1, 2, 3, 100):
            groups = mavsdk_groups(n, per, mirrored=False)
            assert [i for g in groups for i in g] == list(range(n))  # everyone once, in order
            assert max(map(len, groups)) <= per and len(groups) == -(-n // per)
            assert max(map(len, groups)) - min(map(len, groups)) <= 1
        assert mavsdk_groups(n, 2, mirrored=True) == [range(n)]  # a mirror forwards within one


@pytest.mark.slow
async def test_with_a_quorum_a_late_uav_joins_when_it_appears(tmp_path):
    mission = _short(make_mission(3, coverage={"beta": 1.0, "min_visits": 6}), quorum=2)
    early = mission.model_copy(update={"uavs": mission.uavs[:2]})
    late = mission.model_copy(update={"uavs": mission.uavs[2:]})
    # two stub fleets are two radio media: neither relays the other's datagrams, so the late
    # UAV would be alone in its own; this test is about the quorum, so both fly without one.
    # Two UAVs a Mavsdk instance: uav1 on one, uav2 and the late uav3 on the other (MavsdkHub
    # splits fleets of over 100 so; here the split is flown, connect, late join and all)
    async with fleet_for_mission(early, speed_factor=10, radio=False) as fleet:
        async with flight(mission, tmp_path, fleet=fleet, hub_factory=_two_per_mavsdk,
                          plan_in_thread=True) as (_, swarm):
            assert swarm.missing_at_start == ["uav3"]
            assert isinstance(swarm._hub, MavsdkHub) and swarm._hub.instances == 2

            async def bring_late() -> None:
                await asyncio.sleep(1.0)
                async with fleet_for_mission(late, speed_factor=10, radio=False):
                    while swarm.planner.states["uav3"].value != "active":
                        await asyncio.sleep(0.1)
                    await asyncio.sleep(60)  # keep it alive until the run ends

            async with asyncio.TaskGroup() as tg:
                helper = tg.create_task(bring_late())
                summary = await asyncio.wait_for(swarm.run(), 200)
                helper.cancel()
    assert summary.covered
    assert "uav3" in summary.landed


async def test_a_vehicle_with_mavsdks_default_ground_sysid_flies_like_the_others(tmp_path):
    # 245 is MAVSDK's own sysid as a ground station unless told otherwise: a vehicle with it
    # connected, then never answered a parameter write (the 245th UAV of a 250-UAV fleet)
    mission = _with_uavs(make_mission(2), uav2={"sysid": 245})
    async with flight(mission, tmp_path, max_rounds=1) as (fleet, swarm):
        summary = await asyncio.wait_for(swarm.run(), 90)
        nav_dll = {s: fleet.vehicle(s).params["NAV_DLL_ACT"] for s in (1, 245)}
    assert set(summary.landed) == {"uav1", "uav2"} and not summary.lost
    assert nav_dll[245] == nav_dll[1]


@pytest.mark.slow
async def test_a_uav_switched_on_without_a_gps_fix_is_left_out_under_a_quorum_then_joins(tmp_path):
    # the stub's vehicle has no home until its first fix, as a PX4 (and sends no HOME_POSITION)
    from swarmctl.control import events as ev

    from ..harness import read

    mission = _short(make_mission(2, coverage={"beta": 1.0, "min_visits": 6},
                                  sitl={"faults": [{"uav": "uav2", "at_s": 0, "kind": "gps_loss", "duration_s": 100}]}),
                     connect_timeout_s=5.0, quorum=1)
    async with flight(mission, tmp_path, plan_in_thread=True) as (_, swarm):
        assert swarm.planner.states["uav2"].value == "missing"
        seen: list[ev.SwarmEvent] = []

        async def collect() -> None:
            async for e in swarm.events():
                seen.append(e)

        async with asyncio.TaskGroup() as tg:
            collector = tg.create_task(collect())
            summary = await asyncio.wait_for(swarm.run(), 200)
            collector.cancel()
    recs = read(tmp_path / "run.jsonl")
    why = [r["reason"] for r in recs if r["type"] == "event" and r["kind"] == "uav_state" and r["uav"] == "uav2"]
    assert why[0] == "no home position (HOME_POSITION) within 5 s (connected, no position yet: no GPS fix)", why
    states = [r["new"] for r in recs if r["type"] == "event" and r["kind"] == "uav_state" and r["uav"] == "uav2"]
    assert "active" in states  # its fix came at 100 s (10 s of wall time): home, take-off, rejoin
    homes = next(r for r in recs if r["type"] == "event" and r["kind"] == "homes")["homes"]
    assert homes["uav2"] == [None, None, None] and None not in homes["uav1"]
    assert summary.covered and set(summary.landed) == {"uav1", "uav2"}
