"""Each way a UAV goes missing, injected in the stub and seen by the controller over MAVLink:
no progress (frozen), refused gotos (no ACK), stale telemetry (GPS loss), and a short link
flap that must NOT take the UAV out. Plus the operator's release / add."""

from __future__ import annotations

import pytest

from swarmctl.control import events as ev

from ..harness import check_log, flight, make_mission, wait_landed
from .test_flight import _rounds_done, _run_with, _states

pytestmark = [pytest.mark.slow, pytest.mark.timeout(240)]


def _reasons(recs: list[dict], uav: str) -> list[str]:
    return [r["reason"] for r in recs if r["type"] == "event" and r["kind"] == "uav_state"
            and r["uav"] == uav and r["new"] == "missing"]


async def test_frozen_refusing_and_blind_uavs_go_missing_for_the_right_reason(tmp_path):
    mission = make_mission(5, coverage={"beta": 1.0, "min_visits": 4})
    async with flight(mission, tmp_path) as (fleet, swarm):
        async def operator(seen):
            await _rounds_done(seen, 1)
            fleet.inject(3, "freeze", duration_s=60.0)
            # longer than the controller's goto attempts (3 x MAVSDK's 2 s) at speed 10
            fleet.inject(4, "refuse_commands", duration_s=150.0, mode="no_ack")
            fleet.inject(5, "gps_loss", duration_s=60.0)

        summary, seen = await _run_with(swarm, operator)
    recs = check_log(tmp_path / "run.jsonl", mission)
    assert "no progress" in _reasons(recs, "uav3")
    assert any(r.startswith("goto failed: timeout") for r in _reasons(recs, "uav4")), _reasons(recs, "uav4")
    # without GPS the vehicle stops reporting a position and PX4 denies repositions: whichever
    # the controller notices first takes it out
    blind = _reasons(recs, "uav5")
    assert blind and all(r in ("telemetry_stale", "no_position", "goto failed: command_denied") for r in blind), blind
    assert "uav1" not in {e.uav for e in seen if isinstance(e, ev.UavStateChanged) and e.new == "missing"}
    assert summary.covered


async def test_short_link_flap_is_tolerated(tmp_path):
    mission = make_mission(3, coverage={"beta": 1.0, "min_visits": 3})
    async with flight(mission, tmp_path) as (fleet, swarm):
        async def operator(seen):
            await _rounds_done(seen, 1)
            # 2 s wall of silence, under MAVSDK's own 3 s: no verdict may come of it however
            # loaded the machine is (the grace on top of MAVSDK's is unit-tested with a fake link)
            fleet.inject(2, "link_loss", duration_s=20.0)

        summary, seen = await _run_with(swarm, operator)
    recs = check_log(tmp_path / "run.jsonl", mission)
    assert _states(recs, "uav2") == []
    assert summary.covered


async def test_released_uav_returns_and_stays_out_until_added(tmp_path):
    mission = make_mission(4, coverage={"beta": 1.0, "min_visits": 6})
    async with flight(mission, tmp_path) as (fleet, swarm):
        async def operator(seen):
            await _rounds_done(seen, 1)
            swarm.release("uav2")
            await wait_landed(fleet, 2)
            n = sum(isinstance(e, ev.RoundCompleted) for e in seen)
            await _rounds_done(seen, n + 2)
            assert swarm.planner.states["uav2"].value == "left"  # it did not rejoin by itself
            swarm.add("uav2")

        summary, seen = await _run_with(swarm, operator)
    recs = check_log(tmp_path / "run.jsonl", mission)
    assert _states(recs, "uav2")[:2] == ["left", "active"]
    rounds = [r for r in recs if r["type"] == "round"]
    out = next(i for i, r in enumerate(rounds) if "uav2" not in r["available"])
    assert any("uav2" in r["available"] for r in rounds[out:])
    assert summary.covered
