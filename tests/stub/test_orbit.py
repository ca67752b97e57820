"""DO_ORBIT as PX4's orbit flight task flies it, simplified (fake clock)."""

from __future__ import annotations

import itertools
import math

from sitl_stub.wire.modes import FlightMode, MavResult
from tests.stub.harness import ORIGIN, Harness

NAN = math.nan
DO_ORBIT = 34


def test_orbit_closes_on_the_circle_and_flies_it_clockwise_facing_the_centre() -> None:
    h = Harness(speed_factor=4.0)
    h.takeoff_to(10.0)
    lat, lon, _ = ORIGIN.to_global(0.0, 10.0, 0.0)  # centre 10 m north of the spawn point
    assert h.command(DO_ORBIT, 5.0, 2.0, 0, NAN, lat, lon, ORIGIN.alt_amsl_m + 12.0) == MavResult.ACCEPTED
    assert h.truth.mode == FlightMode.ORBIT
    h.run(20.0)  # closing in
    angles, radii = [], []
    start_s = None
    for _ in range(40):
        h.run(0.4)
        t = h.truth
        radii.append(math.hypot(t.x_m, t.y_m - 10.0))
        angles.append(math.atan2(t.x_m, t.y_m - 10.0))
        start_s = h.clock.sim_s() if start_s is None else start_s
    assert max(abs(r - 5.0) for r in radii) < 0.3
    assert abs(h.truth.relative_alt_m - 12.0) < 0.2
    turned = sum((b - a + math.pi) % (2 * math.pi) - math.pi for a, b in itertools.pairwise(angles))
    # 2 m/s on a 5 m circle: 0.4 rad/s, clockwise (the bearing from the centre grows)
    assert turned > 0 and abs(turned / (0.4 * (h.clock.sim_s() - start_s)) - 1.0) < 0.05
    t = h.truth
    to_centre_deg = math.degrees(math.atan2(-t.x_m, 10.0 - t.y_m))
    assert abs((t.yaw_deg - to_centre_deg + 180) % 360 - 180) < 10.0


def test_orbit_speed_limited_by_the_centripetal_acceleration_and_refused_on_the_ground() -> None:
    h = Harness()
    assert h.command(DO_ORBIT, 5.0, 2.0, 0, NAN, NAN, NAN, NAN) == MavResult.TEMPORARILY_REJECTED
    h.takeoff_to(5.0)
    assert h.command(DO_ORBIT, 2.0, -20.0, 0, NAN, NAN, NAN, NAN) == MavResult.ACCEPTED
    orbit = h.vehicle.commander.orbit
    assert orbit is not None
    assert orbit.speed_m_s == -math.sqrt(h.vehicle.params["MPC_ACC_HOR"] * 2.0)  # counter-clockwise
    assert h.command(176, 129, 4, 3) == MavResult.ACCEPTED  # any mode change ends it
    h.run(2.0)
    assert h.truth.mode == FlightMode.HOLD
