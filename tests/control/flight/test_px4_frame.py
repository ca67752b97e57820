"""Flying real PX4 conventions against the stub: homes at PX4 SITL's 488 m under a mission whose
origin says otherwise, vehicles that stand somewhere else entirely, `origin: auto`, and the
vehicles' own failsafe when the controller dies mid-flight."""

from __future__ import annotations

import asyncio
import math
from pathlib import Path

import pytest

from sitl_stub import Fleet, grid_specs
from swarmctl.control.clock import ScaledClock
from swarmctl.control.link import SetupError
from swarmctl.control.sitl import fleet_for_mission
from swarmctl.control.swarm import Swarm
from swarmctl.core.geo import LocalFrame
from swarmctl.mission import PX4_SITL_HOME

from ..harness import check_log, flight, make_mission, read
from .test_cli_run import _swarmctl, _write
from .test_flight import _run_with

pytestmark = [pytest.mark.slow, pytest.mark.timeout(240)]


async def test_layers_are_flown_above_the_vehicles_own_home_whatever_the_origin_says(tmp_path: Path) -> None:
    mission = make_mission(3, coverage={"beta": 1.0, "min_visits": 1})
    mission = mission.model_copy(update={"origin": mission.origin.model_copy(update={"alt_amsl_m": 0.0})})
    fleet = fleet_for_mission(mission, speed_factor=10.0, home_alt_amsl_m=488.0)
    async with fleet, flight(mission, tmp_path, fleet=fleet) as (_, swarm):
        summary, _ = await _run_with(swarm, None)
    assert summary.covered and set(summary.landed) == set(mission.uav_ids)
    recs = check_log(tmp_path / "run.jsonl", mission)
    layers = {u.id: mission.flight.altitude_m + i * mission.flight.layer_spacing_m for i, u in enumerate(mission.uavs)}
    commands = [r for r in recs if r["type"] == "command"]
    assert commands and all(abs(c["alt_amsl_m"] - 488.0 - layers[c["uav"]]) <= 0.1 for c in commands)
    rounds = [r for r in recs if r["type"] == "round"]
    assert all(abs(p[2] - layers[u]) <= 1.5 for r in rounds for u, p in r["positions"].items())


async def test_vehicles_standing_somewhere_else_are_refused_with_distance_and_bearing(tmp_path: Path) -> None:
    mission = make_mission(2)  # origin near Genoa; the vehicles stand at PX4 SITL's home near Zurich
    ports = [int(u.url.rsplit(":", 1)[1]) for u in mission.uavs]
    home = (PX4_SITL_HOME.lat_deg, PX4_SITL_HOME.lon_deg, PX4_SITL_HOME.alt_amsl_m)
    async with Fleet([*grid_specs(1, base_port=ports[0], sysid_start=1, home=home),
                      *grid_specs(1, base_port=ports[1], sysid_start=2, home=home)], speed_factor=10.0) as fleet:
        swarm = Swarm(mission, clock=ScaledClock(10.0), log_path=tmp_path / "run.jsonl")
        with pytest.raises(SetupError) as err:
            async with swarm:
                pass
        assert all(not s.armed for s in fleet.states())
    lines = err.value.problems
    assert len(lines) == 2 and all(" km from the base station, bearing " in line for line in lines), lines


async def test_origin_auto_flies_a_bundled_mission_where_px4_sitl_stands(tmp_path: Path) -> None:
    mission = make_mission(3, origin="auto", coverage={"beta": 1.0, "min_visits": 1})
    assert mission.origin.auto
    async with flight(mission, tmp_path) as (fleet, swarm):
        summary, _ = await _run_with(swarm, None)
        homes = [(s.home_lat_deg, s.home_lon_deg) for s in fleet.states()]
    assert summary.covered
    recs = check_log(tmp_path / "run.jsonl", mission)
    o = recs[0]["origin"]
    frame = LocalFrame(o["lat_deg"], o["lon_deg"], o["alt_amsl_m"])
    spots = [frame.to_local(lat, lon, o["alt_amsl_m"])[:2] for lat, lon in homes]
    cx, cy = sum(x for x, _ in spots) / 3, sum(y for _, y in spots) / 3
    assert math.hypot(cx - mission.base.x_m, cy - mission.base.y_m) < 0.5  # the base at the homes' centroid


async def test_with_the_controller_killed_mid_flight_every_vehicle_comes_home_by_itself(tmp_path: Path) -> None:
    mission = make_mission(3, coverage={"beta": 1.0, "min_visits": 50},
                           safety={"link_loss_action": "rtl", "link_loss_timeout_s": 5.0})
    path = _write(mission, tmp_path / "m.yaml")
    log = tmp_path / "run.jsonl"
    async with fleet_for_mission(mission, speed_factor=10.0) as fleet:
        proc = await _swarmctl("run", str(path), "--speed-factor", "10", "--log", str(log), "--quiet")

        def rounds() -> int:
            try:
                return sum(r["type"] == "round" for r in read(log))
            except (OSError, ValueError):
                return 0

        async def until(predicate, timeout_s: float) -> None:  # type: ignore[no-untyped-def]
            async def poll() -> None:
                while not predicate():
                    await asyncio.sleep(0.1)
            await asyncio.wait_for(poll(), timeout_s)

        await until(lambda: rounds() >= 2, 90)
        assert all(s.armed and s.relative_alt_m > 3.0 for s in fleet.states())
        proc.kill()  # SIGKILL: no landing, no goodbye; only the vehicles' own failsafe is left
        await proc.wait()
        await until(lambda: all(not s.armed for s in fleet.states()), 120)
        for s in fleet.states():  # down at home: returned, not just landed where it was
            frame = LocalFrame(s.home_lat_deg, s.home_lon_deg, s.home_alt_amsl_m)
            x, y, _ = frame.to_local(s.lat_deg, s.lon_deg, s.alt_amsl_m)
            assert math.hypot(x, y) < 2.0 and s.relative_alt_m < 0.5, s
