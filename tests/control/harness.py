"""Fly the real controller (mavsdk over UDP loopback) against the real sitl_stub.

`flight(...)` gives a mission on fresh ports, a running Fleet for it and an entered Swarm;
`check_log(...)` audits a finished run from its JSONL log alone, independently of the code
that wrote it: every chain hop is an edge of the header's map, every chain starts at the base
and ends at the master's node, and every goto stayed inside the geofence and altitude limits.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import math
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

from swarmctl.control.clock import ScaledClock
from swarmctl.control.sitl import fleet_for_mission
from swarmctl.control.swarm import Swarm
from swarmctl.mission import Mission, parse_mission
from tests.conftest import free_udp_ports

SMALL = """
name: test-20x20
origin: {lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}
area: {width_m: 20, height_m: 20}
grid: {spacing_m: 5}
base: {x_m: 2.5, y_m: 2.5}
# links in 3D (the default) through the stub's radio medium: a 19 m radio on a 4 m mast keeps
# the map a 12 m radio has on the plane (5 m grid) for up to 5 UAVs on layers 6-14 m
comm: {range_m: 19, base_antenna_m: 4, max_cost: 10, obstacle_penalty: 2, penalty_radius_m: 3}
coverage: {beta: 1.0, min_visits: 1}
planner: {solver: dual-ascent, seed: 0}
uavs: []
flight: {altitude_m: 6, layer_spacing_m: 2, speed_m_s: 5, arrive_tolerance_m: 1.0, round_timeout_s: 30,
         connect_timeout_s: 20}
"""


def make_mission(n_uavs: int | None = 3, text: str = SMALL, ports: list[int] | None = None,
                 file: str = "<test>", **sections: Any) -> Mission:
    """A mission on fresh UDP ports (n_uavs None: as many UAVs as the text lists); `sections`
    replace top-level keys (as plain YAML data)."""
    import yaml

    data = yaml.safe_load(text)
    n = n_uavs if n_uavs is not None else len(data["uavs"])
    ports = ports or free_udp_ports(n)
    data["uavs"] = [{"id": f"uav{i + 1}", "sysid": i + 1, "url": f"udpin://127.0.0.1:{p}"} for i, p in enumerate(ports)]
    data.update(sections)
    return parse_mission(yaml.safe_dump(data), file)


def repo_mission(name: str, n_uavs: int | None = None) -> Mission:
    """A bundled mission, moved onto fresh ports."""
    path = Path(__file__).resolve().parents[2] / "missions" / name
    return make_mission(n_uavs, path.read_text(), file=str(path))


@contextlib.asynccontextmanager
async def flight(mission: Mission, tmp_path: Path, *, speed_factor: float = 10.0, fleet: Any = None,
                 radio: bool = True, **swarm_options: Any) -> AsyncIterator[tuple[Any, Swarm]]:
    own = fleet is None
    fleet = fleet or fleet_for_mission(mission, speed_factor=speed_factor, radio=radio)
    options = {"log_path": tmp_path / "run.jsonl", **swarm_options}
    async with contextlib.AsyncExitStack() as stack:
        if own:
            await stack.enter_async_context(fleet)
        swarm = Swarm(mission, clock=ScaledClock(speed_factor), **options)
        await asyncio.wait_for(stack.enter_async_context(swarm), 30)
        yield fleet, swarm


async def wait_landed(fleet: Any, sysid: int, timeout_s: float = 60.0) -> None:
    """Until the stub's vehicle is on the ground and disarmed (its truth, not its telemetry)."""
    async def poll() -> None:
        while not (fleet.state(sysid).landed_state.name == "ON_GROUND" and not fleet.state(sysid).armed):
            await asyncio.sleep(0.1)

    await asyncio.wait_for(poll(), timeout_s)


def read(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def check_log(path: Path, mission: Mission) -> list[dict[str, Any]]:
    """Audit a flight log; returns its records. Every check here is against the log's own
    header or against the mission's raw numbers, not against the controller's helpers."""
    recs = read(path)
    assert recs[0]["type"] == "header"
    header = recs[0]
    edges = {(u, v) for u, v, _ in header["edges"]}
    nodes = {i: (x, y) for i, x, y in header["nodes"]}
    base = header["base"]
    x0, y0, x1, y1 = mission.area.bounds_m
    margin = mission.flight.geofence_margin_m
    assert recs[-1]["type"] == "summary", "the summary must be the log's last line"
    rounds = [r for r in recs if r["type"] == "round"]
    for r in rounds:
        chain = r["chain"]
        if not chain:
            continue
        assert chain[0] == base, r
        assert chain[-1] == r["master_node"], r
        assert len(chain) - 1 <= len(r["available"]), r
        for a, b in itertools.pairwise(chain):
            assert (a, b) in edges, f"round {r['round']}: hop {a}->{b} is not an edge"
        assert set(r["visits"]) <= set(r["assignment"].values()), r
        assert base not in r["visits"]
    commands = [r for r in recs if r["type"] == "command"]
    for c in commands:
        for key in ("x_m", "y_m", "alt_m", "lat_deg", "lon_deg", "alt_amsl_m"):
            assert math.isfinite(c[key]), c
        assert x0 - margin <= c["x_m"] <= x1 + margin and y0 - margin <= c["y_m"] <= y1 + margin, c
        assert 0 < c["alt_m"] <= mission.flight.max_altitude_m, c
        # a node's goto goes to that node; a waypoint's (node null) goes round a tall box
        assert c["node"] is None or (c["node"] in nodes and nodes[c["node"]] == (c["x_m"], c["y_m"])), c
        # the lat/lon sent really is that point: independent flat-earth check, good to 1 cm at 100 m
        o = header["origin"]  # the frame the flight used (for `origin: auto`, from the homes)
        if not mission.origin.auto:
            assert o == mission.origin.model_dump(exclude={"auto"}), (o, mission.origin)
        north = math.radians(c["lat_deg"] - o["lat_deg"]) * 6371008.8
        east = math.radians(c["lon_deg"] - o["lon_deg"]) * 6371008.8 * math.cos(math.radians(o["lat_deg"]))
        assert abs(east - c["x_m"]) < 0.5 and abs(north - c["y_m"]) < 0.5, c
    return recs
