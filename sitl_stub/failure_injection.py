"""INJECT_FAILURE (420): which failure a command injects, decided here and applied by the vehicle.

As PX4's FailureInjector and the SITL sensors take it: nothing happens unless SYS_FAILURE_EN is 1
(then DENIED, which MAVSDK reports). The failures the stub can model, param1 the FAILURE_UNIT and
param2 the FAILURE_TYPE (OFF, or OK to undo), every instance: GPS (4) -> the gps_loss fault; motor
(101) OFF -> the motors stop and the vehicle falls (it stays armed and talking; PX4's land detector
then disarms it); MAVLink signal (105) OFF -> the vehicle stops sending (downlink link_loss). Every
other unit or type is UNSUPPORTED, PX4's answer for a failure it does not support.

The command changes what the commander does not own (the vehicle's faults, its motors), so
`inject_failure` only decides: `Vehicle` applies the `Injection` it returns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .faults import FaultKind
from .vehicle.params import ParamStore
from .wire.messages import Command
from .wire.modes import MavResult

INJECT_FAILURE = 420
FAILURE_UNIT_SENSOR_GPS = 4
FAILURE_UNIT_SYSTEM_MOTOR = 101
FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL = 105
FAILURE_TYPE_OK = 0
FAILURE_TYPE_OFF = 1
_FAULT_FOR_UNIT = {FAILURE_UNIT_SENSOR_GPS: FaultKind.GPS_LOSS, FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL: FaultKind.LINK_LOSS}


@dataclass(frozen=True)
class Injection:
    """An accepted INJECT_FAILURE: the failure starts (`off`) or ends; `fault` None is the motors."""

    off: bool
    fault: FaultKind | None
    direction: str = "both"  # of a link_loss fault: the vehicle stops sending


def inject_failure(params: ParamStore, cmd: Command) -> Injection | MavResult:
    """What to inject, or the refusal to answer with."""
    if int(params["SYS_FAILURE_EN"]) != 1:
        return MavResult.DENIED
    if not (math.isfinite(cmd.p1) and math.isfinite(cmd.p2)):
        return MavResult.UNSUPPORTED
    unit, failure = round(cmd.p1), round(cmd.p2)
    if failure not in (FAILURE_TYPE_OK, FAILURE_TYPE_OFF):
        return MavResult.UNSUPPORTED
    off = failure == FAILURE_TYPE_OFF
    if unit == FAILURE_UNIT_SYSTEM_MOTOR:
        return Injection(off, None)
    kind = _FAULT_FOR_UNIT.get(unit)
    if kind is None:
        return MavResult.UNSUPPORTED
    return Injection(off, kind, "downlink" if kind == FaultKind.LINK_LOSS else "both")
