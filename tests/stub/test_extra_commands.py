"""DO_SET_HOME and INJECT_FAILURE as PX4 answers them (fake clock)."""

from __future__ import annotations

import math

from sitl_stub.wire.messages import HomePosition
from sitl_stub.wire.modes import FlightMode, MavResult
from tests.stub.harness import ORIGIN, Harness

NAN = math.nan
DO_SET_HOME = 179
INJECT_FAILURE = 420


def test_set_home_at_a_point_and_rtl_flies_there() -> None:
    h = Harness(speed_factor=4.0)
    h.takeoff_to(10.0)
    lat, lon, _ = ORIGIN.to_global(20.0, 0.0, 0.0)  # 20 m east of the spawn point
    assert h.command(DO_SET_HOME, 0, 0, 0, NAN, lat, lon, ORIGIN.alt_amsl_m) == MavResult.ACCEPTED
    homes = [s.msg for s in h.sent if isinstance(s.msg, HomePosition)]
    assert homes and abs(homes[-1].lon_deg - lon) < 1e-7  # sent at once, not at the next 0.5 Hz slot
    assert abs(h.truth.home_lon_deg - lon) < 1e-7 and abs(h.truth.home_alt_amsl_m - ORIGIN.alt_amsl_m) < 1e-6
    assert h.command(20) == MavResult.ACCEPTED  # NAV_RETURN_TO_LAUNCH
    h.run_until(lambda: not h.truth.armed, 120.0)
    assert abs(h.truth.x_m - 20.0) < 0.6 and abs(h.truth.y_m) < 0.6


def test_set_home_here_and_bad_coordinates() -> None:
    h = Harness(speed_factor=4.0)
    h.takeoff_to(5.0)
    h.reposition(10.0, 0.0, 5.0)
    h.run(10.0)
    assert h.command(DO_SET_HOME, 1) == MavResult.ACCEPTED
    assert abs(h.truth.home_lat_deg - h.truth.lat_deg) < 1e-9
    assert abs(h.truth.home_alt_amsl_m - h.truth.alt_amsl_m) < 1e-6
    lat, lon, _ = ORIGIN.to_global(0.0, 5.0, 0.0)
    # The altitude is AMSL whatever the frame (MAVSDK sends GLOBAL_RELATIVE_ALT_INT, PX4 reads none).
    assert h.command(DO_SET_HOME, 0, 0, 0, NAN, lat, lon, 490.0, frame=6) == MavResult.ACCEPTED
    assert abs(h.truth.home_alt_amsl_m - 490.0) < 1e-6
    assert h.command(DO_SET_HOME, 0, 0, 0, NAN, NAN, 8.5, 488.0) == MavResult.DENIED
    assert h.command(DO_SET_HOME, 0, 0, 0, NAN, 47.39, 8.5, NAN) == MavResult.DENIED


def test_inject_failure_needs_sys_failure_en() -> None:
    h = Harness()
    h.vehicle.params.set("SYS_FAILURE_EN", 0)  # PX4's definition default (SITL's rcS: 1)
    assert h.command(INJECT_FAILURE, 4, 1, 0) == MavResult.DENIED
    assert h.vehicle.faults.history == []


def test_gps_off_then_ok() -> None:
    h = Harness(speed_factor=2.0)
    h.vehicle.params.set("SYS_FAILURE_EN", 1)
    h.takeoff_to(10.0)
    assert h.command(INJECT_FAILURE, 4, 1, 0) == MavResult.ACCEPTED
    h.run(0.5)
    assert h.truth.mode == FlightMode.LAND  # the stub's GPS-loss reaction, as for a gps_loss fault
    assert h.command(INJECT_FAILURE, 4, 0, 0) == MavResult.ACCEPTED
    assert not h.vehicle.faults.gps_lost(h.clock.sim_s())


def test_motor_off_falls_and_disarms_on_the_ground() -> None:
    h = Harness(speed_factor=2.0)
    h.vehicle.params.set("SYS_FAILURE_EN", 1)
    h.takeoff_to(10.0)
    assert h.command(INJECT_FAILURE, 101, 1, 0) == MavResult.ACCEPTED
    fell_s = h.run_until(lambda: h.truth.relative_alt_m == 0.0, 5.0)
    assert fell_s < 2.0  # free fall from 10 m: 1.4 s
    h.run_until(lambda: not h.truth.armed, 10.0)
    assert not h.truth.crashed  # it still talks


def test_mavlink_signal_off_silences_the_vehicle() -> None:
    h = Harness()
    h.vehicle.params.set("SYS_FAILURE_EN", 1)
    assert h.command(INJECT_FAILURE, 105, 1, 0) == MavResult.ACCEPTED  # (decided before the downlink filter)
    assert h.vehicle.faults.downlink_lost(h.clock.sim_s()) and not h.vehicle.faults.uplink_lost(h.clock.sim_s())
    h.sent.clear()
    h.run(2.0)
    assert h.sent == []


def test_unmodelled_failures_are_unsupported() -> None:
    h = Harness()
    h.vehicle.params.set("SYS_FAILURE_EN", 1)
    assert h.command(INJECT_FAILURE, 0, 1, 0) == MavResult.UNSUPPORTED  # gyro
    assert h.command(INJECT_FAILURE, 4, 2, 0) == MavResult.UNSUPPORTED  # GPS stuck
    assert h.command(INJECT_FAILURE, 100, 1, 0) == MavResult.UNSUPPORTED  # battery


def test_rtl_text_gives_the_return_altitude_amsl_as_px4s_rtl_direct() -> None:
    h = Harness(speed_factor=4.0)
    h.takeoff_to(10.0)
    assert h.command(20) == MavResult.ACCEPTED
    # RTL_RETURN_ALT 30 above a home at 488 m AMSL
    assert "RTL: start return at 518 m (30 m above destination)" in h.texts()


def test_no_home_and_no_home_position_until_the_first_gps_fix() -> None:
    # PX4 sets home on its first valid global position and streams HOME_POSITION only once it
    # has one (streams/HOME_POSITION.hpp: valid_hpos); asked for it before, it answers DENIED
    from sitl_stub.faults import Fault, FaultKind

    h = Harness(speed_factor=10.0)
    h.vehicle.inject(Fault(FaultKind.GPS_LOSS, sysid=1, at_s=0.0, duration_s=30.0))
    h.run(20.0)
    assert not [s for s in h.sent if isinstance(s.msg, HomePosition)]
    assert h.command(512, 242) == MavResult.DENIED  # REQUEST_MESSAGE HOME_POSITION
    h.run(40.0)  # the fix is back at 30 s; the stream's 0.5 Hz is of wall time (20 s here)
    homes = [s.msg for s in h.sent if isinstance(s.msg, HomePosition)]
    assert homes and abs(homes[-1].lat_deg - ORIGIN.lat_deg) < 1e-6  # where it stands: the spawn point
    assert h.command(512, 242) == MavResult.ACCEPTED
    assert isinstance(h.sent[-1].msg, HomePosition)


def test_a_vehicle_with_a_fix_from_the_start_streams_its_home_at_once() -> None:
    h = Harness(speed_factor=10.0)
    h.run(3.0)
    assert [s for s in h.sent if isinstance(s.msg, HomePosition)]
    assert h.command(512, 242) == MavResult.ACCEPTED
