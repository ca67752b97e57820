"""The radio medium as MAVSDK sees it: out of range a vehicle falls silent and stops hearing the
ground station (PX4's data-link-loss failsafe takes it home, where it is heard again), and a
relay vehicle in between keeps a far one joined, two hops and their latency away."""

from __future__ import annotations

import asyncio
import socket
import time

from mavsdk.asyncio.plugins.telemetry import FlightMode as MavsdkMode
from pymavlink.dialects.v20 import common as mavlink

from sitl_stub import FlightMode, RadioSettings
from sitl_stub.background import BackgroundFleet
from sitl_stub.pytest_plugin import StubFactory
from tests.stub.mavsdk_helpers import Drone, bounded, first, ground_station, offset_deg, wait_until
from tests.stub.test_mavsdk_link import ConnectionLog, set_failsafe_params

RANGE_M = 40.0
HOP_S = 0.15  # per hop, each way


async def take_off(d: Drone, alt_m: float = 10.0) -> None:
    await bounded(d.action.set_takeoff_altitude(alt_m))
    await first(d.telemetry.subscribe_health_all_ok, lambda ok: ok, 5, "armable")
    await bounded(d.action.arm())
    await bounded(d.action.takeoff())
    await first(d.telemetry.subscribe_flight_mode, lambda m: m == MavsdkMode.HOLD, 10, "hold after takeoff")


async def fly_east(d: Drone, stub: BackgroundFleet, sysid: int, east_m: float, alt_m: float = 10.0) -> None:
    """Go to east_m metres east of vehicle 1's home (the base), alt_m up; back when it is there."""
    home = stub.state(1)
    lat, lon = offset_deg(home.home_lat_deg, home.home_lon_deg, north_m=0.0, east_m=east_m)
    await bounded(d.action.goto_location(lat, lon, home.home_alt_amsl_m + alt_m, 90.0))
    own_x_m = east_m - (sysid - 1) * 2.0  # x_m is from the vehicle's own home, 2 m east of the last
    await wait_until(lambda: abs(stub.state(sysid).x_m - own_x_m) < 1.0, 30.0, f"vehicle {sysid} {east_m:g} m east")


def ping_round_trip_s(address: tuple[str, int], seq: int) -> float:
    """A PING from the base station to the vehicle and its echo back, over a socket of our own."""
    mav = mavlink.MAVLink(None, srcSystem=254, srcComponent=190)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        sock.settimeout(5.0)
        sent_s = time.monotonic()
        sock.sendto(mav.ping_encode(int(sent_s * 1e6), seq, 0, 0).pack(mav), address)
        while True:
            for msg in mav.parse_buffer(sock.recv(4096)) or []:
                if msg.get_type() == "PING" and msg.seq == seq and msg.target_system == 254:
                    return time.monotonic() - sent_s


async def test_out_of_range_the_vehicle_disconnects_fails_safe_home_and_reconnects(px4_stub: StubFactory) -> None:
    stub = px4_stub(speed_factor=10.0, radio=RadioSettings(range_m=RANGE_M))
    async with ground_station(stub.ports) as gs:
        d = gs.drones[1]
        await set_failsafe_params(d, dl_loss_s=5, dll_act=2)  # return after the COM_FAIL_ACT_T hold
        texts: list[str] = []

        async def collect() -> None:
            async for text in d.telemetry.subscribe_status_text():
                texts.append(text.text)

        collector = asyncio.create_task(collect())
        log = ConnectionLog(d.system)
        await take_off(d)
        await wait_until(lambda: stub.gcs_heard(1), 3.0, "GCS heard")
        assert stub.radio_route(1) is not None
        await fly_east(d, stub, 1, 80.0)  # 80.6 m from the base's radio on the ground: out of range
        assert stub.radio_route(1) is None
        out_s = time.monotonic()
        await wait_until(lambda: log.first_after(out_s, False) is not None, 10.0, "MAVSDK: disconnected")
        # the vehicle no longer hears the GCS's heartbeats: PX4's data-link-loss failsafe
        await wait_until(lambda: stub.state(1).gcs_link_lost, 15.0, "vehicle: GCS link lost")
        await wait_until(lambda: stub.state(1).mode == FlightMode.RTL, 10.0, "NAV_DLL_ACT 2: return")
        dropped = stub.radio_counts()[1]
        assert dropped.uplink.unreachable > 0 and dropped.downlink.unreachable > 0
        # on its way home at RTL_RETURN_ALT (30 m) it comes back into range, 26 m out
        lost_s = log.first_after(out_s, False)
        assert lost_s is not None
        await wait_until(lambda: log.first_after(lost_s, True) is not None, 30.0, "MAVSDK: reconnected")
        assert stub.radio_route(1) is not None
        await wait_until(lambda: "Data link regained" in texts, 5.0, "the vehicle hears the GCS again")
        assert "Connection to ground station lost" not in texts  # it said so while nobody could hear it
        await first(d.telemetry.subscribe_flight_mode, lambda m: m == MavsdkMode.RETURN_TO_LAUNCH, 5,
                    "MAVSDK sees the return")
        await wait_until(lambda: not stub.state(1).armed, 60.0, "landed at home and disarmed")
        t = stub.state(1)
        assert abs(t.x_m) < 1.0 and abs(t.y_m) < 1.0 and t.relative_alt_m == 0.0
        collector.cancel()
        log.stop()


async def test_a_relay_in_between_keeps_the_far_vehicle_joined_two_hops_late(px4_stub: StubFactory) -> None:
    stub = px4_stub(count=2, speed_factor=10.0, radio=RadioSettings(range_m=RANGE_M, hop_latency_s=HOP_S))
    async with ground_station(stub.ports) as gs:
        relay, far = gs.drones[1], gs.drones[2]
        await asyncio.gather(take_off(relay), take_off(far))
        await fly_east(relay, stub, 1, 30.0)  # 31.6 m from the base
        await fly_east(far, stub, 2, 60.0)  # 60.8 m from the base, 30 m from the relay
        route = stub.radio_route(2)
        assert route is not None and route.path == (2, 1, 0) and route.hops == 2
        log = ConnectionLog(far.system)
        far_s = time.monotonic()
        # its telemetry still reaches MAVSDK, and its commands still reach it
        await first(far.telemetry.subscribe_position, lambda p: True, 3, "the far vehicle's position")
        await bounded(far.action.hold())
        assert await bounded(far.system.is_connected())
        # each hop adds its latency, both ways: the round trip is at least 2 x hops x HOP_S
        assert ping_round_trip_s(stub.local_address(2), 1) >= 4 * HOP_S
        assert ping_round_trip_s(stub.local_address(1), 2) >= 2 * HOP_S
        assert log.first_after(far_s, False) is None
        assert stub.radio_counts()[2].downlink.unreachable == 0
        # the relay comes back near the base: the chain breaks and the far vehicle falls silent
        await fly_east(relay, stub, 1, 5.0)
        assert stub.radio_route(2) is None
        gone_s = time.monotonic()
        await wait_until(lambda: log.first_after(gone_s, False) is not None, 10.0, "MAVSDK: far vehicle disconnected")
        assert stub.radio_counts()[2].downlink.unreachable > 0
        assert stub.radio_counts()[1].downlink.unreachable == 0  # the relay itself stays joined
        log.stop()
