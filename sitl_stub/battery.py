"""A 4S LiPo that drains linearly with time spent flying (simulated seconds).

`endurance_s` is the hover time from full to empty. On the ground armed it drains at a tenth of
that (motors idling); disarmed it does not drain.
"""

from __future__ import annotations

from dataclasses import dataclass

CELLS = 4
CELL_FULL_V = 4.2
CELL_EMPTY_V = 3.5
CAPACITY_MAH = 5000.0
_IDLE_FRACTION = 0.1


@dataclass
class Battery:
    endurance_s: float = 1200.0
    remaining: float = 1.0  # fraction, 0..1

    def drain(self, dt_s: float, armed: bool, in_air: bool) -> None:
        if not armed or dt_s <= 0 or self.endurance_s <= 0:
            return
        rate = 1.0 if in_air else _IDLE_FRACTION
        self.remaining = max(0.0, self.remaining - rate * dt_s / self.endurance_s)

    def set_percent(self, percent: float) -> None:
        self.remaining = max(0.0, min(1.0, percent / 100.0))

    @property
    def voltage_v(self) -> float:
        return CELLS * (CELL_EMPTY_V + (CELL_FULL_V - CELL_EMPTY_V) * self.remaining)

    def current_a(self, armed: bool, in_air: bool) -> float:
        if not armed:
            return 0.3
        hover_a = CAPACITY_MAH / 1000.0 * 3600.0 / max(self.endurance_s, 1.0)
        return hover_a if in_air else hover_a * _IDLE_FRACTION

    @property
    def consumed_mah(self) -> float:
        return (1.0 - self.remaining) * CAPACITY_MAH
