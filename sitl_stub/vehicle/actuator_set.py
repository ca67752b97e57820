"""DO_SET_ACTUATOR (187): the six outputs PX4 calls "Offboard Actuator Set 1..6".

PX4 main's commander answers it ACCEPTED whatever it carries (Commander.cpp, `handle_command`), and
the output functions Peripheral_via_Actuator_Set1..6 take it up
(src/lib/mixer_module/functions/FunctionActuatorSet.hpp): when param7, rounded, is 0 all six of
param1..param6 are copied, NaN included (a NaN leaves that output to its disarmed value), and any
other index is ignored. The stub has no outputs to drive; it keeps the six values for tests and
the shell to read. Whether an output actually moves (PX4 drives them only armed, and only where
PWM_MAIN_FUNCn or the like names the function) is not emulated.
"""

from __future__ import annotations

import math
from typing import Protocol

from ..wire.messages import Command
from ..wire.modes import MavResult
from .flight import FlightView

DO_SET_ACTUATOR = 187
ACTUATOR_SET_SIZE = 6


def unset_actuators() -> list[float]:
    return [math.nan] * ACTUATOR_SET_SIZE


class ActuatorFlight(FlightView, Protocol):
    actuator_set: list[float]  # Offboard Actuator Set 1..6, NaN where never set


def set_actuator(c: ActuatorFlight, cmd: Command) -> MavResult:
    index = math.floor(cmd.p7 + 0.5) if math.isfinite(cmd.p7) else -1
    if index == 0:
        c.actuator_set = [cmd.p1, cmd.p2, cmd.p3, cmd.p4, cmd.p5, cmd.p6]
    return MavResult.ACCEPTED
