"""OFFBOARD rules on a fake clock: when the mode may run, flying setpoints, loss fallback (PX4)."""

from __future__ import annotations

import math

from sitl_stub.vehicle.failsafe import Reaction
from sitl_stub.vehicle.offboard import offboard_loss_reaction
from sitl_stub.wire.modes import Cmd, FlightMode
from sitl_stub.wire.stream_messages import SetPositionTargetLocalNed
from tests.stub.harness import Harness

NAN = math.nan
POSITION_YAW = 0b0000_1001_1111_1000  # MAVSDK set_position_ned: ignore velocity, acceleration, yaw rate
VELOCITY_YAW = 0b0000_1001_1100_0111  # MAVSDK set_velocity_ned: ignore position, acceleration, yaw rate


def position_ned(north_m: float, east_m: float, down_m: float, yaw_deg: float = 0.0) -> SetPositionTargetLocalNed:
    return SetPositionTargetLocalNed(0, 1, 1, 1, POSITION_YAW, north_m, east_m, down_m, NAN, NAN, NAN,
                                     math.radians(yaw_deg), NAN)


def velocity_ned(vn: float, ve: float, vd: float, frame: int = 1) -> SetPositionTargetLocalNed:
    return SetPositionTargetLocalNed(0, 1, 1, frame, VELOCITY_YAW, NAN, NAN, NAN, vn, ve, vd, 0.0, NAN)


def stream(h: Harness, sp: SetPositionTargetLocalNed, wall_s: float, rate_hz: float = 20.0) -> None:
    """Send `sp` at `rate_hz` for `wall_s` wall seconds while time runs."""
    period_s = 1.0 / rate_hz
    for _ in range(max(1, round(wall_s * rate_hz))):
        h.deliver(sp)
        h.run(period_s * h.clock.speed_factor, tick_wall_s=period_s)


def set_offboard(h: Harness) -> int | None:
    return h.command(Cmd.DO_SET_MODE, 129, 6, 0)


def test_offboard_denied_without_a_setpoint_stream() -> None:
    h = Harness()
    assert h.arm() == 0
    assert set_offboard(h) == 2
    h.deliver(position_ned(0, 0, 0))
    h.run(1.2)  # older than COM_OF_LOSS_T (1 s): the signal is lost again
    assert set_offboard(h) == 2
    assert h.truth.mode == FlightMode.HOLD


def test_offboard_allowed_while_setpoints_are_recent_even_disarmed() -> None:
    h = Harness()
    stream(h, position_ned(0, 0, 0), 0.5)
    assert set_offboard(h) == 0  # PX4 lets you switch to OFFBOARD disarmed and arm in it
    assert h.truth.mode == FlightMode.OFFBOARD and not h.truth.armed


def test_offboard_flies_to_a_local_ned_position_from_the_ground() -> None:
    h = Harness(speed_factor=4.0)
    assert h.arm() == 0
    stream(h, position_ned(0, 0, 0), 0.3)
    assert set_offboard(h) == 0
    stream(h, position_ned(10.0, 5.0, -6.0, yaw_deg=90.0), 8.0)
    t = h.truth
    # Local NED: x north, y east, z down, origin at the spawn point (LOCAL_POSITION_NED's frame).
    assert (abs(t.y_m - 10.0), abs(t.x_m - 5.0), abs(t.relative_alt_m - 6.0)) < (0.1, 0.1, 0.1)
    assert abs(h.vehicle.kin.state.yaw_rad - math.pi / 2) < 0.05
    assert t.mode == FlightMode.OFFBOARD


def test_offboard_velocity_setpoints_ned_and_body() -> None:
    h = Harness(speed_factor=4.0)
    h.takeoff_to(5.0)
    stream(h, velocity_ned(0, 0, 0), 0.3)
    assert set_offboard(h) == 0
    stream(h, velocity_ned(2.0, 0.0, 0.0), 2.0)  # 8 simulated s north at 2 m/s
    s = h.vehicle.kin.state
    assert abs(s.vy_m_s - 2.0) < 0.05 and abs(s.vx_m_s) < 0.05 and abs(s.z_m - 5.0) < 0.1
    # BODY_NED (MAVSDK set_velocity_body): forward along the heading; the nose points north here.
    stream(h, velocity_ned(0.0, 1.0, 0.0, frame=8), 1.5)
    assert abs(s.vx_m_s - 1.0) < 0.05 and abs(s.vy_m_s) < 0.05


def test_offboard_loss_falls_back_per_nav_rcl_act_and_resumes() -> None:
    h = Harness(speed_factor=2.0)
    h.takeoff_to(5.0)
    stream(h, position_ned(0, 0, -5.0), 0.5)
    assert set_offboard(h) == 0
    h.run(0.9 * 2.0)
    assert h.truth.mode == FlightMode.OFFBOARD  # within COM_OF_LOSS_T
    h.run(0.3 * 2.0)
    # COM_OBL_RC_ACT 0 (Position mode) needs RC; without it NAV_RCL_ACT (2: Return) decides, at once.
    assert h.truth.mode == FlightMode.RTL
    assert "Failsafe activated: offboard signal lost" in h.texts()
    stream(h, position_ned(0, 0, -5.0), 0.2)
    assert h.truth.mode == FlightMode.OFFBOARD  # the fallback clears with its condition


def test_offboard_loss_land_and_user_takeover_keeps_the_users_mode() -> None:
    h = Harness()
    h.vehicle.params.set("COM_OBL_RC_ACT", 4)
    h.takeoff_to(5.0)
    stream(h, position_ned(0, 0, -5.0), 0.5)
    assert set_offboard(h) == 0
    h.run(1.5)
    assert h.truth.mode == FlightMode.LAND
    assert h.command(Cmd.DO_SET_MODE, 129, 4, 3) == 0  # the user picks HOLD
    stream(h, position_ned(0, 0, -5.0), 0.3)
    assert h.truth.mode == FlightMode.HOLD


def test_offboard_loss_reaction_table() -> None:
    assert offboard_loss_reaction(0, 2) == Reaction.RETURN
    assert offboard_loss_reaction(1, 3) == Reaction.LAND
    assert offboard_loss_reaction(2, 7) == Reaction.NONE  # "Hold mode (no failsafe)"
    assert [offboard_loss_reaction(v, 2) for v in (3, 4, 5, 6, 7)] == [
        Reaction.RETURN, Reaction.LAND, Reaction.HOLD, Reaction.TERMINATE, Reaction.DISARM]
