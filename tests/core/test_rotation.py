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


# --- when each UAV leaves (issue 27) ------------------------------------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from swarmctl.core.rotation import leave_gap_s, spaced_leaves, waves_of  # noqa: E402


def fleet_model(n: int, rule: str, flight_s: float, trip_s: float, deepest_hop: int, horizon_s: float,
                nominal_trip_s: float | None = None) -> list[int]:
    """A fleet on a 1 s clock under the rule: n identical batteries of `flight_s` airborne
    seconds down to the threshold, a trip through the base of `trip_s`, back full; a UAV is
    fresh (not sent down early) for its first 30 % of flight, as 80 % rejoin / 30 % leave are.
    Returns how many are up at each second."""
    gap_s, waves = leave_gap_s(rule, flight_s, trip_s if nominal_trip_s is None else nominal_trip_s, n, deepest_hop)
    ids = [f"u{i}" for i in range(n)]
    wave_of = waves_of(ids, waves)
    left = dict.fromkeys(ids, flight_s)
    away: dict[str, float] = {}
    up = []
    for _ in range(int(horizon_s)):
        pool = {u: max(s, 0.0) for u, s in left.items() if u not in away}
        fresh = {u for u, s in pool.items() if s >= 0.7 * flight_s}
        for u in spaced_leaves(pool, {u: b + flight_s for u, b in away.items()}, gap_s, wave_of, fresh):
            away[u] = trip_s
        up.append(n - len(away))
        for u in list(away):
            away[u] -= 1.0
            if away[u] <= 0:
                del away[u]
                left[u] = flight_s
        for u in pool:
            if u not in away:
                left[u] -= 1.0
    return up


def test_without_a_gap_only_the_threshold_sends_anyone_home():
    due = {"a": 0.0, "b": 10.0, "c": -3.0, "d": 400.0}
    assert spaced_leaves(due, {"e": 50.0}, 0.0, waves_of(list(due), 1)) == ["a", "c"]


def test_a_wave_goes_when_its_first_is_due_and_the_earlier_wave_keeps_a_gap_before_it():
    ids = ["a", "b", "c", "d"]
    waves = waves_of(ids, 2)  # a, c | b, d
    assert waves == {"a": 0, "b": 1, "c": 0, "d": 1}
    # (a, c) is due in 350 s and keeps its time; (b, d), due in 300 s, goes 200 s before: in 150 s
    assert spaced_leaves({"a": 350.0, "b": 300.0, "c": 400.0, "d": 320.0}, {}, 200.0, waves) == []
    # 150 s later (b, d) goes, both of it, with 150 s of battery to spare
    assert spaced_leaves({"a": 200.0, "b": 150.0, "c": 250.0, "d": 170.0}, {}, 200.0, waves) == ["b", "d"]
    # a fresh UAV stays up (the base would send it straight back); the rest of its wave goes
    assert spaced_leaves({"a": 200.0, "b": 150.0, "c": 250.0, "d": 170.0}, {}, 200.0, waves, fresh={"d"}) == ["b"]
    # the threshold takes its whole wave along
    assert spaced_leaves({"a": 0.0, "b": 250.0, "c": 50.0, "d": 200.0}, {}, 200.0, waves) == ["a", "c"]


def test_a_uav_away_holds_its_wave_and_the_others_keep_clear_of_it():
    waves = waves_of(["a", "b", "c"], 3)
    # b is away and due again in 250 s: a, due in 100 s, would leave with it in the air; it
    # goes 200 s before b's next leave, in 50 s
    assert spaced_leaves({"a": 100.0, "c": 900.0}, {"b": 250.0}, 200.0, waves) == []
    assert spaced_leaves({"a": 100.0, "c": 900.0}, {"b": 150.0}, 200.0, waves) == ["a"]


def test_the_last_uav_up_never_leaves_early():
    waves = waves_of(["a", "b"], 2)
    assert spaced_leaves({"a": 100.0}, {"b": 150.0}, 200.0, waves) == []  # a is all there is
    assert spaced_leaves({"a": 0.0}, {"b": 150.0}, 200.0, waves) == ["a"]  # but the threshold is safety


@settings(max_examples=300, deadline=None)
@given(st.dictionaries(st.sampled_from("abcdefgh"), st.floats(-50, 3000), max_size=8),
       st.dictionaries(st.sampled_from("ijkl"), st.floats(0, 3000), max_size=4),
       st.floats(0, 1500), st.integers(1, 8), st.sets(st.sampled_from("abcdefgh")), st.randoms())
def test_spaced_leaves_keeps_the_rules_promises(due, away, gap_s, waves, fresh, rnd):
    wave_of = waves_of(sorted(due) + sorted(away), waves)
    out = spaced_leaves(due, away, gap_s, wave_of, fresh)
    must = {u for u, t in due.items() if t <= 0}
    assert must <= set(out) <= set(due)  # the threshold always, and nobody away
    early = set(out) - must
    assert not early & fresh
    assert not early or len(due) - len(out) >= 1  # an early leave never empties the pool
    if gap_s == 0:
        assert not early  # no gap: the threshold alone
    items = list(due.items())
    rnd.shuffle(items)
    assert spaced_leaves(dict(items), away, gap_s, wave_of, fresh) == out  # order-free, deterministic


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 9), st.data())
def test_the_surplus_rule_keeps_the_deepest_hop_filled_once_the_waves_have_formed(n, data):
    """Brute force on a clock: with UAVs beyond the deepest hop and trips short enough for the
    waves to fit in a battery's flight, the pool never drops below the deepest hop after the
    first cycles (the nominal trip a little over the real one, as the mean trip is for most)."""
    hop = data.draw(st.integers(1, n - 1))
    flight_s = data.draw(st.sampled_from([150.0, 300.0, 600.0]))
    waves = -(-n // (n - hop))
    trip_s = float(data.draw(st.integers(10, int(0.8 * flight_s / max(waves - 1, 1)))))
    up = fleet_model(n, "surplus", flight_s, trip_s, hop, 4 * (flight_s + trip_s), nominal_trip_s=trip_s + 2.0)
    assert min(up[int(2 * (flight_s + trip_s)):]) >= hop


def test_joint_rotation_empties_the_sky_for_a_trip_each_battery_where_the_surplus_rule_never_does():
    joint = fleet_model(8, "joint", 400.0, 100.0, 5, 3000.0)
    surplus = fleet_model(8, "surplus", 400.0, 100.0, 5, 3000.0)
    assert joint.count(0) >= 5 * 100  # five rotations in 3000 s, each with everyone away for its trip
    assert min(surplus) >= 5 and surplus.count(0) == 0
    # auto: 8 UAVs spread out keep 8 x 400 / 500 = 6.4 up on average, enough for 5 hops
    assert leave_gap_s("auto", 400.0, 100.0, 8, 5) == leave_gap_s("spread", 400.0, 100.0, 8, 5) == (50.0, 8)
    assert leave_gap_s("auto", 400.0, 100.0, 5, 5) == (0.0, 1)  # 4 on average: together
    assert leave_gap_s("auto", 400.0, 400.0, 8, 5) == (0.0, 1)  # slow base: 4 on average
    spread = fleet_model(8, "spread", 400.0, 100.0, 5, 3000.0)
    assert min(spread[1000:]) >= 5 and spread.count(0) == 0
