"""MANUAL_CONTROL decoded and flown in POSCTL / ALTCTL as PX4's flight tasks read sticks; the
manual modes refused where PX4 refuses them, and manual-control loss (fake clock)."""

from __future__ import annotations

import math

import pytest

from sitl_stub.vehicle.manual_control import Sticks, decode_sticks, expo_deadzone, stick_velocity
from sitl_stub.vehicle.params import ParamStore
from sitl_stub.wire.codec import Codec
from sitl_stub.wire.modes import Cmd, FlightMode, MavResult
from sitl_stub.wire.stream_messages import ManualControlIn
from tests.stub.harness import Harness

CENTRED = ManualControlIn(0, 0, 0, 500, 0)


def sticks(forward: int = 0, right: int = 0, throttle: int = 500, yaw: int = 0) -> ManualControlIn:
    return ManualControlIn(0, forward, right, throttle, yaw)


def posctl(h: Harness) -> int | None:
    return h.command(Cmd.DO_SET_MODE, 129, 3, 0)


def test_decoded_from_the_wire_as_px4_scales_it() -> None:
    from pymavlink.dialects.v20 import common as mavlink

    sender = mavlink.MAVLink(None, srcSystem=245, srcComponent=190)
    frame = sender.manual_control_encode(1, 500, -250, 1000, 32767, 0).pack(sender)
    (received,) = Codec(1).decode_datagram(bytes(frame))
    msg = received.msg
    assert isinstance(msg, ManualControlIn)
    s = decode_sticks(msg)
    # x forward, y right, z [0, 1000] -> throttle [-1, 1], r INT16_MAX = invalid (centred)
    assert (s.pitch, s.roll, s.throttle, s.yaw) == (0.5, -0.25, 1.0, 0.0)


def test_expo_deadzone_is_px4s() -> None:
    assert expo_deadzone(0.05, 0.6, 0.1) == 0.0
    assert expo_deadzone(1.0, 0.6, 0.1) == pytest.approx(1.0)
    x = (0.55 - 0.1) / 0.9
    assert expo_deadzone(0.55, 0.6, 0.1) == pytest.approx(0.4 * x + 0.6 * x**3)
    assert expo_deadzone(-0.55, 0.6, 0.1) == pytest.approx(-(0.4 * x + 0.6 * x**3))


def test_full_sticks_ask_for_the_manual_limits_in_the_body_frame() -> None:
    p = ParamStore({})
    (east, north, up), rate = stick_velocity(Sticks(1.0, 0.0, 1.0, 1.0), math.pi / 2, p)
    assert east == pytest.approx(p["MPC_VEL_MANUAL"]) and abs(north) < 1e-9  # nose east: forward is east
    assert up == pytest.approx(p["MPC_Z_VEL_MAX_UP"])
    assert rate == pytest.approx(math.radians(p["MPC_MAN_Y_MAX"]))
    (_, _, down), _ = stick_velocity(Sticks(0.0, 0.0, 0.0, -1.0), 0.0, p)
    assert down == pytest.approx(-p["MPC_Z_VEL_MAX_DN"])


def test_armed_without_sticks_posctl_is_temporarily_rejected_with_px4s_text() -> None:
    h = Harness()
    h.takeoff_to(5.0)
    assert posctl(h) == MavResult.TEMPORARILY_REJECTED
    assert "Switching to Position is currently not available" in h.texts()
    assert h.truth.mode == FlightMode.HOLD
    h.sticks = CENTRED
    h.run(0.2)
    assert posctl(h) == MavResult.ACCEPTED


def test_disarmed_the_switch_is_allowed_but_arming_needs_sticks() -> None:
    h = Harness()
    assert posctl(h) == MavResult.ACCEPTED
    assert h.arm() == MavResult.DENIED
    assert "Arming denied: No manual control input" in h.texts()
    h.sticks = CENTRED
    h.run(0.2)
    assert h.arm() == MavResult.ACCEPTED


def test_manual_mode_is_refused_not_accepted_and_ignored() -> None:
    h = Harness()
    h.sticks = CENTRED
    h.run(0.2)
    assert h.command(Cmd.DO_SET_MODE, 129, 1, 0) == MavResult.TEMPORARILY_REJECTED
    assert h.truth.mode == FlightMode.HOLD


def test_posctl_flies_the_sticks_climb_forward_turn_and_hold() -> None:
    h = Harness(speed_factor=4.0)
    h.sticks = CENTRED
    h.run(0.2)
    assert posctl(h) == 0 and h.arm() == 0
    h.sticks = sticks(throttle=1000)  # full up: MPC_Z_VEL_MAX_UP 3 m/s
    h.run(4.0)
    assert 8.0 < h.truth.relative_alt_m < 12.5
    h.sticks = CENTRED
    h.run(2.0)
    alt_m = h.truth.relative_alt_m
    h.sticks = sticks(forward=1000)  # full forward, nose north: MPC_VEL_MANUAL 10 m/s north
    h.run(6.0)
    s = h.vehicle.kin.state
    assert abs(s.vy_m_s - 10.0) < 0.2 and abs(s.vx_m_s) < 0.1 and abs(h.truth.relative_alt_m - alt_m) < 0.1
    h.sticks = CENTRED
    h.run(6.0)
    held = (h.truth.x_m, h.truth.y_m)
    h.run(3.0)
    assert math.hypot(h.truth.x_m - held[0], h.truth.y_m - held[1]) < 0.01  # centred: it stops and holds
    h.sticks = sticks(yaw=1000)
    start_s = h.clock.sim_s()
    h.run(1.0)
    rate_deg_s = h.truth.yaw_deg / (h.clock.sim_s() - start_s)
    assert abs(rate_deg_s - 150.0) < 5.0  # MPC_MAN_Y_MAX, clockwise
    assert h.truth.mode == FlightMode.POSCTL


def test_throttle_down_lands_and_auto_disarms() -> None:
    h = Harness(speed_factor=4.0)
    h.sticks = CENTRED
    h.run(0.2)
    assert posctl(h) == 0 and h.arm() == 0
    h.sticks = sticks(throttle=1000)
    h.run(2.0)
    h.sticks = sticks(throttle=0)
    h.run_until(lambda: not h.truth.armed, 30.0)
    assert h.truth.relative_alt_m == 0.0


def test_manual_control_loss_in_posctl_is_nav_rcl_act() -> None:
    h = Harness(speed_factor=2.0)
    h.vehicle.params.set("COM_FAIL_ACT_T", 0.0)
    h.takeoff_to(10.0)
    h.sticks = CENTRED
    h.run(0.2)
    assert posctl(h) == 0
    h.sticks = None
    h.run(1.2)  # COM_RC_LOSS_T 0.5 wall s
    assert "Manual control lost" in h.texts()
    assert h.truth.mode == FlightMode.RTL  # NAV_RCL_ACT 2: Return


def test_rc_in_mode_0_ignores_mavlink_sticks() -> None:
    h = Harness()
    h.vehicle.params.set("COM_RC_IN_MODE", 0)
    h.sticks = CENTRED
    h.run(0.2)
    assert posctl(h) == 0
    assert h.arm() == MavResult.DENIED
