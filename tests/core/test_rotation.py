"""core.rotation: the battery trip through the base, and core.patrol's staleness levels."""

from __future__ import annotations

import numpy as np
import pytest

from swarmctl.core.energy import PX4_DEFAULTS, Recharge
from swarmctl.core.patrol import LEVELS, staleness_levels, weighted_idleness
from swarmctl.core.rotation import Rotation


def test_a_low_uav_is_due_home_and_its_trip_is_home_landing_swap_and_climb():
    rot = Rotation({"a": 1000.0, "b": 1000.0}, leave_percent=25.0, rejoin_percent=80.0, recharge=Recharge(60.0))
    rot.fly(["a"], 760.0)  # a: 24 %
    rot.fly(["b"], 700.0)  # b: 30 %
    assert rot.due_home(["a", "b", "c"]) == ["a"]  # c has no battery: never due
    trip = rot.send_home("a", 100.0, home_m=30.0, speed_m_s=5.0, layer_alt_m=10.0)
    home_s = PX4_DEFAULTS.move_s(30.0, 5.0) + PX4_DEFAULTS.landing_s(10.0)
    assert trip.landed_s == pytest.approx(100.0 + home_s)
    assert trip.landed_percent == pytest.approx(24.0 - 100.0 * (home_s - PX4_DEFAULTS.disarm_s) / 1000.0)
    climb_s = PX4_DEFAULTS.takeoff_s(10.0)
    assert trip.ready_s == pytest.approx(trip.landed_s + 60.0 + climb_s)
    assert rot.due_home(["a"]) == []  # on its way: not sent twice
    assert rot.back(trip.ready_s - 1e-6) == []
    assert rot.back(trip.ready_s) == ["a"]
    assert rot.percent("a") == pytest.approx(100.0 - 100.0 * climb_s / 1000.0)


def test_a_charger_lets_the_uav_go_at_the_rejoin_level():
    rot = Rotation({"a": 1000.0}, 25.0, 80.0, Recharge(charge_s=2000.0))
    rot.fly(["a"], 800.0)  # 20 %
    trip = rot.send_home("a", 0.0, 0.0, 5.0, 0.0)  # at the base already, on the ground level
    assert trip.ready_s == pytest.approx(trip.landed_s + 0.6 * 2000.0)
    assert trip.ready_percent == pytest.approx(80.0)


def test_levels_put_the_stalest_at_zero_and_the_fresh_at_the_top():
    idle = np.array([0.0, 10.0, 40.0, 20.0, 5.0])
    targets = np.array([False, True, True, True, True])
    lv = staleness_levels(idle, np.full(5, np.inf), targets)
    assert lv[2] == 0 and lv[0] == LEVELS  # the base / a non-target sits with the fresh ones
    assert lv[4] > lv[3] > lv[2]


def test_periods_weigh_idleness_a_hot_spot_becomes_the_stalest_first():
    idle = np.array([30.0, 300.0])
    periods = np.array([60.0, 600.0])
    w = weighted_idleness(idle, periods, np.ones(2, dtype=bool))
    assert w.tolist() == [0.5, 0.5]
    lv = staleness_levels(np.array([40.0, 300.0]), periods, np.ones(2, dtype=bool))
    assert lv[0] == 0 and lv[1] > 0  # 40/60 beats 300/600
    no_period = weighted_idleness(idle, np.array([60.0, np.inf]), np.ones(2, dtype=bool))
    assert no_period.tolist() == [0.5, 5.0]  # a node without a period takes the longest given
