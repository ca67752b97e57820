"""The standing fault matrix: the real controller, real MAVSDK and the sitl_stub, faults injected
mid-flight. Every scenario audits its log (check_log: chains valid base -> master within the hop
limit, every goto inside the fence and finite), checks that the summary's counts are the sum of
the rounds' visits (no visit lost or counted twice), and that every UAV that can be commanded
ends on the ground (the stub's own truth). The controller SIGKILL + resume, SIGTERM, the
spoofer and flood, and the duplicate sysid live in test_cli_run, test_security and test_setup.
"""

from __future__ import annotations

import asyncio
import signal
import sys
from pathlib import Path
from typing import Any

import pytest

from swarmctl.control import events as ev
from swarmctl.control.clock import ScaledClock
from swarmctl.control.swarm import Swarm
from swarmctl.core.geo import LocalFrame
from swarmctl.mission import Mission

from ..harness import check_log, flight, make_mission
from .test_flight import _rounds_done, _run_with

pytestmark = [pytest.mark.slow, pytest.mark.timeout(240)]
REPO = Path(__file__).resolve().parents[3]


def audit(path: Path, mission: Mission) -> list[dict[str, Any]]:
    recs = check_log(path, mission)
    counts: dict[int, int] = {}
    for r in recs:
        if r["type"] == "round":
            for n in r["visits"]:
                counts[n] = counts.get(n, 0) + 1
    summary = recs[-1]
    assert {int(k): v for k, v in summary["counts"].items() if v} == counts, "a visit lost or counted twice"
    return recs


def on_ground(fleet: Any, sysids: list[int]) -> bool:
    return all(fleet.state(s).landed_state.name == "ON_GROUND" and not fleet.state(s).armed for s in sysids)


def went_missing(seen: list[ev.SwarmEvent]) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for e in seen:
        if isinstance(e, ev.UavStateChanged):
            out.setdefault(e.uav, []).append(e.new)
    return out


async def test_two_uavs_lost_at_once_come_back_later(tmp_path: Path) -> None:
    mission = make_mission(5, coverage={"beta": 1.0, "min_visits": 3})
    async with flight(mission, tmp_path) as (fleet, swarm):
        async def operator(seen: list[ev.SwarmEvent]) -> None:
            await _rounds_done(seen, 1)
            for s in (2, 3):  # 100 mission s = 10 wall s: MAVSDK's 3 s and our grace both pass
                fleet.inject(s, "link_loss", duration_s=100.0)

        summary, seen = await _run_with(swarm, operator)
        assert on_ground(fleet, [1, 2, 3, 4, 5])
    audit(tmp_path / "run.jsonl", mission)
    states = went_missing(seen)
    assert states["uav2"][:2] == ["missing", "active"] and states["uav3"][:2] == ["missing", "active"]
    assert summary.covered and set(summary.landed) == set(mission.uav_ids)


async def test_master_loss_overlapping_a_relay_crash(tmp_path: Path) -> None:
    mission = make_mission(5, coverage={"beta": 1.0, "min_visits": 3})
    lost: dict[str, str] = {}
    async with flight(mission, tmp_path) as (fleet, swarm):
        async def operator(seen: list[ev.SwarmEvent]) -> None:
            await _rounds_done(seen, 1)
            master = swarm.planner.master or ""
            relay = next(u for u in mission.uav_ids if u != master)
            lost.update(master=master, relay=relay)
            fleet.inject(int(master[3:]), "link_loss", duration_s=100.0)
            fleet.inject(int(relay[3:]), "crash")

        summary, seen = await _run_with(swarm, operator)
        others = [u.sysid for u in mission.uavs if u.id != lost["relay"]]
        assert on_ground(fleet, others)
    recs = audit(tmp_path / "run.jsonl", mission)
    states = went_missing(seen)
    assert states[lost["master"]][:2] == ["missing", "active"] and states[lost["relay"]][0] == "missing"
    rounds = [r for r in recs if r["type"] == "round"]
    both_out = [r for r in rounds if lost["master"] not in r["available"] and lost["relay"] not in r["available"]]
    assert both_out and all(r["master"] not in (lost["master"], lost["relay"]) for r in both_out)
    assert summary.covered and lost["relay"] in summary.lost


async def test_critical_battery_on_the_master_sends_it_home_and_the_swarm_goes_on(tmp_path: Path) -> None:
    mission = make_mission(4, coverage={"beta": 1.0, "min_visits": 3})
    low: dict[str, str] = {}
    async with flight(mission, tmp_path) as (fleet, swarm):
        async def operator(seen: list[ev.SwarmEvent]) -> None:
            await _rounds_done(seen, 1)
            low["uav"] = master = swarm.planner.master or ""
            fleet.inject(int(master[3:]), "battery", percent=6.0)  # below PX4's critical threshold

        summary, seen = await _run_with(swarm, operator)
        assert on_ground(fleet, [u.sysid for u in mission.uavs])
    recs = audit(tmp_path / "run.jsonl", mission)
    assert went_missing(seen)[low["uav"]][0] in ("left", "missing")
    after = [r for r in recs if r["type"] == "round" and low["uav"] not in r["available"]]
    assert after and all(r["master"] != low["uav"] for r in after)
    assert summary.covered


async def test_a_nack_storm_takes_uavs_out_for_a_while_then_they_rejoin(tmp_path: Path) -> None:
    mission = make_mission(4, coverage={"beta": 1.0, "min_visits": 4})
    async with flight(mission, tmp_path) as (fleet, swarm):
        async def operator(seen: list[ev.SwarmEvent]) -> None:
            await _rounds_done(seen, 1)
            for s in (2, 3):
                fleet.inject(s, "refuse_commands", duration_s=40.0, mode="nack")

        summary, seen = await _run_with(swarm, operator)
        assert on_ground(fleet, [u.sysid for u in mission.uavs])
    recs = audit(tmp_path / "run.jsonl", mission)
    reasons = [r["reason"] for r in recs if r["type"] == "event" and r["kind"] == "uav_state" and r["new"] == "missing"]
    assert reasons and all(r.startswith("goto failed: command_denied") for r in reasons), reasons
    states = went_missing(seen)
    assert any("active" in states.get(u, []) for u in ("uav2", "uav3")), states  # back after the cool-down
    assert summary.covered


async def test_a_full_disk_never_stops_the_flight(tmp_path: Path) -> None:
    mission = make_mission(3, coverage={"beta": 1.0, "min_visits": 2})
    async with flight(mission, tmp_path, log_path=Path("/dev/full")) as (fleet, swarm):
        summary, seen = await _run_with(swarm, None)
        assert on_ground(fleet, [u.sysid for u in mission.uavs])
    assert summary.covered and summary.records_lost == ("log",)
    assert set(summary.landed) == set(mission.uav_ids)
    # (the header is the first write: the loss comes before any subscriber, so no RecordsLost
    # event is seen here; the unit test sees one when a log fails mid-flight)


async def test_the_stub_process_killed_and_restarted(tmp_path: Path) -> None:
    from tests.conftest import free_udp_ports
    from tests.stub.ports import consecutive_free_ports

    base = consecutive_free_ports(free_udp_ports, 3)
    mission = make_mission(3, ports=[base, base + 1, base + 2], coverage={"beta": 1.0, "min_visits": 4})
    o = mission.origin
    lat, lon, alt = LocalFrame(o.lat_deg, o.lon_deg, o.alt_amsl_m).to_global(mission.base.x_m, mission.base.y_m, 0.0)
    cmd = [sys.executable, "-m", "sitl_stub", "--count", "3", "--base-port", str(base), "--home",
           f"{lat},{lon},{alt}", "--spacing-m", "1", "--speed-factor", "10"]

    async def start() -> asyncio.subprocess.Process:
        return await asyncio.create_subprocess_exec(*cmd, cwd=REPO, stdout=asyncio.subprocess.DEVNULL,
                                                    stderr=asyncio.subprocess.DEVNULL)

    procs = [await start()]
    try:
        swarm = Swarm(mission, clock=ScaledClock(10.0), log_path=tmp_path / "run.jsonl")
        async with swarm:
            async def operator(seen: list[ev.SwarmEvent]) -> None:
                await _rounds_done(seen, 1)
                procs[0].send_signal(signal.SIGKILL)  # every vehicle gone at once, no goodbye
                await procs[0].wait()
                await asyncio.sleep(1.0)
                procs.append(await start())  # back on the ground at home, fresh batteries

            summary, seen = await _run_with(swarm, operator)
    finally:
        for p in procs:
            if p.returncode is None:
                p.send_signal(signal.SIGINT)
                await asyncio.wait_for(p.wait(), 10)
    recs = audit(tmp_path / "run.jsonl", mission)
    states = went_missing(seen)
    assert all(states[u][:2] == ["missing", "active"] for u in mission.uav_ids), states
    repinned = [r for r in recs if r["type"] == "event" and r["kind"] == "link_repinned"]
    assert {r["uav"] for r in repinned} == set(mission.uav_ids)  # the new processes proved themselves
    assert summary.covered and set(summary.landed) == set(mission.uav_ids)
