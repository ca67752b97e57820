"""The last check before a command leaves: inside the mission area (plus a margin), within
the altitude limits, every number finite. A command that fails it is never sent."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..mission import Mission

__all__ = ["Geofence"]


@dataclass(frozen=True)
class Geofence:
    min_x_m: float
    min_y_m: float
    max_x_m: float
    max_y_m: float
    min_alt_m: float  # heights above the UAV's home (the flight's one altitude frame)
    max_alt_m: float

    @classmethod
    def for_mission(cls, mission: Mission) -> Geofence:
        x0, y0, x1, y1 = mission.area.bounds_m
        m = mission.flight.geofence_margin_m
        return cls(x0 - m, y0 - m, x1 + m, y1 + m, 1.0, mission.flight.max_altitude_m)

    def violation(self, x_m: float, y_m: float, alt_m: float) -> str | None:
        """None when (x_m, y_m, alt_m) is allowed, else why not."""
        if not all(math.isfinite(v) for v in (x_m, y_m, alt_m)):
            return "non-finite coordinate"
        if not (self.min_x_m <= x_m <= self.max_x_m and self.min_y_m <= y_m <= self.max_y_m):
            return (f"({x_m:.1f}, {y_m:.1f}) m is outside the geofence x [{self.min_x_m}, {self.max_x_m}], "
                    f"y [{self.min_y_m}, {self.max_y_m}]")
        if not self.min_alt_m <= alt_m <= self.max_alt_m:
            return f"altitude {alt_m:.1f} m is outside [{self.min_alt_m}, {self.max_alt_m}] m"
        return None
