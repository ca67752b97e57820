"""Our own small programs through the real mavsdk plugins for what the stub used to refuse or not
answer at all: a radius-0 fence circle, set_home, failure injection and the log list."""

from __future__ import annotations

import asyncio
import math

import pytest
from mavsdk.asyncio.plugins.action import OrbitYawBehavior
from mavsdk.asyncio.plugins.calibration import CalibrationAsync, CalibrationResult
from mavsdk.asyncio.plugins.failure import FailureAsync, FailureError, FailureType, FailureUnit
from mavsdk.asyncio.plugins.follow_me import Config as FollowConfig
from mavsdk.asyncio.plugins.follow_me import FollowMeAsync, TargetLocation
from mavsdk.asyncio.plugins.log_files import LogFilesAsync, LogFilesError
from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync
from mavsdk.asyncio.plugins.param import ParamError
from mavsdk.asyncio.plugins.shell import Device, ShellAsync
from mavsdk.asyncio.plugins.telemetry import FlightMode

from sitl_stub.pytest_plugin import StubFactory
from tests.stub.mavsdk_helpers import bounded, first, ground_station, offset_deg, take_off_to_hold


async def test_mavsdk_fence_circle_of_radius_zero_is_accepted(px4_stub: StubFactory) -> None:
    stub = px4_stub()
    async with ground_station(stub.ports) as (_, drones):
        here = stub.state(1)
        lat, lon = offset_deg(here.lat_deg, here.lon_deg, 30.0, 0.0)
        # MAVSDK's geofence plugin refuses a zero radius itself; mission_raw puts it on the wire.
        circle = MissionItem(seq=0, frame=6, command=5004, current=0, autocontinue=1, param1=0.0, param2=0.0,
                             param3=0.0, param4=0.0, x=round(lat * 1e7), y=round(lon * 1e7), z=0.0, mission_type=1)
        await bounded(MissionRawAsync(drones[1].system).upload_geofence([circle]))
        stored = stub.call(lambda fleet: list(fleet.vehicle(1).commander.nav.store.lists[1]))
        assert [(item.command, item.p1) for item in stored] == [(5004, 0.0)]


async def test_mavsdk_log_list_is_empty_not_a_timeout(px4_stub: StubFactory) -> None:
    stub = px4_stub()
    async with ground_station(stub.ports) as (_, drones):
        # PX4 with no logs answers LOG_ENTRY num_logs 0; MAVSDK reports that as NO_LOGFILES at once.
        with pytest.raises(LogFilesError, match="NO_LOGFILES"):
            await bounded(LogFilesAsync(drones[1].system).get_entries(), 5.0)
        assert stub.state(1).mode.name == "HOLD"


async def test_mavsdk_set_home_moves_where_rtl_lands(px4_stub: StubFactory) -> None:
    stub = px4_stub(speed_factor=5.0, params={"MIS_TAKEOFF_ALT": 5.0, "RTL_RETURN_ALT": 5.0})
    async with ground_station(stub.ports) as (_, drones):
        d = drones[1]
        await take_off_to_hold(d)
        here = stub.state(1)
        lat, lon = offset_deg(here.home_lat_deg, here.home_lon_deg, 15.0, 0.0)
        await bounded(d.action.set_home(False, lat, lon, here.home_alt_amsl_m))
        home = stub.state(1)
        assert abs(home.home_lat_deg - lat) < 1e-7 and abs(home.home_alt_amsl_m - here.home_alt_amsl_m) < 0.01
        await bounded(d.action.return_to_launch())
        await first(d.telemetry.subscribe_armed, lambda armed: not armed, 40, "returned, landed, disarmed")
        end = stub.state(1)
        assert abs(end.y_m - (here.y_m + 15.0)) < 1.0 and abs(end.lat_deg - lat) < 1e-5


async def test_mavsdk_failure_injection_needs_sys_failure_en_then_gps_off_lands(px4_stub: StubFactory) -> None:
    # SYS_FAILURE_EN 0 is PX4's definition default; SITL's rcS sets 1
    stub = px4_stub(speed_factor=5.0, params={"MIS_TAKEOFF_ALT": 5.0, "SYS_FAILURE_EN": 0})
    async with ground_station(stub.ports) as (_, drones):
        d = drones[1]
        failure = FailureAsync(d.system)
        with pytest.raises(FailureError):  # SYS_FAILURE_EN 0: refused
            await bounded(failure.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, 0))
        assert stub.state(1).mode.name == "HOLD"
        await bounded(d.param.set_param_int("SYS_FAILURE_EN", 1))
        failure = FailureAsync(d.system)  # a fresh plugin: the first one keeps the SYS_FAILURE_EN it read
        await take_off_to_hold(d)
        await bounded(failure.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, 0))
        await first(d.telemetry.subscribe_armed, lambda armed: not armed, 30, "landed without GPS")
        assert stub.state(1).mode.name == "LAND"
        with pytest.raises(FailureError):  # a failure the stub does not model: UNSUPPORTED
            await bounded(failure.inject(FailureUnit.SENSOR_GYRO, FailureType.OFF, 0))


async def test_mavsdk_unknown_parameter_is_does_not_exist_at_once(px4_stub: StubFactory) -> None:
    stub = px4_stub()
    async with ground_station(stub.ports) as (_, drones):
        d = drones[1]
        loop = asyncio.get_running_loop()
        start_s = loop.time()
        with pytest.raises(ParamError, match="DOES_NOT_EXIST"):
            await bounded(d.param.get_param_float("NO_SUCH_PARAM"))
        with pytest.raises(ParamError, match="DOES_NOT_EXIST"):
            await bounded(d.param.set_param_float("NO_SUCH_PARAM", 3.0))
        assert loop.time() - start_s < 1.0  # PARAM_ERROR, not MAVSDK's timeout and retries
        assert stub.call(lambda fleet: "NO_SUCH_PARAM" not in fleet.vehicle(1).params)


async def test_mavsdk_shell_answers_param_show_with_the_true_value(px4_stub: StubFactory) -> None:
    stub = px4_stub(params={"RTL_RETURN_ALT": 42.0})
    async with ground_station(stub.ports) as (_, drones):
        shell = ShellAsync(drones[1].system)
        received: list[str] = []

        async def collect() -> None:
            async for reply in shell.subscribe_receive():
                received.append(reply.data)

        task = asyncio.ensure_future(collect())
        try:
            await asyncio.sleep(0.2)
            await bounded(shell.send("param show RTL_RETURN_ALT", Device.SHELL))
            loop = asyncio.get_running_loop()
            end_s = loop.time() + 5.0
            while "parameters used" not in "".join(received) and loop.time() < end_s:
                await asyncio.sleep(0.05)
        finally:
            task.cancel()
        out = "".join(received)
        assert "RTL_RETURN_ALT" in out and ": 42.0000" in out
        assert stub.call(lambda fleet: fleet.vehicle(1).params["RTL_RETURN_ALT"]) == 42.0


async def test_mavsdk_do_orbit_circles_the_centre(px4_stub: StubFactory) -> None:
    stub = px4_stub(speed_factor=5.0, params={"MIS_TAKEOFF_ALT": 5.0})
    async with ground_station(stub.ports) as (_, drones):
        d = drones[1]
        await take_off_to_hold(d)
        here = stub.state(1)
        lat, lon = offset_deg(here.lat_deg, here.lon_deg, 8.0, 0.0)
        await bounded(d.action.do_orbit(4.0, 2.0, OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER, lat, lon,
                                        here.alt_amsl_m))
        assert stub.state(1).mode.name == "ORBIT"
        await asyncio.sleep(15.0 / 5.0)  # 15 simulated s: on the circle
        radii = []
        for _ in range(20):
            t = stub.state(1)
            radii.append(math.hypot(t.x_m - here.x_m, t.y_m - (here.y_m + 8.0)))
            await asyncio.sleep(0.1)
        assert max(abs(r - 4.0) for r in radii) < 0.5, radii
        assert stub.state(1).mode.name == "ORBIT"


async def test_mavsdk_gyro_calibration_runs_to_success(px4_stub: StubFactory) -> None:
    stub = px4_stub()
    async with ground_station(stub.ports) as (_, drones):
        progress = []
        async for result, data in CalibrationAsync(drones[1].system).calibrate_gyro():
            if data.has_progress:
                progress.append(data.progress)
            if result == CalibrationResult.SUCCESS:
                break
        assert progress and max(progress) >= 0.9
        assert stub.call(lambda fleet: fleet.vehicle(1).commander.calibration) is None  # finished
        assert not stub.state(1).armed


@pytest.mark.parametrize("sensor", ["accelerometer", "magnetometer"])
async def test_mavsdk_six_side_calibration_runs_to_success(px4_stub: StubFactory, sensor: str) -> None:
    stub = px4_stub()
    async with ground_station(stub.ports) as (_, drones):
        calibrate = getattr(CalibrationAsync(drones[1].system), f"calibrate_{sensor}")
        progress, instructions, final = [], [], None
        async for result, data in calibrate():
            if data.has_progress:
                progress.append(data.progress)
            if data.has_status_text:
                instructions.append(data.status_text)
            if result != CalibrationResult.NEXT:
                final = result
                break
        assert final == CalibrationResult.SUCCESS, (final, instructions)
        assert progress and max(progress) >= 0.99
        assert stub.call(lambda fleet: fleet.vehicle(1).commander.calibration) is None


async def test_mavsdk_follow_me_flies_behind_the_target(px4_stub: StubFactory) -> None:
    stub = px4_stub(speed_factor=4.0, params={"MIS_TAKEOFF_ALT": 5.0})
    async with ground_station(stub.ports) as (_, drones):
        d = drones[1]
        follow = FollowMeAsync(d.system)
        await take_off_to_hold(d)
        config = FollowConfig(8.0, 5.0, 0.1, FollowConfig.FollowAltitudeMode.CONSTANT, 5.0, 180.0)
        await bounded(follow.set_config(config))
        assert stub.call(lambda fleet: fleet.vehicle(1).params["FLW_TGT_DST"]) == 5.0
        await bounded(follow.start())
        assert stub.state(1).mode.name == "FOLLOW_TARGET"
        await first(d.telemetry.subscribe_flight_mode, lambda m: m == FlightMode.FOLLOW_ME, 5, "FOLLOW_ME seen")
        home = stub.state(1)
        for step in range(12):  # the target walks north at 2 m/s (simulated), a fix every wall 0.5 s
            lat, lon = offset_deg(home.home_lat_deg, home.home_lon_deg, 10.0 + 4.0 * step, 0.0)
            await bounded(follow.set_target_location(TargetLocation(lat, lon, home.home_alt_amsl_m, 2.0, 0.0, 0.0)))
            await asyncio.sleep(0.5)
        t = stub.state(1)
        target_north_m = 10.0 + 4.0 * 11
        assert abs(t.y_m - (target_north_m - 5.0)) < 3.0 and abs(t.x_m - home.x_m) < 1.0, (t.y_m, t.x_m)
        assert abs(t.relative_alt_m - 8.0) < 0.5
