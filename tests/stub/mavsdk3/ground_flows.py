"""3.x flows on the ground: calibration, geofence upload, the log list, the shell, PX4-only
parameters and a new home. Each makes the calls of the MAVSDK-Python example of its name (our own
code, written from the 3.x API reference); the test holds what it says against the vehicle's true
state.
"""

from __future__ import annotations

import asyncio
import json
import math
import time
from typing import Any

from steps import first, offset_deg, say


async def calibration(drone: Any) -> None:
    from mavsdk.calibration import CalibrationError  # type: ignore[import-not-found]

    for sensor, calibrate in (("gyro", drone.calibration.calibrate_gyro),
                              ("level", drone.calibration.calibrate_level_horizon),
                              ("accel", drone.calibration.calibrate_accelerometer)):
        progress: list[float] = []
        texts: list[str] = []
        try:  # the stream ends when the calibration has succeeded, and raises on any other end
            async for data in calibrate():
                if data.has_progress:
                    progress.append(data.progress)
                if data.has_status_text:
                    texts.append(data.status_text)
            result = "SUCCESS"
        except CalibrationError as error:
            result = error._result.result.name
        say(step=sensor, result=result, max_progress=max(progress, default=-1.0), texts=texts)


async def geofence(drone: Any) -> None:
    from mavsdk.geofence import Circle, FenceType, GeofenceData, Point, Polygon  # type: ignore[import-not-found]

    home = await first(drone.telemetry.home(), lambda h: True, "home")
    corners = [offset_deg(home.latitude_deg, home.longitude_deg, north_m, east_m)
               for north_m, east_m in ((50.0, -50.0), (50.0, 50.0), (-50.0, 50.0), (-50.0, -50.0))]
    fence = Polygon([Point(lat, lon) for lat, lon in corners], FenceType.INCLUSION)
    # and a circle of radius 0, which PX4 takes (MAVSDK 4's plugin refuses it, 3.x sends it)
    centre = offset_deg(home.latitude_deg, home.longitude_deg, 20.0, 0.0)
    await drone.geofence.upload_geofence(GeofenceData([fence], [Circle(Point(*centre), 0.0, FenceType.EXCLUSION)]))
    say(step="uploaded", corners=corners, circle=[*centre, 0.0])


async def logfile_download(drone: Any) -> None:
    from mavsdk.log_files import LogFilesError  # type: ignore[import-not-found]

    start_s = time.monotonic()
    try:
        entries = await drone.log_files.get_entries()
        result = "SUCCESS"
    except LogFilesError as error:  # PX4 without logs: LOG_ENTRY num_logs 0, NO_LOGFILES
        entries, result = [], error._result.result.name
    say(step="entries", result=result, count=len(entries), took_s=time.monotonic() - start_s)


async def shell(drone: Any) -> None:
    received: list[str] = []

    async def collect() -> None:
        async for data in drone.shell.receive():
            received.append(data)

    task = asyncio.ensure_future(collect())
    try:
        await asyncio.sleep(0.2)  # subscribed before anything is sent, as the API asks
        for command, last_line in (("ver all", "MAV_SYS_ID"), ("param show MIS_TAKEOFF_ALT", "parameters used")):
            received.clear()
            await drone.shell.send(command)
            end_s = time.monotonic() + 10.0
            while last_line not in "".join(received) and time.monotonic() < end_s:
                await asyncio.sleep(0.05)
            say(step=command, reply="".join(received))
    finally:
        task.cancel()


async def params(drone: Any) -> None:
    from mavsdk.param import ParamError  # type: ignore[import-not-found]

    say(step="read", EKF2_GPS_CTRL=await drone.param.get_param_int("EKF2_GPS_CTRL"),
        SDLOG_MODE=await drone.param.get_param_int("SDLOG_MODE"),
        FLW_TGT_HT=await drone.param.get_param_float("FLW_TGT_HT"))
    await drone.param.set_param_int("SDLOG_MODE", 2)
    await drone.param.set_param_float("MPC_XY_CRUISE", 7.5)
    say(step="set", SDLOG_MODE=await drone.param.get_param_int("SDLOG_MODE"),
        MPC_XY_CRUISE=await drone.param.get_param_float("MPC_XY_CRUISE"))
    for name, call in (("get", lambda: drone.param.get_param_float("NO_SUCH_PARAM")),
                       ("set", lambda: drone.param.set_param_float("NO_SUCH_PARAM", 3.0))):
        start_s = time.monotonic()
        try:
            await call()
            result = "SUCCESS"
        except ParamError as error:
            result = error._result.result.name
        say(step=f"unknown_{name}", result=result, took_s=time.monotonic() - start_s)


async def set_home(drone: Any) -> None:
    """The 3.x action plugin has no set_home: DO_SET_HOME as a COMMAND_INT through mavlink_direct."""
    from mavsdk.mavlink_direct import MavlinkMessage  # type: ignore[import-not-found]

    heartbeat = await first(drone.mavlink_direct.message("HEARTBEAT"), lambda m: m.component_id == 1, "HEARTBEAT")
    home = await first(drone.telemetry.home(), lambda h: True, "home")
    lat_deg, lon_deg = offset_deg(home.latitude_deg, home.longitude_deg, 15.0, 5.0)
    alt_amsl_m = home.absolute_altitude_m + 1.0
    fields = {"target_system": heartbeat.system_id, "target_component": 1, "frame": 0, "command": 179,
              "current": 0, "autocontinue": 0, "param1": 0.0, "param2": 0.0, "param3": 0.0, "param4": 0.0,
              "x": round(lat_deg * 1e7), "y": round(lon_deg * 1e7), "z": alt_amsl_m}
    ack_seen = asyncio.ensure_future(first(drone.mavlink_direct.message("COMMAND_ACK"),
                                           lambda m: json.loads(m.fields_json)["command"] == 179,
                                           "COMMAND_ACK of DO_SET_HOME", 10.0))
    await asyncio.sleep(0.2)  # the ACK subscription stands before the command goes out
    await drone.mavlink_direct.send_message(
        MavlinkMessage("COMMAND_INT", 0, 0, heartbeat.system_id, 1, json.dumps(fields)))
    ack = await ack_seen
    new_home = await first(drone.telemetry.home(),
                           lambda h: math.isclose(h.latitude_deg, lat_deg, abs_tol=1e-6), "the new home", 10.0)
    say(step="home", ack=json.loads(ack.fields_json)["result"], target=[lat_deg, lon_deg, alt_amsl_m],
        reported=[new_home.latitude_deg, new_home.longitude_deg, new_home.absolute_altitude_m])


FLOWS = (calibration, geofence, logfile_download, shell, params, set_home)
