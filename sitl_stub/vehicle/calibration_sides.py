"""The six-side walk of PX4's accelerometer and magnetometer calibrations, with a simulated user
who turns the vehicle onto each side PX4 asks for.

PX4's `calibrate_from_orientation()` (src/modules/commander/calibration_routines.cpp) loops until
every side is done: "[cal] pending: back front left right up down" (the sides still missing, in
PX4's orientation order: tail down, nose down, left, right, upside down, right side up), "[cal] hold
vehicle still on a pending side", then, once the accelerometer says which side is down, "[cal]
<side> orientation detected" twice, the sensor's worker with its "[cal] progress <N>", and "[cal]
<side> side done, rotate to a different side" twice. MAVSDK's calibration plugin and QGC follow
these texts. A real vehicle waits for a person; the stub's user takes the pending sides in that
order, DETECT_S wall seconds to be still on one and SAMPLE_S to sample it. The true state stays
level: nothing but the texts knows the vehicle was turned.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..wire.modes import Severity
from .flight import FlightView

SIDES = ("back", "front", "left", "right", "up", "down")
DETECT_S = 0.2
SAMPLE_S = 0.2


@dataclass
class SideWalk:
    sensor: str
    side: int = 0  # the side being handled, index into SIDES
    phase: str = "ask"  # ask -> detect -> sample, per side
    phase_wall_s: float = 0.0

    def done(self) -> bool:
        return self.side >= len(SIDES)


def step_sides(c: FlightView, walk: SideWalk, wall_s: float) -> bool:
    """Advances the walk; True once every side is done."""
    while not walk.done():
        name = SIDES[walk.side]
        if walk.phase == "ask":
            c.say(Severity.INFO, "[cal] pending: " + " ".join(SIDES[walk.side:]))
            c.say(Severity.INFO, "[cal] hold vehicle still on a pending side")
            walk.phase, walk.phase_wall_s = "detect", wall_s
        elif walk.phase == "detect":
            if wall_s - walk.phase_wall_s < DETECT_S:
                return False
            for _ in range(2):
                c.say(Severity.INFO, f"[cal] {name} orientation detected")
            walk.phase, walk.phase_wall_s = "sample", wall_s
        else:
            if wall_s - walk.phase_wall_s < SAMPLE_S:
                return False
            c.say(Severity.INFO, f"[cal] progress <{(walk.side + 1) * 100 // len(SIDES)}>")
            for _ in range(2):
                c.say(Severity.INFO, f"[cal] {name} side done, rotate to a different side")
            walk.side, walk.phase = walk.side + 1, "ask"
    return True
