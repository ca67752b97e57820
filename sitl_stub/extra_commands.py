"""Commands beyond flying: DO_SET_HOME (the commander's home) and INJECT_FAILURE (the vehicle's faults).

- DO_SET_HOME (179), as PX4's commander handles it: param1 1 sets home at the current position
  (TEMPORARILY_REJECTED without a valid position); otherwise param5 / param6 / param7 are the
  latitude, longitude and AMSL altitude, whatever a COMMAND_INT's frame says: MAVSDK's set_home
  sends its absolute altitude in MAVSDK's default COMMAND_INT frame, GLOBAL_RELATIVE_ALT_INT, and
  expects PX4 to take it as AMSL (PX4's frame handling here not checked line by line); any of the
  three not finite is DENIED. The new home is sent at once (HOME_POSITION),
  and RTL flies to it. Arming sets home again, as before.
- INJECT_FAILURE (420), as PX4's FailureInjector and the SITL sensors take it: nothing happens
  unless SYS_FAILURE_EN is 1 (then DENIED, which MAVSDK reports). The failures the stub can model,
  param1 the FAILURE_UNIT and param2 the FAILURE_TYPE (OFF, or OK to undo), every instance:
  GPS (4) -> the gps_loss fault; motor (101) OFF -> the motors stop and the vehicle falls (it
  stays armed and talking; PX4's land detector then disarms it); MAVLink signal (105) OFF -> the
  vehicle stops sending (downlink link_loss). Every other unit or type is UNSUPPORTED, PX4's answer
  for a failure it does not support.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .faults import Fault, FaultKind
from .messages import Command
from .modes import MavResult

if TYPE_CHECKING:
    from .commander import Commander
    from .vehicle import Vehicle

DO_SET_HOME = 179
INJECT_FAILURE = 420
FAILURE_UNIT_SENSOR_GPS = 4
FAILURE_UNIT_SYSTEM_MOTOR = 101
FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL = 105
FAILURE_TYPE_OK = 0
FAILURE_TYPE_OFF = 1
_FAULT_FOR_UNIT = {FAILURE_UNIT_SENSOR_GPS: FaultKind.GPS_LOSS, FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL: FaultKind.LINK_LOSS}


def set_home(c: Commander, cmd: Command) -> MavResult:
    home = type(c.home)  # commander.Target, without importing the commander that imports us
    s = c.kin.state
    if math.isfinite(cmd.p1) and cmd.p1 >= 0.5:
        if not c.gps_ok:
            return MavResult.TEMPORARILY_REJECTED
        c.home = home(s.x_m, s.y_m, s.z_m)
        return MavResult.ACCEPTED
    if not (math.isfinite(cmd.p7) and -90 <= cmd.p5 <= 90 and -180 <= cmd.p6 <= 180):  # NaN fails too
        return MavResult.DENIED
    c.home = home(*c.origin.to_local(cmd.p5, cmd.p6, cmd.p7))
    return MavResult.ACCEPTED


def inject_failure(v: Vehicle, cmd: Command) -> MavResult:
    if int(v.params["SYS_FAILURE_EN"]) != 1:
        return MavResult.DENIED
    if not (math.isfinite(cmd.p1) and math.isfinite(cmd.p2)):
        return MavResult.UNSUPPORTED
    unit, failure = round(cmd.p1), round(cmd.p2)
    if failure not in (FAILURE_TYPE_OK, FAILURE_TYPE_OFF):
        return MavResult.UNSUPPORTED
    off = failure == FAILURE_TYPE_OFF
    if unit == FAILURE_UNIT_SYSTEM_MOTOR:
        v.commander.motors_failed = off
        return MavResult.ACCEPTED
    kind = _FAULT_FOR_UNIT.get(unit)
    if kind is None:
        return MavResult.UNSUPPORTED
    if off:
        direction = "downlink" if kind == FaultKind.LINK_LOSS else "both"
        v.inject(Fault(kind, v.sysid, at_s=v.clock.sim_s(), direction=direction))
    else:
        v.faults.clear(kind)
    return MavResult.ACCEPTED
