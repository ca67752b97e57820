"""The plugin as a user meets it: test files in a fresh directory, run by a pytest of their own
(pytester), the plugin found through its pytest11 entry point (setup_plugin.py)."""

from __future__ import annotations

import pytest

from tests.plugin.setup_plugin import entry_points, install_entry_point, readme_example


@pytest.fixture
def project(pytester: pytest.Pytester, monkeypatch: pytest.MonkeyPatch) -> pytest.Pytester:
    """A fresh project directory that sees the plugin the way an installed swarmctl shows it."""
    install_entry_point(pytester, monkeypatch)
    return pytester


def test_the_entry_point_is_named_sitl_stub_and_is_the_plugin_module() -> None:
    assert entry_points() == {"sitl_stub": "sitl_stub.pytest_plugin"}


def test_the_readme_example_passes(project: pytest.Pytester) -> None:
    project.makepyfile(test_readme=readme_example())
    result = project.runpytest("-q")
    result.assert_outcomes(passed=1)


SYNC_PYMAVLINK = """
from pymavlink import mavutil
from sitl_stub import FlightMode, LandedState


def test_sync_pymavlink_client_flies_and_sees_a_battery_failsafe(px4_stub):
    stub = px4_stub(speed_factor=10, params={"COM_LOW_BAT_ACT": 2})
    gcs = mavutil.mavlink_connection(f"udpin:0.0.0.0:{stub.ports[0]}", source_system=255)
    try:
        assert gcs.wait_heartbeat(timeout=10) is not None and gcs.target_system == 1
        gcs.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
        assert ack is not None and ack.result == 0
        gcs.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 0)
        stub.clock.wait_until(lambda: stub.state(1).landed_state == LandedState.IN_AIR, timeout_s=60)
        before_s = stub.clock.now_s()
        stub.clock.wait(3.0)
        assert stub.clock.now_s() - before_s >= 3.0
        stub.inject(1, "battery", percent=5)
        assert stub.state(1).battery_percent <= 5.0
        stub.clock.wait_until(lambda: stub.state(1).mode == FlightMode.LAND, timeout_s=60, what="land at critical")
        stub.clock.wait_until(lambda: not stub.state(1).armed, timeout_s=120, what="landed and disarmed")
    finally:
        gcs.close()
"""


def test_a_sync_test_with_a_pymavlink_client(project: pytest.Pytester) -> None:
    project.makepyfile(test_sync=SYNC_PYMAVLINK)
    result = project.runpytest("-q")
    result.assert_outcomes(passed=1)


ASYNC_FAULTS = """
import pytest
from sitl_stub import FlightMode


@pytest.mark.asyncio
async def test_scheduled_and_injected_faults_in_an_async_test(px4_stub):
    stub = px4_stub(count=2, speed_factor=10, faults=[{"sysid": 2, "at_s": 20, "kind": "crash"}])
    assert stub.sysids == [1, 2] and len(set(stub.urls)) == 2
    assert not stub.state(2).crashed
    await stub.clock.sleep(5)
    assert stub.clock.now_s() >= 5 and not stub.state(2).crashed
    took_s = await stub.clock.until(lambda: stub.state(2).crashed, timeout_s=60, what="scheduled crash")
    assert stub.clock.now_s() >= 20 and took_s >= 0
    stub.inject(1, "gps_loss", duration_s=30)
    assert stub.call(lambda fleet: fleet.vehicle(1).faults.gps_lost(fleet.clock.sim_s()))
    await stub.clock.until(lambda: not stub.call(lambda f: f.vehicle(1).faults.gps_lost(f.clock.sim_s())), 60)
    assert stub.state(1).mode == FlightMode.HOLD and not stub.state(1).crashed


@pytest.mark.asyncio
async def test_a_timeout_names_what_was_awaited(px4_stub):
    stub = px4_stub(speed_factor=20)
    with pytest.raises(AssertionError, match="within 2 simulated s .* the vehicle flies by itself"):
        await stub.clock.until(lambda: stub.state(1).armed, timeout_s=2, what="the vehicle flies by itself")
"""


def test_async_tests_schedule_and_inject_faults(project: pytest.Pytester) -> None:
    project.makepyfile(test_async=ASYNC_FAULTS)
    result = project.runpytest("-q")
    result.assert_outcomes(passed=2)


CRASHING_VEHICLE = """
import socket


def boom(*args):
    raise RuntimeError("vehicle code exploded")


def test_tick_raises(px4_stub):
    stub = px4_stub()
    stub.call(lambda fleet: setattr(fleet.vehicle(1), "tick", boom))
    stub.clock.wait(1.0)


def test_datagram_handler_raises(px4_stub):
    stub = px4_stub()
    stub.call(lambda fleet: setattr(fleet.vehicle(1), "on_datagram", boom))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.sendto(b"anything", stub.local_address(1))
    stub.clock.wait(1.0)


def test_ticker_dies(px4_stub):
    stub = px4_stub()
    stub.call(lambda fleet: setattr(fleet, "_apply_due_faults", boom))
    stub.clock.wait_until(lambda: not stub.call(lambda fleet: fleet.running), timeout_s=10)


def test_healthy(px4_stub):
    stub = px4_stub()
    stub.clock.wait(1.0)
"""


def test_teardown_fails_the_test_whose_vehicle_code_raised(project: pytest.Pytester) -> None:
    project.makepyfile(test_crash=CRASHING_VEHICLE)
    result = project.runpytest("-q", "-rE")
    result.assert_outcomes(passed=4, errors=3)
    result.stdout.fnmatch_lines(
        [
            "*ERROR at teardown of test_tick_raises*",
            "*vehicle 1 tick failed*",
            "*RuntimeError: vehicle code exploded*",
            "*ERROR at teardown of test_datagram_handler_raises*",
            "*vehicle 1 failed on a datagram*",
            "*ERROR at teardown of test_ticker_dies*",
            "*the fleet's ticker stopped*",
            "*stopping the fleet raised RuntimeError('vehicle code exploded')*",
        ]
    )
    assert "ERROR at teardown of test_healthy" not in result.stdout.str()


USES_FIXTURE = """
def test_uses_the_fixture(px4_stub):
    assert px4_stub().sysids == [1]
"""


def test_no_sitl_stub_turns_the_plugin_off(project: pytest.Pytester) -> None:
    project.makepyfile(test_uses=USES_FIXTURE)
    project.runpytest("-q").assert_outcomes(passed=1)
    off = project.runpytest("-q", "-p", "no:sitl_stub")
    off.assert_outcomes(errors=1)
    off.stdout.fnmatch_lines(["*fixture 'px4_stub' not found*"])


PARALLEL = """
import socket
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink


@pytest.mark.parametrize("run", range(8))
def test_each_vehicle_talks_only_to_its_own_port(px4_stub, run):
    stub = px4_stub(count=3, speed_factor=5)
    listeners = []
    for port in stub.ports:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(("0.0.0.0", port))  # no SO_REUSEADDR: fails if anyone else listens here
        sock.settimeout(5.0)
        listeners.append(sock)
    try:
        for sysid, sock in zip(stub.sysids, listeners):
            parser = mavlink.MAVLink(None)
            senders = set()
            end_s = time.monotonic() + 1.5
            while time.monotonic() < end_s:
                for msg in parser.parse_buffer(sock.recv(4096)) or []:
                    senders.add(msg.get_srcSystem())
            assert senders == {sysid}
    finally:
        for sock in listeners:
            sock.close()
"""


def test_parallel_xdist_workers_never_share_a_port(project: pytest.Pytester) -> None:
    pytest.importorskip("xdist")
    project.makepyfile(test_parallel=PARALLEL)
    result = project.runpytest_subprocess("-n", "2", timeout=240)
    result.assert_outcomes(passed=8)
    result.stdout.fnmatch_lines(["*2 workers*"])
