"""The base station's battery service (issue #13): a vehicle disarmed at home gets a swap or
charges; anywhere else, or armed, nothing happens; without a service the battery stays as landed."""

from __future__ import annotations

import pytest

from sitl_stub.vehicle.battery import Battery
from sitl_stub.wire.messages import BatteryStatus
from sitl_stub.wire.modes import Cmd
from tests.stub.harness import Harness

ACCEPTED = 0


def fly_and_return(h: Harness, away_m: float = 30.0) -> float:
    """Take off, fly out, RTL home; the battery when it has disarmed."""
    h.vehicle.params.set("RTL_RETURN_ALT", 10.0)
    h.takeoff_to(10.0)
    assert h.reposition(away_m, 0.0, 10.0) == ACCEPTED
    h.run(30.0)
    assert h.command(Cmd.NAV_RETURN_TO_LAUNCH) == ACCEPTED
    h.run_until(lambda: not h.truth.armed, 200)
    return h.truth.battery_percent


def test_a_swap_puts_a_full_battery_in_after_swap_s_at_home() -> None:
    h = Harness(battery_endurance_s=300.0, battery_swap_s=60.0)
    landed = fly_and_return(h)
    assert landed < 85.0
    h.run(59.0)
    assert h.truth.battery_percent == pytest.approx(landed)
    h.run(2.0)
    assert h.truth.battery_percent == 100.0 and h.truth.battery_swaps == 1
    h.run(120.0)
    assert h.truth.battery_swaps == 1  # a full battery is not swapped again


def test_a_charger_charges_at_its_rate_and_says_so() -> None:
    h = Harness(battery_endurance_s=300.0, battery_charge_s=1000.0)
    landed = fly_and_return(h)
    h.sent.clear()
    h.run(100.0)
    assert h.truth.battery_percent == pytest.approx(landed + 10.0, abs=0.2)
    status = [s.msg for s in h.sent if isinstance(s.msg, BatteryStatus)]
    assert status and status[-1].charge_state == 7 and status[-1].current_ca < 0  # CHARGING, into the battery
    h.run(1000.0)
    assert h.truth.battery_percent == 100.0
    h.sent.clear()
    h.run(5.0)
    assert [s.msg.charge_state for s in h.sent if isinstance(s.msg, BatteryStatus)][-1] == 1  # full: OK again


def test_no_service_away_from_home_or_while_armed_or_unconfigured() -> None:
    h = Harness(battery_endurance_s=300.0, battery_swap_s=10.0)
    h.takeoff_to(10.0)
    assert h.reposition(30.0, 0.0, 10.0) == ACCEPTED
    h.run(30.0)
    assert h.command(Cmd.NAV_LAND) == ACCEPTED  # lands 30 m from home
    h.run_until(lambda: not h.truth.armed, 200)
    low = h.truth.battery_percent
    h.run(60.0)
    assert h.truth.battery_percent == low and h.truth.battery_swaps == 0
    plain = Harness(battery_endurance_s=300.0)
    landed = fly_and_return(plain)
    plain.run(600.0)
    assert plain.truth.battery_percent == landed


def test_an_arm_before_the_swap_is_done_starts_it_over() -> None:
    b = Battery(endurance_s=100.0, remaining=0.3, swap_s=60.0)
    b.service(50.0, True)
    b.service(1.0, False)  # armed (or moved): the half-done swap is off
    b.service(50.0, True)
    assert b.remaining == 0.3
    b.service(10.0, True)
    assert b.remaining == 1.0
    with pytest.raises(ValueError):
        Battery(swap_s=1.0, charge_s=1.0)
