"""End-to-end flights: the real controller, real mavsdk, the real sitl_stub, UDP loopback.

Speed factor 10 (physics and mission clock; MAVSDK's own timeouts stay wall-clock). Every test
audits its log with `check_log`: each planned chain is valid on the header's map and every
goto stayed inside the geofence.
"""

from __future__ import annotations

import asyncio
import math

import pytest

from swarmctl.control import events as ev
from swarmctl.control.swarm import Swarm

from ..harness import check_log, flight, make_mission, repo_mission, wait_landed

pytestmark = [pytest.mark.slow, pytest.mark.timeout(240)]


async def _collect(swarm: Swarm, out: list[ev.SwarmEvent]) -> None:
    async for e in swarm.events():
        out.append(e)


async def _run_with(swarm: Swarm, script) -> tuple:  # type: ignore[no-untyped-def]
    """Run the swarm while `script(events)` acts as the operator; returns (summary, events)."""
    seen: list[ev.SwarmEvent] = []
    async with asyncio.TaskGroup() as tg:
        collector = tg.create_task(_collect(swarm, seen))
        operator = tg.create_task(script(seen)) if script is not None else None
        summary = await asyncio.wait_for(swarm.run(), 200)
        if operator is not None and not operator.done():
            operator.cancel()
        collector.cancel()
    return summary, seen


async def _rounds_done(seen: list[ev.SwarmEvent], n: int, timeout_s: float = 60.0) -> None:
    async def wait() -> None:
        while sum(isinstance(e, ev.RoundCompleted) for e in seen) < n:
            await asyncio.sleep(0.05)

    await asyncio.wait_for(wait(), timeout_s)


def _states(recs: list[dict], uav: str) -> list[str]:
    return [r["new"] for r in recs if r["type"] == "event" and r["kind"] == "uav_state" and r["uav"] == uav]


async def test_demo_mission_reaches_coverage_finds_target_and_lands_everyone(tmp_path):
    mission = repo_mission("demo.yaml")
    async with flight(mission, tmp_path) as (fleet, swarm):
        summary, seen = await _run_with(swarm, None)
        truths = {s.sysid: s for s in fleet.states()}
    assert summary.reason == "covered" and summary.covered
    assert set(summary.landed) == set(mission.uav_ids) and not summary.not_landed and not summary.lost
    assert all(not t.armed and t.relative_alt_m < 0.5 for t in truths.values())
    recs = check_log(tmp_path / "run.jsonl", mission)
    rounds = [r for r in recs if r["type"] == "round"]
    assert rounds and all(r["t_s"] is not None for r in rounds)
    # arrival is judged from telemetry: the logged arrival positions are within tolerance
    header = recs[0]
    xy = {i: (x, y) for i, x, y in header["nodes"]}
    tol = mission.flight.arrive_tolerance_m
    for r in rounds:
        for uav, pos in r["positions"].items():
            node = r["assignment"][uav]
            assert math.hypot(pos[0] - xy[node][0], pos[1] - xy[node][1]) <= tol + 0.05, (r["round"], uav, pos)
    # each UAV flew its own altitude layer
    layers = {u.id: mission.flight.altitude_m + i * mission.flight.layer_spacing_m for i, u in enumerate(mission.uavs)}
    for r in rounds:
        for uav, pos in r["positions"].items():
            assert abs(pos[2] - layers[uav]) <= tol + 0.5
    # samples at >= 2 Hz of mission time per UAV while the rounds ran
    t0, t1 = rounds[0]["t_s"], rounds[-1]["arrived_t_s"] or rounds[-1]["t_s"]
    for uav in mission.uav_ids:
        ts = [s["t_s"] for s in recs if s["type"] == "sample" and s["uav"] == uav and t0 <= s["t_s"] <= t1]
        assert len(ts) >= 2 * (t1 - t0) * 0.9, (uav, len(ts), t1 - t0)
    # the target: found, its finder became master and held its node while the task lasted
    target_node = header["nodes"][[n for n, x, y in header["nodes"]].index(
        min(xy, key=lambda n: math.hypot(xy[n][0] - 27.5, xy[n][1] - 27.5)))][0]
    found = [e for e in seen if isinstance(e, ev.TargetFound)]
    assert len(found) == 1 and found[0].node == target_node
    finder = found[0].uav
    busy_rounds = [r for r in rounds if any(e.get("kind") == "busy" and e.get("uav") == finder for e in r["events"])]
    assert busy_rounds
    # busy from the round after it found the target until the task's time is up (how many rounds
    # that is depends on how long the rounds take): master at the target all that while
    freed = [r["round"] for r in rounds if any(e.get("kind") == "free" and e.get("uav") == finder for e in r["events"])]
    held = [r for r in rounds if busy_rounds[0]["round"] <= r["round"] < min(freed, default=len(rounds) + 1)]
    assert held and all(r["master"] == finder and r["master_node"] == target_node for r in held)
    assert any(isinstance(e, ev.CoverageReached) for e in seen)
    summary_rec = recs[-1]
    assert summary_rec["type"] == "summary" and summary_rec["covered"] is True
    # the summary's counts are exactly the rounds' visits added up
    total = {}
    for r in rounds:
        for n in r["visits"]:
            total[n] = total.get(n, 0) + 1
    assert {int(k): v for k, v in summary_rec["counts"].items() if v} == total


async def test_busy_master_holds_while_the_swarm_covers_around_it(tmp_path):
    mission = make_mission(4, coverage={"beta": 1.0, "min_visits": 2})
    async with flight(mission, tmp_path) as (fleet, swarm):
        async def operator(seen):
            await _rounds_done(seen, 2)
            master = swarm.planner.master
            swarm.mark_busy(master)
            await _rounds_done(seen, 6)
            swarm.mark_free(master)

        summary, seen = await _run_with(swarm, operator)
    assert summary.covered
    recs = check_log(tmp_path / "run.jsonl", mission)
    rounds = [r for r in recs if r["type"] == "round"]
    busy_at = next(i for i, r in enumerate(rounds) if any(e.get("kind") == "busy" for e in r["events"]))
    busy_uav = next(e["uav"] for e in rounds[busy_at]["events"] if e.get("kind") == "busy")
    free_at = next(i for i, r in enumerate(rounds) if any(e.get("kind") == "free" for e in r["events"]))
    held = rounds[busy_at:free_at]
    assert len(held) >= 3
    assert {r["master"] for r in held} == {busy_uav}
    assert len({r["master_node"] for r in held}) == 1  # it held its node
    # the others kept covering: new nodes were visited while it was busy
    visited_while_busy = set().union(*(set(r["visits"]) for r in held)) - {held[0]["master_node"]}
    assert len(visited_while_busy) >= 3


async def test_lost_master_is_replaced_by_the_nearest_uav_and_coverage_goes_on(tmp_path):
    mission = make_mission(4, coverage={"beta": 1.0, "min_visits": 2})
    async with flight(mission, tmp_path) as (fleet, swarm):
        lost: dict[str, str] = {}

        async def operator(seen):
            await _rounds_done(seen, 2)
            lost["uav"] = master = swarm.planner.master
            fleet.inject(mission.uav(master).sysid, "crash")

        summary, seen = await _run_with(swarm, operator)
    assert summary.covered
    master = lost["uav"]
    assert master in summary.lost
    recs = check_log(tmp_path / "run.jsonl", mission)
    assert "missing" in _states(recs, master)
    changes = [e for e in seen if isinstance(e, ev.MasterChanged) and e.old == master]
    assert changes and changes[0].new != master
    rounds = [r for r in recs if r["type"] == "round"]
    gone = next(i for i, r in enumerate(rounds) if master not in r["available"])
    assert all(r["master"] != master and master not in r["assignment"] for r in rounds[gone:])
    assert all(len(r["available"]) == 3 for r in rounds[gone:])


async def test_lost_relay_shrinks_the_pool_then_rejoins_when_its_link_returns(tmp_path):
    mission = make_mission(4, coverage={"beta": 1.0, "min_visits": 6})
    async with flight(mission, tmp_path) as (fleet, swarm):
        chosen: dict[str, str] = {}

        async def operator(seen):
            await _rounds_done(seen, 2)
            relay = next(u for u in mission.uav_ids if u != swarm.planner.master)
            chosen["uav"] = relay
            # below the rejoin-after-charging level, above the leave level: in the air it may rejoin
            fleet.inject(mission.uav(relay).sysid, "battery", percent=60.0)
            # 10 s of wall silence at speed 10: MAVSDK notices after 3 s, we 2 s later
            fleet.inject(mission.uav(relay).sysid, "link_loss", duration_s=100.0)

        summary, seen = await _run_with(swarm, operator)
    relay = chosen["uav"]
    assert summary.covered
    recs = check_log(tmp_path / "run.jsonl", mission)
    states = _states(recs, relay)
    assert "missing" in states and states[-1] == "active", states
    rounds = [r for r in recs if r["type"] == "round"]
    pools = [len(r["available"]) for r in rounds]
    out = next(i for i, r in enumerate(rounds) if relay not in r["available"])
    back = next(i for i in range(out, len(rounds)) if relay in rounds[i]["available"])
    assert pools[out] == 3 and pools[back] == 4
    assert any(relay in r["assignment"] for r in rounds[back:])  # it flies again
    assert relay in summary.landed


async def test_low_battery_leaves_after_the_chain_is_rebuilt_then_rejoins_charged(tmp_path):
    mission = make_mission(4, coverage={"beta": 1.0, "min_visits": 8})
    async with flight(mission, tmp_path) as (fleet, swarm):
        chosen: dict[str, str] = {}

        async def operator(seen):
            await _rounds_done(seen, 2)
            uav = next(u for u in mission.uav_ids if u != swarm.planner.master)
            chosen["uav"] = uav
            sysid = mission.uav(uav).sysid
            fleet.inject(sysid, "battery", percent=20.0)  # below battery_leave_percent (25)
            await wait_landed(fleet, sysid)  # at home: now "recharge" it
            fleet.inject(sysid, "battery", percent=100.0)

        summary, seen = await _run_with(swarm, operator)
    uav = chosen["uav"]
    recs = check_log(tmp_path / "run.jsonl", mission)
    states = _states(recs, uav)
    assert states[:2] == ["left", "active"], states
    rounds = [r for r in recs if r["type"] == "round"]
    left = next(i for i, r in enumerate(rounds) if uav not in r["available"])
    # the round that drops it is planned first; only then is it sent home
    returning = next(r for r in recs if r["type"] == "event" and r["kind"] == "returning" and r["uav"] == uav)
    assert returning["t_s"] >= rounds[left]["t_s"]
    assert uav not in rounds[left]["assignment"]
    rejoin = [r for r in recs if r["type"] == "event" and r["kind"] == "uav_state" and r["uav"] == uav
              and r["new"] == "active"]
    assert rejoin and "took off" in rejoin[0]["reason"]
    assert any(uav in r["available"] for r in rounds[left + 1:])
    assert summary.covered


async def test_abort_returns_and_lands_everyone(tmp_path):
    mission = make_mission(3, coverage={"beta": 1.0, "min_visits": 50})
    async with flight(mission, tmp_path) as (fleet, swarm):
        async def operator(seen):
            await _rounds_done(seen, 2)
            swarm.abort()

        summary, seen = await _run_with(swarm, operator)
        truths = fleet.states()
    assert summary.reason == "aborted" and not summary.covered
    assert set(summary.landed) == set(mission.uav_ids)
    assert all(not t.armed and t.relative_alt_m < 0.5 for t in truths)
    recs = check_log(tmp_path / "run.jsonl", mission)
    assert recs[-1]["type"] == "summary" and recs[-1]["reason"] == "aborted"
    assert any(isinstance(e, ev.MissionEnded) and e.reason == "aborted" for e in seen)


async def test_pause_holds_rounds_and_resume_continues(tmp_path):
    mission = make_mission(3, coverage={"beta": 1.0, "min_visits": 2})
    async with flight(mission, tmp_path) as (fleet, swarm):
        marks: dict[str, int] = {}

        async def operator(seen):
            await _rounds_done(seen, 1)
            swarm.pause()
            marks["at_pause"] = sum(isinstance(e, ev.RoundPlanned) for e in seen)
            t_pause = fleet.mission_time_s()
            while fleet.mission_time_s() < t_pause + 20.0:  # several rounds' worth, on mission time
                await asyncio.sleep(0.05)
            marks["after"] = sum(isinstance(e, ev.RoundPlanned) for e in seen)
            swarm.resume()

        summary, seen = await _run_with(swarm, operator)
    assert marks["after"] - marks["at_pause"] <= 1  # at most the round already under way
    assert summary.covered
    kinds = [r["kind"] for r in check_log(tmp_path / "run.jsonl", mission) if r["type"] == "event"]
    assert "paused" in kinds and "resumed" in kinds


async def test_operator_target_sends_the_master_there(tmp_path):
    mission = make_mission(3, coverage={"beta": 1.0, "min_visits": 2})
    async with flight(mission, tmp_path) as (fleet, swarm):
        chosen: dict[str, int] = {}

        async def operator(seen):
            await _rounds_done(seen, 1)
            chosen["node"] = swarm.set_target(12.5, 12.5)

        summary, seen = await _run_with(swarm, operator)
    rounds = [r for r in check_log(tmp_path / "run.jsonl", mission) if r["type"] == "round"]
    hit = [r for r in rounds if any(e.get("kind") == "operator_target" for e in r["events"])]
    assert hit and hit[0]["master_node"] == chosen["node"]
    assert summary.covered


async def test_a_low_battery_uav_still_goes_home_when_nobody_is_left_to_fly(tmp_path):
    mission = make_mission(2, coverage={"beta": 1.0, "min_visits": 50})
    async with flight(mission, tmp_path) as (fleet, swarm):
        async def operator(seen):
            await _rounds_done(seen, 1)
            fleet.inject(1, "crash")
            while not any(isinstance(e, ev.UavStateChanged) and e.uav == "uav1" and e.new == "missing"
                          for e in seen):  # the crash is noticed (3 s + grace)
                await asyncio.sleep(0.05)
            fleet.inject(2, "battery", percent=20.0)

        summary, seen = await _run_with(swarm, operator)
    assert summary.reason == "no_uav" and "uav1" in summary.lost
    recs = check_log(tmp_path / "run.jsonl", mission)
    assert any(r["type"] == "event" and r["kind"] == "returning" and r["uav"] == "uav2" for r in recs)
    assert "uav2" in summary.landed
