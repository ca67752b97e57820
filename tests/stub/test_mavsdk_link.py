"""Link loss as MAVSDK sees it, and the vehicle's data-link-loss failsafe."""

from __future__ import annotations

import asyncio
import time

from mavsdk.asyncio.plugins.telemetry import FlightMode as MavsdkMode

from sitl_stub import FlightMode
from sitl_stub.background import BackgroundFleet
from sitl_stub.pytest_plugin import StubFactory
from tests.stub.mavsdk_helpers import bounded, first, ground_station, wait_until


class ConnectionLog:
    """Records (wall time, connected) from a System's is_connected_state()."""

    def __init__(self, system: object) -> None:
        self.events: list[tuple[float, bool]] = []
        self._task = asyncio.create_task(self._run(system))

    async def _run(self, system: object) -> None:
        async for connected in system.is_connected_state():  # type: ignore[attr-defined]
            self.events.append((time.monotonic(), connected))

    def first_after(self, t_s: float, connected: bool) -> float | None:
        return next((t for t, c in self.events if t >= t_s and c == connected), None)

    def stop(self) -> None:
        self._task.cancel()


def last_gcs_heartbeat_s(stub: BackgroundFleet) -> float | None:
    """Wall time the vehicle last heard a GCS HEARTBEAT (read on the stub's thread)."""
    return stub.call(lambda fleet: fleet.vehicle(1).commander.datalink.last_heartbeat_wall_s)


async def set_failsafe_params(drone, dl_loss_s: int = 5, dll_act: int = 2) -> None:  # type: ignore[no-untyped-def]
    await bounded(drone.param.set_param_int("COM_DL_LOSS_T", dl_loss_s))
    await bounded(drone.param.set_param_int("NAV_DLL_ACT", dll_act))
    assert await bounded(drone.param.get_param_int("COM_DL_LOSS_T")) == dl_loss_s
    assert await bounded(drone.param.get_param_int("NAV_DLL_ACT")) == dll_act


async def test_link_loss_disconnects_after_mavsdks_timeout_and_reconnects(px4_stub: StubFactory) -> None:
    fleet = px4_stub(speed_factor=1.0)
    port = fleet.ports[0]
    async with ground_station([port]) as gs:
        log = ConnectionLog(gs.drones[1].system)
        await asyncio.sleep(0.3)
        injected_s = time.monotonic()
        fleet.inject(1, "link_loss", duration_s=6.0)
        last_heartbeat_s = fleet.call(lambda f: f.vehicle(1).last_heartbeat_sent_wall_s)
        assert last_heartbeat_s is not None
        # the verdict comes from the silence: never before MAVSDK's 3 s timeout, and (the
        # outage lasts 6 s) while the link is still down, however loaded the machine
        await wait_until(lambda: log.first_after(injected_s, False) is not None, 6.0, "MAVSDK reports disconnected")
        lost_s = log.first_after(injected_s, False)
        assert lost_s is not None
        assert lost_s - last_heartbeat_s >= 3.0 - 0.05
        regain_s = injected_s + 6.0
        assert lost_s < regain_s
        await wait_until(lambda: log.first_after(regain_s, True) is not None, 9.0, "MAVSDK reconnects")
        reconnected_s = log.first_after(regain_s, True)
        assert reconnected_s is not None and reconnected_s >= regain_s
        # After reconnecting, telemetry flows again.
        await first(gs.drones[1].telemetry.subscribe_position, lambda p: True, 3, "position after regain")
        log.stop()


async def test_downlink_loss_disconnects_mavsdk_but_vehicle_still_hears_gcs(px4_stub: StubFactory) -> None:
    fleet = px4_stub(speed_factor=10.0)
    port = fleet.ports[0]
    async with ground_station([port]) as gs:
        await set_failsafe_params(gs.drones[1])
        log = ConnectionLog(gs.drones[1].system)
        await wait_until(lambda: fleet.gcs_heard(1), 3.0, "GCS heard")
        injected_s = time.monotonic()
        fleet.inject(1, "link_loss", duration_s=70.0, direction="downlink")  # 7 s of wall time
        await wait_until(lambda: log.first_after(injected_s, False) is not None, 4.5, "MAVSDK disconnected")
        # One way only: the vehicle kept hearing the GCS after its own voice was cut. (MAVSDK
        # stops heartbeating a system it considers gone, so this holds until its 3 s timeout.)
        heard_s = last_gcs_heartbeat_s(fleet)
        assert heard_s is not None and heard_s > injected_s + 1.0
        assert not fleet.state(1).gcs_link_lost
        regain_wait_s = injected_s + 7.0 + 2.5 - time.monotonic()
        await wait_until(
            lambda: log.first_after(injected_s + 7.0, True) is not None, regain_wait_s, "MAVSDK reconnected"
        )
        log.stop()


async def test_uplink_loss_vehicle_reports_lost_and_regained_over_statustext(px4_stub: StubFactory) -> None:
    fleet = px4_stub(speed_factor=10.0)
    port = fleet.ports[0]
    async with ground_station([port]) as gs:
        d = gs.drones[1]
        await set_failsafe_params(d, dll_act=0)
        texts: list[str] = []

        async def collect() -> None:
            async for text in d.telemetry.subscribe_status_text():
                texts.append(text.text)

        task = asyncio.create_task(collect())
        # PX4 only declares a link lost that it once had: wait for the first GCS heartbeat.
        await wait_until(lambda: fleet.gcs_heard(1), 3.0, "GCS heard")
        injected_s = time.monotonic()
        fleet.inject(1, "link_loss", duration_s=80.0, direction="uplink")  # 8 s of wall time
        await wait_until(lambda: fleet.state(1).gcs_link_lost, 7.0, "vehicle detects GCS loss")
        last_heard_s = last_gcs_heartbeat_s(fleet)
        assert last_heard_s is not None
        assert 5.0 <= time.monotonic() - last_heard_s <= 5.5  # COM_DL_LOSS_T after the last GCS heartbeat
        assert await bounded(d.system.is_connected())  # MAVSDK still hears the vehicle
        await wait_until(lambda: "Connection to ground station lost" in texts, 2.0, "loss STATUSTEXT")
        regain_left_s = 8.0 + 2.5 - (time.monotonic() - injected_s)
        await wait_until(lambda: "Data link regained" in texts, regain_left_s, "regain STATUSTEXT")
        assert not fleet.state(1).gcs_link_lost
        task.cancel()


async def test_gcs_silence_triggers_vehicle_failsafe_return(px4_stub: StubFactory) -> None:
    fleet = px4_stub(speed_factor=10.0)
    port = fleet.ports[0]
    async with ground_station([port]) as gs:
        d = gs.drones[1]
        await set_failsafe_params(d, dl_loss_s=5, dll_act=2)
        await bounded(d.action.set_takeoff_altitude(10.0))
        await bounded(d.action.arm())
        await bounded(d.action.takeoff())
        await first(d.telemetry.subscribe_flight_mode, lambda m: m == MavsdkMode.HOLD, 5, "hold after takeoff")
        await wait_until(lambda: fleet.gcs_heard(1), 3.0, "GCS heard")
        # The GCS goes silent for real: no more heartbeats from MAVSDK.
        await bounded(gs.mavsdk.remove_connection(gs.handles[port]))
        silent_s = time.monotonic()
        await wait_until(lambda: fleet.state(1).gcs_link_lost, 7.5, "vehicle detects GCS loss")
        assert time.monotonic() - silent_s >= 4.0
        assert fleet.state(1).mode == FlightMode.HOLD  # COM_FAIL_ACT_T hold first
        await wait_until(lambda: fleet.state(1).mode == FlightMode.RTL, 2.0, "NAV_DLL_ACT=2: return")
        await wait_until(lambda: not fleet.state(1).armed, 10.0, "lands and disarms")
        t = fleet.state(1)
        assert abs(t.x_m) < 1.0 and abs(t.y_m) < 1.0 and t.relative_alt_m == 0.0


async def test_armed_on_the_ground_a_lost_uplink_triggers_the_return(px4_stub: StubFactory) -> None:
    """PX4 failsafe.cpp ignores a lost GCS link only while disarmed: armed on the ground,
    NAV_DLL_ACT 2 holds for COM_FAIL_ACT_T and then switches to RTL (which stays on the ground)."""
    fleet = px4_stub(speed_factor=10.0)
    port = fleet.ports[0]
    async with ground_station([port]) as gs:
        d = gs.drones[1]
        await set_failsafe_params(d, dl_loss_s=5, dll_act=2)
        await bounded(d.param.set_param_float("COM_DISARM_PRFLT", -1.0))  # stay armed on the ground
        await wait_until(lambda: fleet.gcs_heard(1), 3.0, "GCS heard")
        await first(d.telemetry.subscribe_health_all_ok, lambda ok: ok, 5, "armable")
        await bounded(d.action.arm())
        fleet.inject(1, "link_loss", duration_s=80.0, direction="uplink")  # 8 s of wall time
        await wait_until(lambda: fleet.state(1).gcs_link_lost, 7.5, "vehicle detects GCS loss, armed")
        await first(d.telemetry.subscribe_flight_mode, lambda m: m == MavsdkMode.RETURN_TO_LAUNCH, 3,
                    "NAV_DLL_ACT=2 on the ground: RTL after the COM_FAIL_ACT_T hold")
        t = fleet.state(1)
        assert t.armed and t.relative_alt_m == 0.0  # PX4's RTL does not climb from the ground
