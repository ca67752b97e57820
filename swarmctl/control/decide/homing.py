"""The end of a run: every UAV that can still be reached returns (or lands), and we say who is
down.

The command is sent again to any UAV that is in the air and not returning or landing, every
`RESEND_WALL_S`, until the deadline: a goto still in MAVSDK's pipeline may overtake it, a flap
may swallow it, and a UAV may come back into reach while the others land. The wait is over when
every UAV that flew and can be heard is on the ground and disarmed, or at the deadline.

Landing goes by layers, bottom up. Each UAV returns at its own layer (preflight sets its return
altitude), so two returning UAVs never meet in transit; but a UAV coming down through the lower
layers over its home would meet a lower UAV that is still flying home across that spot (homes
stand a couple of metres apart). So a UAV is sent home only once every lower UAV that can be
heard and is in the air is already over its own home (descending there, never crossing another
home again), or has landed. UAVs that cannot be heard do not hold the others up (their own
failsafe brings them back), and the gate opens for everyone halfway to the deadline, so a UAV
that cannot get home keeps nobody in the air for long.

The radios: a UAV far out is heard by the base only through the others, so nobody goes down
while another is still away. Every UAV first flies over its home at its own layer
(`standing_by`: a goto; they all come in together, which shortens every link), and the
landing order starts once every heard UAV in the air is over its home (or has been sent home).

A UAV whose straight way home crosses a box too tall for its layer is sent home leg by leg (a
goto to the route's next waypoint). It is sent its next leg as soon as it is over the waypoint,
not at the next resend: at a high speed factor a resend is many mission seconds, and waiting for
it at every corner kept a UAV (and every higher one behind it) in the air past the deadline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .observations import Telemetry
from .supervise import HOMING_MODES

__all__ = ["Homing", "HomingReport", "Layering", "RESEND_WALL_S", "at_leg", "homing_deadline_s"]

RESEND_WALL_S = 2.0


def homing_deadline_s(now_s: float, longest_m: float, speed_m_s: float) -> float:
    """Long enough for the farthest UAV to fly home twice over, plus a minute to land."""
    return now_s + 60.0 + 2 * longest_m / speed_m_s


def at_leg(leg: tuple[float, float] | None, here: tuple[float, float] | None, tolerance_m: float) -> bool:
    """Over the waypoint of a leg home: time for the next leg (or RTL), resend or not."""
    return leg is not None and here is not None and math.dist(leg, here) <= tolerance_m


@dataclass(frozen=True)
class HomingReport:
    landed: tuple[str, ...]  # reachable and on the ground at the end
    not_landed: tuple[str, ...]  # reachable but not confirmed on the ground in time
    lost: tuple[str, ...]  # airborne when last heard, no usable link at the end


@dataclass(frozen=True)
class Layering:
    """What the landing order needs: each UAV's layer, where its home is, where it is now
    (local metres; None when unknown), and how near its home counts as over it."""

    layer_alt_m: dict[str, float]
    home_xy_m: dict[str, tuple[float, float] | None]
    here_xy_m: dict[str, tuple[float, float] | None]
    over_home_m: float


@dataclass
class Homing:
    deadline_s: float
    speed_factor: float
    commanded_s: dict[str, float] = field(default_factory=dict)  # uav -> when last commanded
    legs: dict[str, tuple[float, float]] = field(default_factory=dict)  # uav -> waypoint it flies to
    flew: set[str] = field(default_factory=set)
    started_s: float | None = None
    stood_by: dict[str, tuple[float, float] | None] = field(default_factory=dict)  # sent in: its leg (None: home)

    def due(self, now_s: float, reachable: dict[str, Telemetry], layering: Layering | None = None) -> list[str]:
        """UAVs to (re)command home now (with `layering`: once everyone is in, bottom layer
        first, see the module)."""
        if self.started_s is None:
            self.started_s = now_s
        self.flew.update(u for u, tel in reachable.items() if tel.in_air or tel.armed)
        if layering is not None and self._someone_away(now_s, reachable, layering):
            return []
        out = []
        for u, tel in reachable.items():
            if tel.in_air or tel.armed:
                self.flew.add(u)
                if tel.in_air and tel.flight_mode not in HOMING_MODES and \
                        (now_s - self.commanded_s.get(u, -math.inf) >= RESEND_WALL_S * self.speed_factor
                         or self._at_leg(u, layering)) and \
                        not self.held_by(u, now_s, reachable, layering):
                    out.append(u)
        return out

    def _away(self, uav: str, reachable: dict[str, Telemetry], layering: Layering) -> bool:
        """In the air, not sent home yet and not over its home (a UAV without a known place
        holds nobody up)."""
        tel = reachable[uav]
        if uav in self.commanded_s or not tel.in_air or tel.flight_mode in HOMING_MODES:
            return False
        home, here = layering.home_xy_m.get(uav), layering.here_xy_m.get(uav)
        return home is not None and here is not None and math.dist(home, here) > layering.over_home_m

    def _someone_away(self, now_s: float, reachable: dict[str, Telemetry], layering: Layering) -> bool:
        assert self.started_s is not None
        if now_s >= self.started_s + (self.deadline_s - self.started_s) / 2:
            return False  # the gate opens for everyone halfway to the deadline
        return any(self._away(u, reachable, layering) for u in reachable)

    def standing_by(self, now_s: float, reachable: dict[str, Telemetry], layering: Layering | None) -> list[str]:
        """UAVs to send over their homes at their layer now (each once; a leg round a box is
        the shell's business): everyone still away while someone is (see the module)."""
        if layering is None:
            return []
        if self.started_s is None:
            self.started_s = now_s
        if not self._someone_away(now_s, reachable, layering):
            return []
        return [u for u in reachable if self._away(u, reachable, layering) and (
            u not in self.stood_by or at_leg(self.stood_by[u], layering.here_xy_m.get(u), layering.over_home_m))]

    def stood(self, uavs: list[str], legs: dict[str, tuple[float, float] | None] | None = None) -> None:
        """`legs`: the waypoint round a box each was sent to instead of over its home."""
        for u in uavs:
            self.stood_by[u] = (legs or {}).get(u)

    def _at_leg(self, uav: str, layering: Layering | None) -> bool:
        return layering is not None and \
            at_leg(self.legs.get(uav), layering.here_xy_m.get(uav), layering.over_home_m)

    def held_by(self, uav: str, now_s: float, reachable: dict[str, Telemetry],
                layering: Layering | None) -> list[str]:
        """The lower UAVs still in the air away from their homes that keep `uav` up for now."""
        assert self.started_s is not None
        if layering is None or uav not in layering.layer_alt_m or \
                now_s >= self.started_s + (self.deadline_s - self.started_s) / 2:
            return []
        mine = layering.layer_alt_m[uav]
        holders = []
        for v, tel in reachable.items():
            if v == uav or not tel.in_air or layering.layer_alt_m.get(v, math.inf) >= mine:
                continue
            home, here = layering.home_xy_m.get(v), layering.here_xy_m.get(v)
            if home is None or here is None or math.dist(home, here) > layering.over_home_m:
                holders.append(v)
        return sorted(holders)

    def commanded(self, uavs: list[str], now_s: float,
                  legs: dict[str, tuple[float, float] | None] | None = None) -> None:
        """`legs`: the waypoint each UAV was sent to instead of home (None: sent home)."""
        for u in uavs:
            self.commanded_s[u] = now_s
            leg = (legs or {}).get(u)
            if leg is None:
                self.legs.pop(u, None)
            else:
                self.legs[u] = leg

    def finished(self, now_s: float, reachable: dict[str, Telemetry]) -> bool:
        airborne = [u for u in self.flew if u in reachable and (reachable[u].in_air or reachable[u].armed)]
        return not airborne or now_s >= self.deadline_s

    @staticmethod
    def report(order: list[str], reachable: dict[str, Telemetry], known: dict[str, Telemetry]) -> HomingReport:
        """`known`: the last telemetry of every UAV that ever had a link; `order`: mission order."""
        lost = [u for u in order if u in known and u not in reachable and (known[u].in_air or known[u].armed)]
        # on the ground at the end, whenever they landed (a leaver may have been home for long)
        landed = [u for u in order if u in reachable and not reachable[u].in_air]
        not_landed = [u for u in order if u in reachable and u not in landed]
        return HomingReport(tuple(landed), tuple(not_landed), tuple(lost))
