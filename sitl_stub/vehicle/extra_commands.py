"""Commands beyond flying the commander answers: DO_SET_HOME (its home).

- DO_SET_HOME (179), as PX4's commander handles it: param1 1 sets home at the current position
  (TEMPORARILY_REJECTED without a valid position); otherwise param5 / param6 / param7 are the
  latitude, longitude and AMSL altitude, whatever a COMMAND_INT's frame says: MAVSDK's set_home
  sends its absolute altitude in MAVSDK's default COMMAND_INT frame, GLOBAL_RELATIVE_ALT_INT, and
  expects PX4 to take it as AMSL (PX4's frame handling here not checked line by line); any of the
  three not finite is DENIED. The new home is sent at once (HOME_POSITION),
  and RTL flies to it. Arming sets home again, as before.
- INJECT_FAILURE (420) changes the vehicle's faults, not the commander: `failure_injection.py`.
"""

from __future__ import annotations

import math

from ..wire.messages import Command
from ..wire.modes import MavResult
from .flight import FlightView, Target

DO_SET_HOME = 179


def set_home(c: FlightView, cmd: Command) -> MavResult:
    s = c.kin.state
    if math.isfinite(cmd.p1) and cmd.p1 >= 0.5:
        if not c.gps_ok:
            return MavResult.TEMPORARILY_REJECTED
        c.home, c.home_valid = Target(s.x_m, s.y_m, s.z_m), True
        return MavResult.ACCEPTED
    if not (math.isfinite(cmd.p7) and -90 <= cmd.p5 <= 90 and -180 <= cmd.p6 <= 180):  # NaN fails too
        return MavResult.DENIED
    c.home, c.home_valid = Target(*c.origin.to_local(cmd.p5, cmd.p6, cmd.p7)), True
    return MavResult.ACCEPTED
