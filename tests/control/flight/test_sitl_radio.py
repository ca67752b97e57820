"""`swarmctl sitl` starts the stub with the mission's radios: a vehicle flown beyond comm.range_m
of the base falls silent for MAVSDK; with --no-radio it is heard wherever it flies."""

from __future__ import annotations

import asyncio
import math
import os
import sys
import time
from pathlib import Path

import pytest
import yaml

from sitl_stub.radio import Box as RadioBox
from swarmctl.control.sitl import radio_for_mission
from swarmctl.core.geo import LocalFrame
from tests.stub.mavsdk_helpers import bounded, first, ground_station, wait_until
from tests.stub.test_mavsdk_link import ConnectionLog
from tests.stub.test_mavsdk_radio import take_off

from ..harness import make_mission

pytestmark = [pytest.mark.slow, pytest.mark.timeout(120)]
REPO = Path(__file__).resolve().parents[3]


def test_the_stubs_radio_is_the_missions() -> None:
    m = make_mission(1, comm={"range_m": 30, "base_antenna_m": 4},
                     obstacles={"boxes": [{"x_m": 5, "y_m": 6, "width_m": 2, "height_m": 3, "top_m": 8}]})
    r = radio_for_mission(m)
    assert (r.range_m, r.base_antenna_m) == (30.0, 4.0)
    assert r.frame_origin == (m.origin.lat_deg, m.origin.lon_deg)
    lat, lon, _ = LocalFrame(m.origin.lat_deg, m.origin.lon_deg, m.origin.alt_amsl_m).to_global(2.5, 2.5, 0.0)
    assert r.base_lat_lon is not None and math.dist(r.base_lat_lon, (lat, lon)) < 1e-9
    assert r.boxes == (RadioBox(5.0, 6.0, 7.0, 9.0, 8.0),)


async def fly_out(no_radio: bool, tmp_path: Path) -> tuple[bool, float]:
    """`swarmctl sitl` for a one-UAV mission with a 12 m radio range; MAVSDK takes off and goes
    40 m east. Returns (MAVSDK lost the vehicle, the farthest east it reported, m)."""
    mission = make_mission(1)
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(mission.model_dump(mode="json"), sort_keys=False))
    port = int(mission.uavs[0].url.rsplit(":", 1)[1])
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    args = ["sitl", str(path), "--speed-factor", "10", *(["--no-radio"] if no_radio else [])]
    proc = await asyncio.create_subprocess_exec(sys.executable, "-m", "swarmctl", *args, cwd=REPO, env=env,
                                                stderr=asyncio.subprocess.PIPE)
    try:
        async with ground_station([port], timeout_s=20.0) as gs:
            d = gs.drones[1]
            log = ConnectionLog(d.system)
            await take_off(d)
            home = await first(d.telemetry.subscribe_home, lambda h: True, 5, "home")
            frame = LocalFrame(home.latitude_deg, home.longitude_deg, home.absolute_altitude_m)
            lat, lon, alt = frame.to_global(40.0, 0.0, 6.0)
            farthest_m = 0.0

            async def track() -> None:
                nonlocal farthest_m
                async for p in d.telemetry.subscribe_position():
                    farthest_m = max(farthest_m, frame.to_local(p.latitude_deg, p.longitude_deg, 0.0)[0])

            tracker = asyncio.create_task(track())
            sent_s = time.monotonic()
            await bounded(d.action.goto_location(lat, lon, alt, 90.0))
            # 40 m at 5 m/s is about 10 simulated s, 1 s of wall time; MAVSDK's timeout is 3 s
            await wait_until(lambda: farthest_m > 39.0 or log.first_after(sent_s, False) is not None, 15.0,
                             "arrival or silence")
            if farthest_m <= 39.0:
                await asyncio.sleep(1.0)  # late position updates would still count
            tracker.cancel()
            log.stop()
            return log.first_after(sent_s, False) is not None, farthest_m
    finally:
        proc.terminate()
        stderr = (await asyncio.wait_for(proc.communicate(), 10))[1].decode()
        assert ("no radio medium" if no_radio else "radio range 19 m") in stderr


async def test_swarmctl_sitl_loses_a_vehicle_beyond_the_missions_range(tmp_path: Path) -> None:
    lost, farthest_m = await fly_out(no_radio=False, tmp_path=tmp_path)
    assert lost
    # nothing was heard from far beyond the range: 19 m from the base's 4 m mast to a vehicle 6 m
    # up is 18.9 m out, plus the positions already on their way when the medium cut it off (the
    # stub's radio shell measured 3 m of polling lag at 40 m); without the medium it reaches 40 m
    assert farthest_m < 24.0


async def test_swarmctl_sitl_no_radio_hears_it_all_the_way(tmp_path: Path) -> None:
    lost, farthest_m = await fly_out(no_radio=True, tmp_path=tmp_path)
    assert not lost and farthest_m > 39.0
