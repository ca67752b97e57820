"""Battery rotation offline: who must go home, how long the trip through the base takes, and
when each UAV is back in the air at the base, ready to rejoin.

A UAV in the pool whose battery reads below `leave_percent` at the start of a round leaves (the
rule of `core.energy`, the flight's too). Its trip: the flight home along its route at cruise
speed, the landing from its layer and the disarm, the time on the ground (`Recharge`: a swap or
a charger), then the climb back to its layer. It rejoins at the first round that starts once it
is up there, at the base's node, as in flight (the supervisor takes off and then asks to rejoin).
Only UAVs with an endurance have a battery here; the others never leave for it.

When each UAV leaves (`spaced_leaves`; the flight's round loop applies the same rule to
telemetry): batteries that start full all reach the threshold together, and a fleet that goes
home together leaves the sky empty for a whole trip. A rule may move a leave *earlier*, never
later (the threshold is a safety rule), so that leaves fall in waves at least a gap apart
(`leave_gap_s`):

  joint    no gap: the threshold alone, everyone in one wave
  spread   one at a time, a battery's flight over the fleet size apart: the trips evenly out
           of phase, n F / (F + T) UAVs up on average (F a battery's flight, T a trip)
  surplus  the UAVs beyond the `deepest_hop` the chain to the farthest target needs leave in
           waves of that surplus, a trip apart, so a wave is back before the next goes
  auto     spread when that keeps the deepest hop's UAVs up on average, else joint

Chosen by measurement (`bench/patrol_logistics.py`, docs/patrol.md). A patrol's
worst idleness is its farthest ring's, and that ring needs `deepest_hop` UAVs up at once. A
fleet that cannot keep that many up through the trips loses the ring for most of each battery
cycle when its trips are spread out, and for one trip when it rotates together: joint is
measurably better there, though the sky empties (the run waits for it). A fleet that can keeps
the whole map in reach and the sky full when its trips are spread out; `surplus` does that too
but measured worse than `spread` nearly everywhere (and far worse with slow chargers).
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field

from .energy import PX4_DEFAULTS, Airframe, Battery, Recharge, must_leave

__all__ = ["Trip", "Rotation", "ROTATION_RULES", "RotationRule", "spaced_leaves", "leave_gap_s", "nominal_trip_s",
           "flight_per_battery_s", "waves_of", "resolve_rule"]

RotationRule = str  # one of ROTATION_RULES
ROTATION_RULES = ("auto", "joint", "surplus", "spread")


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
    gap_s: float = 0.0  # the least time between two leaves (`leave_gap_s`); 0: the threshold alone
    wave_of: dict[str, int] = field(default_factory=dict)  # each UAV's wave (`waves_of`)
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

    def due_home(self, pool: list[str], now_s: float = 0.0) -> list[str]:
        """Pool UAVs to send home (in the order given): those whose battery says so, and with
        a `gap_s` those whose leave `spaced_leaves` moves to now."""
        plain = [u for u in pool if u not in self.trips and must_leave(self.percent(u), self.leave_percent)]
        if self.gap_s <= 0.0:
            return plain
        up = {u: self.due_in_s(u) for u in pool if u in self.batteries and u not in self.trips}
        away = {u: t.ready_s - now_s + max(t.ready_percent - self.leave_percent, 0.0) / 100.0 * self.endurance_s[u]
                for u, t in self.trips.items()}
        fresh = {u for u in up if not must_leave(self.percent(u), self.rejoin_percent)}
        chosen = set(spaced_leaves(up, away, self.gap_s, self.wave_of, fresh)) | set(plain)
        return [u for u in pool if u in chosen]

    def due_in_s(self, uav: str) -> float:
        """Airborne seconds until the UAV's battery reads the threshold (<= 0: due now)."""
        b = self.batteries[uav]
        if must_leave(b.percent, self.leave_percent):
            return 0.0
        return (b.percent - self.leave_percent) / 100.0 * b.endurance_s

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


def flight_per_battery_s(endurance_s: float, leave_percent: float, rejoin_percent: float, recharge: Recharge,
                         airframe: Airframe = PX4_DEFAULTS, layer_alt_m: float = 0.0) -> float:
    """Airborne seconds between a rejoin and the next leave, in the steady state: from the
    battery the base gives back (full after a swap, `rejoin_percent` off a charger), less the
    climb, down to the threshold."""
    up_pct = 100.0 if recharge.charge_s is None else max(min(rejoin_percent, 100.0), leave_percent)
    return max((up_pct - leave_percent) / 100.0 * endurance_s - airframe.takeoff_s(layer_alt_m), 0.0)


def nominal_trip_s(home_m: float, speed_m_s: float, layer_alt_m: float, endurance_s: float, leave_percent: float,
                   rejoin_percent: float, recharge: Recharge, airframe: Airframe = PX4_DEFAULTS) -> float:
    """One trip through the base from `home_m` out, sent home at the threshold: home, landing,
    the swap or the charge, the climb back (the times `Rotation.send_home` models)."""
    air_s = airframe.move_s(home_m, speed_m_s) + airframe.landing_s(layer_alt_m)
    landed_pct = max(leave_percent - 100.0 * air_s / endurance_s, 0.0)
    ground_s, _ = recharge.ground_s(landed_pct, rejoin_percent)
    return air_s + ground_s + airframe.takeoff_s(layer_alt_m)


def resolve_rule(rule: RotationRule, flight_s: float, trip_s: float, fleet: int, deepest_hop: int) -> RotationRule:
    """The rule `auto` stands for with these batteries and this base (else `rule` itself)."""
    if rule not in ROTATION_RULES:
        raise ValueError(f"unknown rotation rule {rule!r} (one of {ROTATION_RULES})")
    if rule != "auto":
        return rule
    up_on_average = fleet * flight_s / (flight_s + trip_s) if flight_s + trip_s > 0 else 0.0
    return "spread" if up_on_average >= deepest_hop else "joint"


def leave_gap_s(rule: RotationRule, flight_s: float, trip_s: float, fleet: int, deepest_hop: int) -> tuple[float, int]:
    """The least time between two waves' leaves under `rule`, and how many waves the fleet
    is split into (see the module's docstring). `fleet`: the UAVs with a battery;
    `deepest_hop`: the UAVs the chain to the farthest target needs."""
    rule = resolve_rule(rule, flight_s, trip_s, fleet, deepest_hop)
    if rule == "joint" or fleet < 2:
        return 0.0, 1
    if rule == "spread":
        return flight_s / fleet, fleet
    surplus = fleet - min(deepest_hop, fleet - 1)
    return trip_s, -(-fleet // surplus)  # waves of at most the surplus each


def waves_of(uavs: Sequence[str], waves: int) -> dict[str, int]:
    """Each UAV's wave, dealt round like cards (mission order): the waves differ by one UAV at
    most, and a UAV stays in its wave, so the waves do not drift into each other."""
    return {u: i % max(waves, 1) for i, u in enumerate(uavs)}


def spaced_leaves(due_in_s: Mapping[str, float], away_due_in_s: Mapping[str, float], gap_s: float,
                  wave_of: Mapping[str, int], fresh: Collection[str] = ()) -> list[str]:
    """Pool UAVs to send home now: those whose own leave is due (`due_in_s` <= 0: the
    threshold) and those whose wave's leave, moved earlier to keep `gap_s` before the next
    wave's, is due.

    `due_in_s`: each pool UAV's airborne seconds until its battery reaches the threshold.
    `away_due_in_s`: the same for each UAV away on a trip (until it is back, plus its flight
    on the battery it comes back with). A wave leaves when its first member is due; latest
    first, each wave is moved earlier only, to `gap_s` before the next, so the latest keeps its
    own battery's time. The pool always keeps one UAV that is not due itself (an early leave
    that empties the sky would cost the patrol what the rule is there to save), and a `fresh`
    UAV (one the base would let straight back up) never leaves early: it would land, take off
    again and be sent down again, round after round."""
    must = sorted(u for u, t in due_in_s.items() if t <= 0.0)
    if gap_s <= 0.0:
        return must  # no gap: the threshold alone, whatever the waves
    wave_due: dict[int, float] = {}
    for u, t in [*due_in_s.items(), *away_due_in_s.items()]:
        w = wave_of.get(u, -1 - len(wave_of))  # a UAV outside the waves is a wave of its own
        wave_due[w] = min(wave_due.get(w, float("inf")), t)
    at: dict[int, float] = {}
    nxt = float("inf")
    for t, w in sorted(((t, w) for w, t in wave_due.items()), reverse=True):
        at[w] = nxt = min(t, nxt - gap_s)
    early = sorted((t, u) for u, t in due_in_s.items()
                   if t > 0.0 and u not in fresh and at[wave_of.get(u, -1 - len(wave_of))] <= 0.0)
    if early and len(due_in_s) - len(must) - len(early) < 1:
        early.pop()  # the one with the most battery stays up
    return must + sorted(u for _, u in early)
