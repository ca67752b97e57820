"""The vehicle's brain without sockets: commands, modes, landed states, failsafes (fake clock)."""

from __future__ import annotations

import math

import pytest

from sitl_stub.faults import Fault, FaultKind
from sitl_stub.vehicle.params import ParamType
from sitl_stub.wire.messages import Command, HeartbeatOut, ParamSet
from sitl_stub.wire.modes import Cmd, FlightMode, LandedState, MavResult
from tests.stub.harness import NAN, Harness

ACCEPTED, DENIED, UNSUPPORTED = int(MavResult.ACCEPTED), int(MavResult.DENIED), int(MavResult.UNSUPPORTED)


def set_mode(h: Harness, main: int, sub: int) -> int | None:
    return h.command(Cmd.DO_SET_MODE, 129, main, sub)


def test_boots_disarmed_on_ground_in_hold() -> None:
    h = Harness()
    h.run(1.0)
    t = h.truth
    assert (t.mode, t.armed, t.landed_state) == (FlightMode.HOLD, False, LandedState.ON_GROUND)
    heartbeats = [s.msg for s in h.sent if isinstance(s.msg, HeartbeatOut)]
    assert heartbeats and heartbeats[-1].custom_mode == 50593792 and heartbeats[-1].base_mode & 1


def test_takeoff_denied_while_disarmed_then_climbs_to_mis_takeoff_alt() -> None:
    h = Harness()
    assert h.command(Cmd.NAV_TAKEOFF) == DENIED
    assert h.arm() == ACCEPTED
    assert h.command(Cmd.NAV_TAKEOFF) == ACCEPTED
    h.run(0.5)
    assert h.truth.landed_state == LandedState.TAKEOFF
    took_s = h.run_until(lambda: h.truth.mode == FlightMode.HOLD, 10)
    h.run(3.0)
    assert h.truth.relative_alt_m == pytest.approx(2.5, abs=0.01)  # PX4 default MIS_TAKEOFF_ALT
    assert h.truth.landed_state == LandedState.IN_AIR
    assert took_s == pytest.approx(2.5 / 1.5, abs=1.0)  # MPC_TKO_SPEED


def test_disarm_in_air_denied_unless_forced() -> None:
    h = Harness()
    h.takeoff_to(5.0)
    assert h.command(Cmd.COMPONENT_ARM_DISARM, 0) == DENIED
    assert h.truth.armed
    assert h.command(Cmd.COMPONENT_ARM_DISARM, 0, 21196) == ACCEPTED
    assert not h.truth.armed
    h.run_until(lambda: h.truth.landed_state == LandedState.ON_GROUND, 5)  # motors off: it falls


def test_reposition_arrives_and_holds_and_respects_cruise_speed() -> None:
    h = Harness()
    h.takeoff_to(10.0)
    assert h.reposition(30.0, 40.0, 10.0) == ACCEPTED
    top_speed = 0.0
    for _ in range(30 * 25):
        h.run(0.04)
        top_speed = max(top_speed, h.truth.ground_speed_m_s)
    t = h.truth
    assert math.hypot(t.x_m - 40.0, t.y_m - 30.0) < 0.05
    assert top_speed == pytest.approx(5.0, abs=0.05)  # MPC_XY_CRUISE
    h.run(10.0)
    assert math.hypot(h.truth.x_m - t.x_m, h.truth.y_m - t.y_m) < 0.01


def test_reposition_denied_on_ground_and_with_bad_coordinates() -> None:
    h = Harness()
    assert h.reposition(10, 0, 10) == DENIED
    h.takeoff_to(5.0)
    assert h.command(Cmd.DO_REPOSITION, -1, 1, 0, NAN, 123.0, 8.0, 500.0, frame=0) == DENIED
    # All NaN: stay where you are (NaN-safe, not a crash).
    assert h.command(Cmd.DO_REPOSITION, NAN, NAN, NAN, NAN, NAN, NAN, NAN, frame=0) == ACCEPTED


def test_rtl_climbs_returns_lands_and_disarms_at_home() -> None:
    h = Harness()
    h.vehicle.params.set("RTL_RETURN_ALT", 20.0)
    h.takeoff_to(10.0)
    h.reposition(40.0, 0.0, 10.0)
    h.run(20.0)
    assert set_mode(h, 4, 5) == ACCEPTED
    max_alt = 0.0
    states = set()
    while h.truth.armed:
        h.run(0.1)
        max_alt = max(max_alt, h.truth.relative_alt_m)
        states.add(h.truth.landed_state)
        assert h.clock.sim_s() < 200
    t = h.truth
    assert max_alt == pytest.approx(20.0, abs=0.05)
    assert LandedState.LANDING in states
    assert math.hypot(t.x_m, t.y_m) < 0.05 and t.relative_alt_m == 0.0
    assert "Landing detected" in h.texts()


def test_land_descends_with_px4_landing_speeds() -> None:
    h = Harness()
    h.takeoff_to(20.0)
    assert h.command(Cmd.NAV_LAND) == ACCEPTED
    h.run(2.0)
    assert h.truth.landed_state == LandedState.LANDING
    duration_s = h.run_until(lambda: not h.truth.armed, 60)
    # 10 m at 1.5 m/s, 5 m blending to 0.7 m/s, 5 m at 0.7 m/s, then COM_DISARM_LAND 2 s.
    assert 15.0 < duration_s + 2.0 < 30.0


def test_set_mode_rules() -> None:
    h = Harness()
    assert set_mode(h, 4, 5) == DENIED  # RTL on the ground
    assert set_mode(h, 4, 4) == DENIED  # no mission
    assert set_mode(h, 6, 0) == DENIED  # no offboard stream
    assert set_mode(h, 3, 0) == ACCEPTED
    assert h.truth.mode == FlightMode.POSCTL
    assert h.command(Cmd.DO_SET_MODE, NAN, NAN, NAN) == DENIED
    assert h.command(Cmd.DO_SET_MODE, 0, 4, 3) == DENIED  # no custom-mode flag


def test_change_speed_validated() -> None:
    h = Harness()
    assert h.command(Cmd.DO_CHANGE_SPEED, 1, -3.0) == DENIED
    assert h.command(Cmd.DO_CHANGE_SPEED, 1, NAN) == DENIED
    assert h.command(Cmd.DO_CHANGE_SPEED, 1, 50.0) == DENIED  # above MPC_XY_VEL_MAX
    assert h.command(Cmd.DO_CHANGE_SPEED, 1, 8.0) == ACCEPTED
    h.takeoff_to(5.0)
    h.reposition(200.0, 0.0, 5.0)
    h.run(10.0)
    assert h.truth.ground_speed_m_s == pytest.approx(8.0, abs=0.05)


def test_unknown_commands_unsupported_and_nan_safe() -> None:
    h = Harness()
    assert h.command(12345) == UNSUPPORTED
    assert h.command(Cmd.COMPONENT_ARM_DISARM, NAN) == DENIED
    assert h.command(Cmd.COMPONENT_ARM_DISARM, math.inf) == DENIED
    assert h.command(Cmd.SET_MESSAGE_INTERVAL, NAN, NAN) == DENIED
    assert h.command(Cmd.REQUEST_MESSAGE, 1e30) == UNSUPPORTED
    assert not h.truth.armed


def test_other_sysid_and_other_component_ignored() -> None:
    h = Harness()
    assert h.command(Cmd.COMPONENT_ARM_DISARM, 1, target=7) is None
    cmd = Command(1, 100, int(Cmd.COMPONENT_ARM_DISARM), 1, *([NAN] * 6))
    assert h.deliver(cmd) == []
    assert not h.truth.armed
    assert h.command(Cmd.COMPONENT_ARM_DISARM, 1, target=0) == ACCEPTED  # broadcast is for us


def test_retransmitted_command_acts_once() -> None:
    h = Harness()
    calls = []
    real = h.vehicle.commander.handle
    h.vehicle.commander.handle = lambda cmd: calls.append(cmd) or real(cmd)  # type: ignore[method-assign]
    h.arm()
    results = []
    for _ in range(4):  # MAVSDK: 4 identical copies 0.5 s apart
        results.append(h.command(Cmd.NAV_TAKEOFF))
        h.run(0.5)
    assert results == [ACCEPTED] * 4
    assert len([c for c in calls if c.command == Cmd.NAV_TAKEOFF]) == 1
    # A new identical command long after the last copy is a new command.
    h.run(5.0)
    assert h.command(Cmd.NAV_TAKEOFF) == int(MavResult.TEMPORARILY_REJECTED)  # already in the air


def test_arm_disarm_arm_each_act() -> None:
    h = Harness()
    assert h.arm() == ACCEPTED
    assert h.command(Cmd.COMPONENT_ARM_DISARM, 0) == ACCEPTED
    assert h.arm() == ACCEPTED
    assert h.truth.armed


def test_auto_disarm_when_armed_but_never_taking_off() -> None:
    h = Harness()
    h.arm()
    h.run(9.0)
    assert h.truth.armed
    h.run(1.5)
    assert not h.truth.armed  # COM_DISARM_PRFLT = 10 s


def test_data_link_loss_failsafe_holds_then_returns() -> None:
    h = Harness(speed_factor=5.0)
    h.vehicle.params.set("NAV_DLL_ACT", 2)
    h.takeoff_to(10.0)
    h.reposition(50.0, 0.0, 10.0)
    h.run(5.0)
    h.gcs_heartbeats = False
    # COM_DL_LOSS_T is 10 s of wall time, whatever the speed factor (GCS heartbeats are wall-clock).
    h.run(8.5 * 5.0)
    assert not h.truth.gcs_link_lost
    h.run_until(lambda: h.truth.gcs_link_lost, 2.0 * 5.0)
    assert h.truth.mode == FlightMode.HOLD
    assert "Connection to ground station lost" in h.texts()
    h.run(4.0)  # COM_FAIL_ACT_T = 5 s (simulated)
    assert h.truth.mode == FlightMode.HOLD
    h.run(1.5)
    assert h.truth.mode == FlightMode.RTL
    h.gcs_heartbeats = True
    h.run(1.0)
    assert not h.truth.gcs_link_lost and "Data link regained" in h.texts()


def test_data_link_loss_with_nav_dll_act_disabled_only_warns() -> None:
    h = Harness()
    h.vehicle.params.set("NAV_DLL_ACT", 0)  # PX4's definition default (SITL gz_x500: 2, return)
    h.takeoff_to(5.0)
    h.gcs_heartbeats = False
    h.run(20.0)
    assert h.truth.gcs_link_lost and h.truth.mode == FlightMode.HOLD
    assert "Failsafe activated: no connection to ground station" not in h.texts()


@pytest.mark.parametrize(("action", "expect"), [(0, FlightMode.HOLD), (2, FlightMode.LAND), (3, FlightMode.RTL)])
def test_battery_failsafe_per_com_low_bat_act(action: int, expect: FlightMode) -> None:
    h = Harness(battery_endurance_s=100.0)
    h.vehicle.params.set("COM_LOW_BAT_ACT", action)
    h.vehicle.params.set("COM_FAIL_ACT_T", 0.0)
    h.takeoff_to(5.0)
    h.vehicle.battery.set_percent(16.0)
    h.run(2.0)
    assert "Low battery level! Return advised" in h.texts()
    assert h.truth.mode == FlightMode.HOLD
    h.run_until(lambda: h.truth.battery_percent <= 7.0, 20)
    h.run(0.2)
    assert "Critical battery level! Return now" in h.texts()
    assert h.truth.mode == expect


def test_battery_drains_with_time_in_the_air() -> None:
    h = Harness(battery_endurance_s=600.0)
    h.run(60.0)
    assert h.truth.battery_percent == 100.0  # disarmed
    h.takeoff_to(5.0)
    before = h.truth.battery_percent
    h.run(60.0)
    assert before - h.truth.battery_percent == pytest.approx(10.0, abs=0.1)


def test_refuse_commands_nack_and_no_ack() -> None:
    h = Harness()
    h.vehicle.inject(Fault(FaultKind.REFUSE_COMMANDS, 1, at_s=h.clock.sim_s(), duration_s=5.0, mode="nack"))
    assert h.arm() == DENIED
    assert h.command(Cmd.REQUEST_MESSAGE, 242) == ACCEPTED  # link plumbing still answered
    h.run(6.0)
    h.vehicle.inject(Fault(FaultKind.REFUSE_COMMANDS, 1, at_s=h.clock.sim_s(), duration_s=5.0, mode="no_ack"))
    assert h.arm() is None
    h.run(6.0)
    assert h.arm() == ACCEPTED


def test_gps_loss_lands_and_blocks_arming() -> None:
    h = Harness()
    h.takeoff_to(10.0)
    h.vehicle.inject(Fault(FaultKind.GPS_LOSS, 1, at_s=h.clock.sim_s(), duration_s=60.0))
    h.sent.clear()
    h.run(1.0)
    assert h.truth.mode == FlightMode.LAND
    assert not any(type(s.msg).__name__ == "GlobalPositionInt" for s in h.sent)
    h.run_until(lambda: not h.truth.armed, 60)
    assert h.arm() == DENIED


def test_freeze_stops_motion_for_its_duration() -> None:
    h = Harness()
    h.takeoff_to(10.0)
    h.reposition(100.0, 0.0, 10.0)
    h.run(3.0)
    y0 = h.truth.y_m
    h.vehicle.inject(Fault(FaultKind.FREEZE, 1, at_s=h.clock.sim_s(), duration_s=5.0))
    h.run(4.5)
    assert h.truth.y_m == y0
    h.run(2.0)
    assert h.truth.y_m > y0 + 1.0


def test_crash_silences_vehicle_for_good() -> None:
    h = Harness()
    h.takeoff_to(10.0)
    h.vehicle.inject(Fault(FaultKind.CRASH, 1, at_s=h.clock.sim_s()))
    h.sent.clear()
    h.run(5.0)
    assert h.sent == [] and h.truth.crashed and not h.truth.armed
    assert h.vehicle.on_datagram(b"\xfd", ("127.0.0.1", 1)) == []


def test_param_set_echo_and_reject_out_of_range() -> None:
    h = Harness()
    echo = h.deliver(ParamSet(1, 1, "MIS_TAKEOFF_ALT", 12.5, int(ParamType.REAL32)))
    assert echo[0].msg.param_id == "MIS_TAKEOFF_ALT" and echo[0].msg.wire_value == 12.5
    echo = h.deliver(ParamSet(1, 1, "MIS_TAKEOFF_ALT", math.nan, int(ParamType.REAL32)))
    assert echo[0].msg.wire_value == 12.5  # NaN refused, current value echoed
    (error,) = h.deliver(ParamSet(1, 1, "NO_SUCH_PARAM", 1.0, int(ParamType.REAL32)))
    assert error.msg.param_id == "NO_SUCH_PARAM" and error.msg.error == 1  # PARAM_ERROR DOES_NOT_EXIST
