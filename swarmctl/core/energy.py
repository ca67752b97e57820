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

from dataclasses import dataclass

from .px4 import PX4_DEFAULTS, RESERVE_PERCENT, Airframe

__all__ = ["Airframe", "PX4_DEFAULTS", "must_leave", "may_rejoin", "Battery", "RESERVE_PERCENT", "Recharge",
           "landing_percent"]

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
