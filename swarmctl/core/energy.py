"""Mission time and battery energy: how long a move, a take-off and a landing take, how a battery
drains with airborne time, and the battery rule that sends a UAV home and lets it back.

The times follow PX4's multicopter defaults (the bundled stub flies the same ones): a move of d
metres at cruise speed v with horizontal acceleration a (MPC_ACC_HOR, 3 m/s^2) takes
d/v + v/a, or 2 sqrt(d/a) when it is too short to reach v; a take-off climbs at MPC_TKO_SPEED
(1.5 m/s); a landing descends at MPC_Z_V_AUTO_DN (1.5 m/s) above MPC_LAND_ALT1 (10 m), at
MPC_LAND_SPEED (0.7 m/s) below MPC_LAND_ALT2 (5 m), blending in between; the vehicle disarms
COM_DISARM_LAND (2 s) after touching down. A return (RTL at the UAV's own layer, which the
controller sets as RTL_RETURN_ALT) is the move home plus the landing.

A battery drains linearly with airborne time: `endurance_s` of hover empties it (as the stub's
model, and as a flight log of a real multicopter roughly shows at constant speed).

The battery rule (`must_leave`, `may_rejoin`) is the one the flight's supervisors apply to
telemetry (`control.decide.supervise`) and the simulator applies to its model, so the simulator
predicts the flight's leaves and rejoins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Airframe", "PX4_DEFAULTS", "must_leave", "may_rejoin", "Battery", "RESERVE_PERCENT", "Recharge",
           "landing_percent"]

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


def must_leave(battery_percent: float | None, leave_percent: float) -> bool:
    """A UAV in the pool goes home once its battery reads below `leave_percent`."""
    return battery_percent is not None and battery_percent < leave_percent


def may_rejoin(battery_percent: float | None, rejoin_percent: float) -> bool:
    """A UAV on the ground takes off again once its battery reads `rejoin_percent` or more
    (an unknown reading does not hold it back: the vehicle's own arming check does)."""
    return battery_percent is None or battery_percent >= rejoin_percent


@dataclass(frozen=True)
class Recharge:
    """What the base does with a landed UAV's battery: a swap (full after `swap_s` on the
    ground) or a charger (empty to full in `charge_s`, taken off at `rejoin_percent`)."""

    swap_s: float = 60.0
    charge_s: float | None = None

    def ground_s(self, percent: float, rejoin_percent: float) -> tuple[float, float]:
        """(seconds on the ground after disarming, battery percent at take-off)."""
        if self.charge_s is None:
            return self.swap_s, 100.0
        want = min(max(rejoin_percent, 0.0), 100.0)
        return max(want - percent, 0.0) / 100.0 * self.charge_s, max(percent, want)


@dataclass
class Battery:
    endurance_s: float
    percent: float = 100.0

    def drain(self, airborne_s: float) -> None:
        self.percent = max(0.0, self.percent - 100.0 * max(airborne_s, 0.0) / self.endurance_s)

    def after(self, airborne_s: float) -> float:
        return max(0.0, self.percent - 100.0 * max(airborne_s, 0.0) / self.endurance_s)


def landing_percent(leave_percent: float, endurance_s: float, late_s: float, home_s: float) -> float:
    """The battery at touch-down of a UAV that reads just under `leave_percent`, is sent home
    up to `late_s` later (the round it is in ends first) and flies `home_s` home."""
    return leave_percent - 100.0 * (late_s + home_s) / endurance_s
