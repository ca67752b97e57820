"""PX4's multicopter numbers that the flight and the simulator share, in one place so the twin
cannot drift from the flight: the defaults of the parameters that time a move, a take-off and a
landing (the bundled stub flies the same ones), and the battery level PX4 warns at. The flight
reads the acceleration for its transition schedules (`control.round_exec`), the simulator and
the energy model the whole airframe (`core.energy`, `core.rotation`, `sim.run`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Airframe", "PX4_DEFAULTS", "RESERVE_PERCENT"]

# PX4's BAT_LOW_THR default (15 %): a UAV that lands below it has flown into the low-battery warning
RESERVE_PERCENT = 15.0


@dataclass(frozen=True)
class Airframe:
    accel_m_s2: float = 3.0  # MPC_ACC_HOR
    takeoff_m_s: float = 1.5  # MPC_TKO_SPEED
    down_m_s: float = 1.5  # MPC_Z_V_AUTO_DN
    land_m_s: float = 0.7  # MPC_LAND_SPEED
    land_alt1_m: float = 10.0  # MPC_LAND_ALT1
    land_alt2_m: float = 5.0  # MPC_LAND_ALT2
    disarm_s: float = 2.0  # COM_DISARM_LAND

    def move_s(self, distance_m: float, speed_m_s: float) -> float:
        """A straight move from rest to rest at cruise `speed_m_s` (trapezoidal speed profile)."""
        if distance_m <= 1e-9:
            return 0.0
        a, v = self.accel_m_s2, speed_m_s
        if distance_m < v * v / a:
            return 2.0 * math.sqrt(distance_m / a)
        return distance_m / v + v / a

    def takeoff_s(self, alt_m: float) -> float:
        return max(alt_m, 0.0) / self.takeoff_m_s

    def landing_s(self, alt_m: float) -> float:
        """Touch-down from `alt_m` above home, disarm included."""
        fast, slow = self.down_m_s, min(self.land_m_s, self.down_m_s)
        hi, lo = self.land_alt1_m, self.land_alt2_m
        z = max(alt_m, 0.0)
        t = max(z - hi, 0.0) / fast
        band = max(min(z, hi) - lo, 0.0)
        if band > 0:
            if fast > slow:
                # v(z) rises linearly from slow at lo to fast at hi: the integral of dz / v(z)
                k = (fast - slow) / (hi - lo)
                v_top = slow + k * band
                t += math.log(v_top / slow) / k
            else:
                t += band / slow
        t += min(z, lo) / slow
        return t + self.disarm_s


PX4_DEFAULTS = Airframe()
