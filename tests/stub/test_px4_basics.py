"""Auto-disarm timing, the takeoff minimum, HEARTBEAT base_mode flags and the parameter table."""

from __future__ import annotations

import pytest

from sitl_stub.vehicle.param_table import PX4_PARAMS, ParamType
from sitl_stub.wire.messages import HeartbeatOut, ParamRequestList, ParamRequestRead, ParamValue
from sitl_stub.wire.modes import Cmd, FlightMode, LandedState, MavResult
from sitl_stub.wire.stream_messages import ManualControlIn
from tests.stub.harness import ORIGIN, Harness

ACCEPTED = int(MavResult.ACCEPTED)


def last_heartbeat(h: Harness) -> HeartbeatOut:
    beats = [s.msg for s in h.sent if isinstance(s.msg, HeartbeatOut)]
    assert beats
    return beats[-1]


def test_preflight_auto_disarm_counts_from_each_arming() -> None:
    h = Harness()
    assert h.arm() == ACCEPTED
    h.run(10.5)
    assert not h.truth.armed  # COM_DISARM_PRFLT 10 s
    assert h.arm() == ACCEPTED
    h.run(5.0)
    assert h.truth.armed  # the timer restarted at the second arming (it used to disarm at once)
    h.run(5.5)
    assert not h.truth.armed


def test_arm_after_a_landing_auto_disarm_stays_armed_long_enough_to_take_off() -> None:
    h = Harness()
    h.takeoff_to(3.0)
    assert h.command(Cmd.NAV_LAND) == ACCEPTED
    h.run_until(lambda: not h.truth.armed, 30)
    assert h.arm() == ACCEPTED
    h.run(3.0)
    assert h.truth.armed
    assert h.command(Cmd.NAV_TAKEOFF) == ACCEPTED
    h.run_until(lambda: h.truth.mode == FlightMode.HOLD, 20)
    assert h.truth.landed_state == LandedState.IN_AIR


def test_takeoff_below_minimum_is_raised_to_mis_takeoff_alt() -> None:
    h = Harness()
    h.vehicle.params.set("MIS_TAKEOFF_ALT", 5.0)
    assert h.arm() == ACCEPTED
    # p7 is AMSL: 1 m above the ground is below the 5 m minimum.
    assert h.command(Cmd.NAV_TAKEOFF, 0, 0, 0, 0, ORIGIN.lat_deg, ORIGIN.lon_deg, ORIGIN.alt_amsl_m + 1.0) == ACCEPTED
    assert "Using minimum takeoff altitude: 5.00 m" in h.texts()
    h.run_until(lambda: h.truth.mode == FlightMode.HOLD, 20)
    h.run(2.0)
    assert h.truth.relative_alt_m == pytest.approx(5.0, abs=0.05)


def test_takeoff_above_minimum_keeps_the_requested_altitude() -> None:
    h = Harness()
    assert h.arm() == ACCEPTED
    assert h.command(Cmd.NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, ORIGIN.alt_amsl_m + 8.0) == ACCEPTED
    h.run_until(lambda: h.truth.mode == FlightMode.HOLD, 20)
    h.run(2.0)
    assert h.truth.relative_alt_m == pytest.approx(8.0, abs=0.05)


@pytest.mark.parametrize(
    ("main", "sub", "flags"),
    [(4, 3, 4 | 8 | 16), (3, 0, 64 | 16 | 8), (2, 0, 64 | 16)],
)
def test_heartbeat_base_mode_flags_follow_the_mode(main: int, sub: int, flags: int) -> None:
    h = Harness()
    h.sticks = ManualControlIn(0, 0, 0, 500, 0)  # POSCTL / ALTCTL arm only with manual control
    assert h.command(Cmd.DO_SET_MODE, 1, main, sub) == ACCEPTED
    h.run(1.1)
    assert last_heartbeat(h).base_mode == 1 | flags
    h.arm()
    h.run(0.1)
    assert last_heartbeat(h).base_mode == 1 | flags | 128


def test_auto_modes_report_auto_guided_stabilize() -> None:
    h = Harness()
    h.takeoff_to(3.0)
    assert last_heartbeat(h).base_mode == 1 | 4 | 8 | 16 | 128  # AUTO.LOITER armed: 157, as PX4 sends


def test_param_table_is_px4_sized_with_px4_defaults() -> None:
    h = Harness()
    names = [p.name for p in PX4_PARAMS]
    assert len(names) == len(set(names)) > 1000
    for prefix in ("SYS_", "COM_", "NAV_", "GF_", "RTL_", "MPC_", "MIS_", "BAT"):
        assert sum(n.startswith(prefix) for n in names) >= 2, prefix
    p = h.vehicle.params
    assert p["SYS_AUTOSTART"] == 4001  # gz_x500, PX4 SITL's multicopter (test_param_defaults pins the rest)
    assert p["GF_ACTION"] == 2 and p["GF_MAX_HOR_DIST"] == 0.0
    assert p["NAV_ACC_RAD"] == 2.0 and p["COM_OF_LOSS_T"] == 1.0 and p["RTL_DESCEND_ALT"] == 10.0
    h.deliver(ParamRequestList(1, 1))
    h.run(2.0)  # paced: a batch a tick
    values = [s.msg for s in h.sent if isinstance(s.msg, ParamValue)]
    assert [v.param_id for v in values] == names
    assert {v.param_count for v in values} == {len(names)}
    (gf,) = [s.msg for s in h.deliver(ParamRequestRead(1, 1, "GF_ACTION", -1)) if isinstance(s.msg, ParamValue)]
    assert gf.param_type == int(ParamType.INT32)


def test_every_default_lies_in_its_range() -> None:
    for definition in PX4_PARAMS:
        assert definition.min_value <= definition.default <= definition.max_value, definition.name
        assert len(definition.name) <= 16
