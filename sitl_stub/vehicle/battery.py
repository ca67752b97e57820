"""A 4S LiPo that drains linearly with time spent flying (simulated seconds), and what the base
station does with it.

`endurance_s` is the hover time from full to empty. On the ground armed it drains at a tenth of
that (motors idling); disarmed it does not drain.

Base service (fault-free, off unless configured): a vehicle standing disarmed within
`HOME_RADIUS_M` of its home gets
- `swap_s`: a fresh battery once it has stood there that long (a hot swap: the vehicle stays
  powered and keeps talking; a real battery swap powers a PX4 off and reboots it, see README);
- `charge_s`: a charger that takes the battery from empty to full in that time (it charges at
  that rate from wherever it is; BATTERY_STATUS then reports a negative current and
  MAV_BATTERY_CHARGE_STATE_CHARGING, as PX4 forwards a smart battery's charging state).
Arming, or standing elsewhere, stops the service (a half-done swap starts over).
"""

from __future__ import annotations

from dataclasses import dataclass

CELLS = 4
CELL_FULL_V = 4.2
CELL_EMPTY_V = 3.5
CAPACITY_MAH = 5000.0
_IDLE_FRACTION = 0.1
HOME_RADIUS_M = 3.0  # "at home": where a vehicle that landed by RTL stands (the stub lands within 0.5 m)


@dataclass
class Battery:
    endurance_s: float = 1200.0
    remaining: float = 1.0  # fraction, 0..1
    swap_s: float | None = None  # base service: a fresh battery after this long disarmed at home
    charge_s: float | None = None  # base service: empty to full on a charger at home
    swaps: int = 0
    charging: bool = False
    _at_home_s: float = 0.0

    def __post_init__(self) -> None:
        if self.swap_s is not None and self.charge_s is not None:
            raise ValueError("a battery is swapped or charged at the base, not both")
        for name in ("swap_s", "charge_s"):
            v = getattr(self, name)
            if v is not None and not v >= 0:
                raise ValueError(f"{name} must be >= 0, got {v!r}")

    def drain(self, dt_s: float, armed: bool, in_air: bool) -> None:
        if not armed or dt_s <= 0 or self.endurance_s <= 0:
            return
        rate = 1.0 if in_air else _IDLE_FRACTION
        self.remaining = max(0.0, self.remaining - rate * dt_s / self.endurance_s)

    def service(self, dt_s: float, disarmed_at_home: bool) -> None:
        """The base station's swap or charger, for `dt_s` simulated seconds."""
        self.charging = False
        if not disarmed_at_home:
            self._at_home_s = 0.0
            return
        if dt_s <= 0:
            return
        self._at_home_s += dt_s
        if self.swap_s is not None and self._at_home_s >= self.swap_s and self.remaining < 1.0:
            self.remaining = 1.0
            self.swaps += 1
        elif self.charge_s is not None and self.remaining < 1.0:
            self.charging = True
            self.remaining = 1.0 if self.charge_s == 0 else min(1.0, self.remaining + dt_s / self.charge_s)

    def set_percent(self, percent: float) -> None:
        self.remaining = max(0.0, min(1.0, percent / 100.0))

    @property
    def voltage_v(self) -> float:
        return CELLS * (CELL_EMPTY_V + (CELL_FULL_V - CELL_EMPTY_V) * self.remaining)

    def current_a(self, armed: bool, in_air: bool) -> float:
        if self.charging and self.charge_s:
            return -CAPACITY_MAH / 1000.0 * 3600.0 / self.charge_s  # into the battery
        if not armed:
            return 0.3
        hover_a = CAPACITY_MAH / 1000.0 * 3600.0 / max(self.endurance_s, 1.0)
        return hover_a if in_air else hover_a * _IDLE_FRACTION

    @property
    def consumed_mah(self) -> float:
        return (1.0 - self.remaining) * CAPACITY_MAH
