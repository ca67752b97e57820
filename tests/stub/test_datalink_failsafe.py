"""Data-link-loss failsafe as PX4's failsafe framework runs it (fake clock)."""

from __future__ import annotations

import pytest

from sitl_stub.wire.modes import Cmd, FlightMode, MavResult
from sitl_stub.wire.stream_messages import ManualControlIn
from tests.stub.harness import Harness


def lose_link(h: Harness, nav_dll_act: int, **params: float) -> None:
    h.vehicle.params.set("NAV_DLL_ACT", nav_dll_act)
    for name, value in params.items():
        h.vehicle.params.set(name, value)
    h.takeoff_to(8.0)
    h.gcs_heartbeats = False
    h.run_until(lambda: h.truth.gcs_link_lost, 12.0)


@pytest.mark.parametrize(("action", "armed"), [(5, False), (6, False)])
def test_terminate_and_disarm_act_at_once(action: int, armed: bool) -> None:
    h = Harness()
    lose_link(h, action)
    h.run(0.1)
    assert h.truth.armed is armed  # no COM_FAIL_ACT_T hold for Terminate / Disarm


def test_value_4_is_no_action_and_hold_is_not_delayed() -> None:
    h = Harness()
    lose_link(h, 4)
    h.run(7.0)
    assert h.truth.mode == FlightMode.HOLD and h.truth.armed
    assert not any(t.startswith("Failsafe activated") for t in h.texts())
    h2 = Harness()
    h2.reposition(0, 0, 0)
    lose_link(h2, 1)
    assert "Failsafe activated" in h2.texts()


def test_return_holds_for_com_fail_act_t_and_still_returns_after_regain() -> None:
    h = Harness()
    lose_link(h, 2)
    assert h.truth.mode == FlightMode.HOLD
    assert "Failsafe activated: entering Hold for 5 seconds" in h.texts()
    h.gcs_heartbeats = True
    h.run(1.0)
    assert not h.truth.gcs_link_lost
    # ClearCondition::OnModeChangeOrDisarm: regaining the link does not cancel the action.
    h.run(4.5)
    assert h.truth.mode == FlightMode.RTL


def test_a_mode_change_during_the_hold_cancels_the_action() -> None:
    h = Harness()
    lose_link(h, 3)
    h.sticks = ManualControlIn(0, 0, 0, 500, 0)  # centred: POSCTL needs manual control when armed
    h.run(0.1)
    assert h.command(Cmd.DO_SET_MODE, 129, 3, 0) == 0  # POSCTL
    h.run(7.0)
    assert h.truth.mode == FlightMode.POSCTL


def test_ignored_in_land_and_in_excepted_modes() -> None:
    h = Harness()
    h.vehicle.params.set("NAV_DLL_ACT", 2)
    h.takeoff_to(30.0)
    assert h.command(Cmd.NAV_LAND) == 0
    h.gcs_heartbeats = False
    h.run_until(lambda: h.truth.gcs_link_lost, 12.0)
    h.run(6.0)
    assert h.truth.mode == FlightMode.LAND
    h2 = Harness()
    lose_link(h2, 2, COM_DLL_EXCEPT=2)  # bit 1: auto modes (the vehicle holds in AUTO.LOITER)
    h2.run(7.0)
    assert h2.truth.mode == FlightMode.HOLD


def test_com_fail_act_t_zero_returns_at_once() -> None:
    h = Harness()
    lose_link(h, 2, COM_FAIL_ACT_T=0.0)
    h.run(0.1)
    assert h.truth.mode == FlightMode.RTL
    assert "Failsafe activated" in h.texts()


# ----- on the ground (PX4 failsafe.cpp ignores the loss only when disarmed) ---------------------


def lose_link_on_ground(h: Harness, nav_dll_act: int, armed: bool) -> None:
    h.vehicle.params.set("NAV_DLL_ACT", nav_dll_act)
    h.vehicle.params.set("COM_DL_LOSS_T", 5)
    h.vehicle.params.set("COM_DISARM_PRFLT", 60.0)  # keep it armed on the ground for the test
    h.run(1.0)
    if armed:
        assert h.arm() == 0
    h.gcs_heartbeats = False
    h.run_until(lambda: h.truth.gcs_link_lost, 8.0)


def test_armed_on_the_ground_return_holds_then_switches_to_rtl_without_climbing() -> None:
    h = Harness()
    lose_link_on_ground(h, 2, armed=True)
    assert h.truth.mode == FlightMode.HOLD and h.truth.armed
    assert "Failsafe activated: entering Hold for 5 seconds" in h.texts()
    h.run(5.5)
    t = h.truth
    assert t.mode == FlightMode.RTL and t.armed and t.relative_alt_m == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize(("action", "mode"), [(1, FlightMode.HOLD), (3, FlightMode.LAND)])
def test_armed_on_the_ground_hold_and_land_take_the_mode_and_stay_put(action: int, mode: FlightMode) -> None:
    h = Harness()
    lose_link_on_ground(h, action, armed=True)
    h.run(6.0)
    t = h.truth
    assert t.mode == mode and t.armed and t.relative_alt_m == pytest.approx(0.0, abs=1e-6)
    assert any(text.startswith("Failsafe activated") for text in h.texts())


def test_armed_on_the_ground_disarm_acts_at_once() -> None:
    h = Harness()
    lose_link_on_ground(h, 6, armed=True)
    h.run(0.1)
    assert not h.truth.armed


def test_disarmed_nothing_happens_but_arming_is_refused_until_the_link_returns() -> None:
    h = Harness()
    lose_link_on_ground(h, 2, armed=False)
    h.run(6.0)
    assert h.truth.mode == FlightMode.HOLD and not h.truth.armed
    assert not any(text.startswith("Failsafe activated") for text in h.texts())
    assert h.arm() == MavResult.DENIED  # rcAndDataLinkCheck.cpp
    assert "Preflight Fail: No connection to the ground control station" in h.texts()
    h.gcs_heartbeats = True
    h.run(1.5)
    assert not h.truth.gcs_link_lost and h.arm() == 0


def test_forced_arming_with_the_link_lost_triggers_the_action_at_once() -> None:
    h = Harness()
    lose_link_on_ground(h, 6, armed=False)
    assert h.command(Cmd.COMPONENT_ARM_DISARM, 1, 21196) == 0
    h.run(0.1)
    assert not h.truth.armed  # NAV_DLL_ACT 6: disarmed again on the first armed update


def test_without_manual_control_checks_and_nav_dll_act_off_a_lost_link_does_not_block_arming() -> None:
    h = Harness()
    h.vehicle.params.set("COM_RC_IN_MODE", 4)  # manual control disabled: no RC check
    lose_link_on_ground(h, 0, armed=False)
    assert h.arm() == 0
    h2 = Harness()
    lose_link_on_ground(h2, 0, armed=False)  # COM_RC_IN_MODE 1 (SITL): no joystick counts as lost
    assert h2.arm() == MavResult.DENIED
