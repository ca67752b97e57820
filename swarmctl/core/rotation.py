"""Battery rotation offline: who must go home, how long the trip through the base takes, and
when each UAV is back in the air at the base, ready to rejoin.

A UAV in the pool whose battery reads below `leave_percent` at the start of a round leaves (the
rule of `core.energy`, the flight's too). Its trip: the flight home along its route at cruise
speed, the landing from its layer and the disarm, the time on the ground (`Recharge`: a swap or
a charger), then the climb back to its layer. It rejoins at the first round that starts once it
is up there, at the base's node, as in flight (the supervisor takes off and then asks to rejoin).
Only UAVs with an endurance have a battery here; the others never leave for it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .energy import PX4_DEFAULTS, Airframe, Battery, Recharge, must_leave

__all__ = ["Trip", "Rotation"]


@dataclass(frozen=True)
class Trip:
    uav: str
    leave_s: float
    landed_s: float  # disarmed at the base
    landed_percent: float
    ready_s: float  # back at its layer over the base
    ready_percent: float


@dataclass
class Rotation:
    endurance_s: dict[str, float]  # UAVs with a modelled battery
    leave_percent: float
    rejoin_percent: float
    recharge: Recharge = Recharge()
    airframe: Airframe = PX4_DEFAULTS
    batteries: dict[str, Battery] = field(init=False)
    trips: dict[str, Trip] = field(init=False)
    done: list[Trip] = field(init=False)

    def __post_init__(self) -> None:
        self.batteries = {u: Battery(e) for u, e in self.endurance_s.items()}
        self.trips = {}
        self.done = []

    def percent(self, uav: str) -> float | None:
        b = self.batteries.get(uav)
        return None if b is None else b.percent

    def fly(self, uavs: list[str], airborne_s: float) -> None:
        for u in uavs:
            b = self.batteries.get(u)
            if b is not None:
                b.drain(airborne_s)

    def due_home(self, pool: list[str]) -> list[str]:
        """Pool UAVs whose battery says go home (in the order given)."""
        return [u for u in pool if u not in self.trips and must_leave(self.percent(u), self.leave_percent)]

    def send_home(self, uav: str, now_s: float, home_m: float, speed_m_s: float, layer_alt_m: float) -> Trip:
        b = self.batteries[uav]
        af = self.airframe
        air_s = af.move_s(home_m, speed_m_s) + af.landing_s(layer_alt_m) - af.disarm_s
        landed_pct = b.after(air_s)
        landed_s = now_s + air_s + af.disarm_s
        ground_s, up_pct = self.recharge.ground_s(landed_pct, self.rejoin_percent)
        climb_s = af.takeoff_s(layer_alt_m)
        ready_pct = max(0.0, up_pct - 100.0 * climb_s / b.endurance_s)
        trip = Trip(uav, now_s, landed_s, landed_pct, landed_s + ground_s + climb_s, ready_pct)
        self.trips[uav] = trip
        b.percent = landed_pct
        return trip

    def back(self, now_s: float) -> list[str]:
        """UAVs whose trip is over by `now_s` (their battery is the fresh one, less the climb)."""
        out = []
        for u, t in list(self.trips.items()):
            if t.ready_s <= now_s:
                self.batteries[u].percent = t.ready_percent
                self.done.append(t)
                del self.trips[u]
                out.append(u)
        return out

    def next_ready_s(self) -> float | None:
        return min((t.ready_s for t in self.trips.values()), default=None)

    def refill(self, uav: str) -> None:
        """A scheduled rejoin brings a UAV back from the base with a full battery."""
        b = self.batteries.get(uav)
        if b is not None:
            b.percent = 100.0
        self.trips.pop(uav, None)
