"""DO_SET_ACTUATOR as PX4 main takes it: always ACCEPTED, set 0 copies all six values, others ignored."""

from __future__ import annotations

import math

from mavsdk.asyncio.plugins.action import ActionAsync

from sitl_stub.pytest_plugin import StubFactory
from sitl_stub.vehicle.actuator_set import DO_SET_ACTUATOR
from sitl_stub.wire.modes import MavResult
from tests.stub.harness import Harness
from tests.stub.mavsdk_helpers import bounded, ground_station

NAN = math.nan


def actuators(h: Harness) -> list[float]:
    return list(h.vehicle.commander.actuator_set)


def test_set_zero_copies_all_six_nan_included() -> None:
    h = Harness()
    assert all(math.isnan(v) for v in actuators(h))
    assert h.command(DO_SET_ACTUATOR, 0.5, -1.0, NAN, NAN, NAN, 0.25, 0) == MavResult.ACCEPTED
    assert actuators(h)[:2] == [0.5, -1.0] and actuators(h)[5] == 0.25 and math.isnan(actuators(h)[2])
    # FunctionActuatorSet copies NaN too: the earlier 0.5 is gone
    assert h.command(DO_SET_ACTUATOR, NAN, 0.75, NAN, NAN, NAN, NAN, 0.2) == MavResult.ACCEPTED
    assert math.isnan(actuators(h)[0]) and actuators(h)[1] == 0.75


def test_other_sets_are_accepted_and_ignored_as_px4_does() -> None:
    h = Harness()
    assert h.command(DO_SET_ACTUATOR, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1) == MavResult.ACCEPTED
    assert h.command(DO_SET_ACTUATOR, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, NAN) == MavResult.ACCEPTED
    assert all(math.isnan(v) for v in actuators(h))


async def test_mavsdk_set_actuator(px4_stub: StubFactory) -> None:
    stub = px4_stub()
    async with ground_station(stub.ports) as (_, drones):
        action = ActionAsync(drones[1].system)
        await bounded(action.set_actuator(3, 0.4))  # MAVSDK: index 1..6 is set 0, param3 here
        values = stub.call(lambda fleet: list(fleet.vehicle(1).commander.actuator_set))
        assert abs(values[2] - 0.4) < 1e-6 and all(math.isnan(v) for i, v in enumerate(values) if i != 2)
        await bounded(action.set_actuator(8, 0.9))  # set 1: accepted, changes nothing
        after = stub.call(lambda fleet: list(fleet.vehicle(1).commander.actuator_set))
        assert after[2] == values[2] and all(math.isnan(v) for i, v in enumerate(after) if i != 2)
