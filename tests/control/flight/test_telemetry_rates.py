"""Telemetry as the controller reads it, through real MAVSDK from the real stub: the stream
rates it asks the vehicle for (and again after the link came back), MAVSDK's latest values read
with the guard's fixes (which MAVSDK never sees), and a UAV without a guard (a `udpout` URL) counted by MAVSDK's
own position stream. No MAVSDK subscription callback is dropped meanwhile."""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable

import pytest

from sitl_stub import Fleet, grid_specs
from sitl_stub.services.telemetry import PX4_ONBOARD_RATES_HZ
from swarmctl.control.clock import ScaledClock
from swarmctl.control.mavlink import mavsdk_link
from swarmctl.control.mavlink.telemetry import UNREAD_MSG_IDS, UNUSED_MSG_IDS
from swarmctl.control.swarm import Swarm
from swarmctl.core.geo import LocalFrame

from ..harness import flight, make_mission

pytestmark = [pytest.mark.slow, pytest.mark.timeout(180)]

POSITION, ATTITUDE, LOCAL, IMU, GPS_RAW, HOME, EXT_STATE, BATTERY, SYS_STATUS = 33, 30, 32, 105, 24, 242, 245, 147, 1


async def until(check: Callable[[], bool], timeout_s: float = 20.0) -> None:
    async def poll() -> None:
        while not check():
            await asyncio.sleep(0.05)

    await asyncio.wait_for(poll(), timeout_s)


async def test_the_vehicle_is_asked_for_what_is_read_and_nothing_else_again_after_a_reconnection(udp_ports, tmp_path):
    mission = make_mission(2)
    async with flight(mission, tmp_path, speed_factor=1.0) as (fleet, swarm):
        streams = fleet.vehicle(1).streams
        await until(lambda: streams.interval_s(ATTITUDE) is None and streams.interval_s(GPS_RAW) is None)
        assert streams.interval_s(POSITION) == pytest.approx(0.1)
        assert streams.interval_s(HOME) == pytest.approx(2.0)
        for msg in (EXT_STATE, BATTERY, SYS_STATUS):
            assert streams.interval_s(msg) == pytest.approx(1.0)
        for msg in (LOCAL, IMU):
            assert streams.interval_s(msg) is None
        # what MAVSDK's setters switched off the guards drop in the kernel until then (and after)
        assert {m for m in PX4_ONBOARD_RATES_HZ if streams.interval_s(m) is None} == UNUSED_MSG_IDS <= UNREAD_MSG_IDS
        # a vehicle that forgot (as a rebooted PX4 does) is asked again once its link is back
        streams.set_interval(ATTITUDE, 0, 0.0)  # back to its default
        assert streams.interval_s(ATTITUDE) is not None
        fleet.inject(1, "link_loss", duration_s=5.0)
        await until(lambda: not swarm._fc.telemetry("uav1").connected)  # type: ignore[union-attr]
        await until(lambda: swarm._fc.telemetry("uav1").connected, 30.0)  # type: ignore[union-attr]
        await until(lambda: streams.interval_s(ATTITUDE) is None)
        # fresh positions, where the vehicle really is
        tel = swarm._fc.telemetry("uav2")
        assert tel is not None
        n = tel.position_fixes
        await asyncio.sleep(1.0)
        tel = swarm._fc.telemetry("uav2")
        assert tel is not None and tel.position_fixes >= n + 5 and tel.lat_deg is not None
        truth = fleet.state(2)
        assert abs(tel.lat_deg - truth.lat_deg) < 1e-6 and tel.connected and tel.health_ok
        assert tel.landed_state == "on_ground" and not tel.in_air and tel.home_lat_deg is not None
        # the guard read those fixes off the wire and kept them from MAVSDK (nobody mirrors this link)
        mavsdk_position = swarm._fc.links["uav2"]._reader._tel.position()  # type: ignore[attr-defined]
        assert math.isnan(mavsdk_position.latitude_deg)
    assert mavsdk_link.dropped_callbacks() == 0


async def test_a_uav_without_a_guard_is_counted_by_mavsdks_position_stream(udp_ports):
    listen, = udp_ports(1)  # where the stub sends; nobody listens: the controller dials the vehicle
    base = make_mission(1, ports=[listen])
    o = base.origin
    frame = LocalFrame(o.lat_deg, o.lon_deg, o.alt_amsl_m)
    lat, lon, alt = frame.to_global(base.base.x_m, base.base.y_m, 0.0)
    async with Fleet(grid_specs(1, listen, home=(lat, lon, alt)), speed_factor=1.0) as fleet:
        host, port = fleet.local_address(1)
        uav = base.uavs[0].model_copy(update={"url": f"udpout://{host}:{port}"})
        mission = base.model_copy(update={"uavs": (uav,)})
        async with Swarm(mission, clock=ScaledClock(1.0)) as swarm:
            await until(lambda: swarm._fc.telemetry("uav1").position_fixes >= 10)  # type: ignore[union-attr]
            tel = swarm._fc.telemetry("uav1")
            assert tel is not None and tel.position_t_s is not None
            assert abs(tel.lat_deg - fleet.state(1).lat_deg) < 1e-6  # type: ignore[operator]
