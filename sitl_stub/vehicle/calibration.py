"""PREFLIGHT_CALIBRATION (241): the calibrations a simulated vehicle can go through, reported as
PX4's commander reports them (src/modules/commander/calibration_messages.h).

- Gyro (param1 1), level horizon (param5 2) and baro (param3 1): ACCEPTED, then the status texts
  "[cal] calibration started: 2 <sensor>", "[cal] progress <N>" (0..100) and "[cal] calibration
  done: <sensor>", which QGC and MAVSDK's calibration plugin parse, over CALIBRATION_S wall
  seconds. Only disarmed (armed: DENIED).
- Accelerometer (param5 1) and magnetometer (param2 1): "[cal] calibration started: 2 accel" /
  "2 mag", then PX4's six-side walk with a simulated user turning the vehicle
  (`calibration_sides.py`), then "[cal] calibration done: accel" / "mag".
- The quick accelerometer calibration (param5 4): ACCEPTED and silent, as PX4's commander runs
  `do_accel_calibration_quick` (accelerometer_calibration.cpp: no "[cal]" text, only a tune):
  it sets CAL_ACCn_*OFF to the mean reading less gravity rotated by the attitude, which for the
  stub's bias-free accelerometer is the 0 they already hold, so nothing changes.
- ESC, airspeed and the rest are UNSUPPORTED.
- A second request while one runs is TEMPORARILY_REJECTED; param1..7 all 0 cancels
  ("[cal] calibration cancelled").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from ..wire.messages import Command
from ..wire.modes import MavResult, Severity
from .calibration_sides import SideWalk, step_sides
from .flight import FlightView

PREFLIGHT_CALIBRATION = 241
CALIBRATION_S = 2.0
_PROGRESS_STEP = 10


@dataclass
class Calibration:
    sensor: str
    started_wall_s: float | None = None  # None: not started yet (the first update starts it)
    reported: int = -1  # the last progress said
    sides: SideWalk | None = None  # accel / mag: the six-side walk instead of a timed progress


def _is(value: float, wanted: float) -> bool:
    return math.isfinite(value) and abs(value - wanted) < 1e-3


class CalibrationFlight(FlightView, Protocol):
    """The flight state with the calibration under way."""

    calibration: Calibration | None


def start_calibration(c: CalibrationFlight, cmd: Command) -> MavResult:
    if all(_is(p, 0.0) for p in cmd.params):
        if c.calibration is not None:
            c.calibration = None
            c.say(Severity.CRITICAL, "[cal] calibration cancelled")
        return MavResult.ACCEPTED
    if c.armed:
        return MavResult.DENIED
    if c.calibration is not None:
        return MavResult.TEMPORARILY_REJECTED
    if _is(cmd.p1, 1.0):
        sensor = "gyro"
    elif _is(cmd.p5, 2.0):
        sensor = "level"
    elif _is(cmd.p3, 1.0):
        sensor = "baro"
    elif _is(cmd.p5, 4.0):
        return MavResult.ACCEPTED  # quick accelerometer calibration: done at once (see above)
    elif _is(cmd.p5, 1.0) or _is(cmd.p2, 1.0):
        sensor = "accel" if _is(cmd.p5, 1.0) else "mag"
        c.calibration = Calibration(sensor, sides=SideWalk(sensor))
        return MavResult.ACCEPTED
    else:
        return MavResult.UNSUPPORTED
    c.calibration = Calibration(sensor)
    return MavResult.ACCEPTED


def update_calibration(c: CalibrationFlight, wall_s: float) -> None:
    cal = c.calibration
    if cal is None:
        return
    if cal.started_wall_s is None:
        cal.started_wall_s = wall_s
        c.say(Severity.INFO, f"[cal] calibration started: 2 {cal.sensor}")
    if cal.sides is not None:
        if step_sides(c, cal.sides, wall_s):
            c.say(Severity.INFO, f"[cal] calibration done: {cal.sensor}")
            c.calibration = None
        return
    progress = min(100, int((wall_s - cal.started_wall_s) / CALIBRATION_S * 100))
    step = progress - progress % _PROGRESS_STEP
    if step > cal.reported:
        cal.reported = step
        c.say(Severity.INFO, f"[cal] progress <{step}>")
    if progress >= 100:
        c.say(Severity.INFO, f"[cal] calibration done: {cal.sensor}")
        c.calibration = None
