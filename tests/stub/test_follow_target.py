"""AUTO.FOLLOW_TARGET following FOLLOW_TARGET beacons, simplified from PX4's AutoFollowTarget
task (fake clock)."""

from __future__ import annotations

import math

from sitl_stub.wire.modes import FlightMode, MavResult
from sitl_stub.wire.stream_messages import FollowTargetIn
from tests.stub.harness import ORIGIN, Harness


def beacon(north_m: float, east_m: float, vn: float = 0.0, ve: float = 0.0) -> FollowTargetIn:
    lat, lon, _ = ORIGIN.to_global(east_m, north_m, 0.0)
    return FollowTargetIn(lat, lon, ORIGIN.alt_amsl_m, vn, ve)


def follow(h: Harness) -> int | None:
    return h.command(176, 129, 4, 8)


def test_follows_behind_the_moving_target_at_flw_tgt_dst_and_ht_facing_it() -> None:
    h = Harness(speed_factor=4.0)
    assert follow(h) == MavResult.DENIED  # on the ground
    h.takeoff_to(5.0)
    assert follow(h) == MavResult.ACCEPTED and h.truth.mode == FlightMode.FOLLOW_TARGET
    north_m = 20.0
    for _ in range(60):  # the target walks north at 1 m/s, one beacon a second
        h.deliver(beacon(north_m, 0.0, vn=1.0))
        h.run(1.0 * 4.0, tick_wall_s=0.05)
        north_m += 4.0
    t = h.truth
    # FLW_TGT_FA 180: behind the target's course, FLW_TGT_DST 8 m, FLW_TGT_HT 8 m above home
    assert abs(t.y_m - (north_m - 4.0 - 8.0)) < 1.5 and abs(t.x_m) < 0.5
    assert abs(t.relative_alt_m - 8.0) < 0.3
    assert abs(t.yaw_deg) < 5.0  # nose to the target (north)


def test_without_fresh_beacons_it_holds_and_a_side_angle_is_honoured() -> None:
    h = Harness(speed_factor=4.0)
    h.vehicle.params.set("FLW_TGT_FA", 90.0)  # on the target's right
    h.takeoff_to(5.0)
    assert follow(h) == MavResult.ACCEPTED
    h.deliver(beacon(10.0, 0.0))  # standing: course stays north
    h.run(2.0)
    for _ in range(10):
        h.deliver(beacon(10.0, 0.0))
        h.run(2.0)
    assert abs(h.truth.y_m - 10.0) < 0.5 and abs(h.truth.x_m - 8.0) < 0.5
    h.run(20.0)  # beacons stop: it stays where it was
    assert math.hypot(h.truth.y_m - 10.0, h.truth.x_m - 8.0) < 0.5
    assert h.truth.mode == FlightMode.FOLLOW_TARGET


def test_a_3d_target_below_home_keeps_it_a_metre_up_as_px4s_safety_altitude() -> None:
    # the MAVSDK-Python example's target: 480 m AMSL, 8 m above it, 8 m below a 488 m home
    h = Harness(speed_factor=4.0)
    h.vehicle.params.set("FLW_TGT_ALT_M", 2)
    h.takeoff_to(5.0)
    assert follow(h) == MavResult.ACCEPTED
    lat, lon, _ = ORIGIN.to_global(0.0, 10.0, 0.0)
    for _ in range(15):
        h.deliver(FollowTargetIn(lat, lon, ORIGIN.alt_amsl_m - 8.0, 0.0, 0.0))
        h.run(2.0)
    assert h.truth.armed and h.truth.mode == FlightMode.FOLLOW_TARGET
    assert abs(h.truth.relative_alt_m - 1.0) < 0.2
