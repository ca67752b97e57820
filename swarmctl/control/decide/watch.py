"""One round's arrival watch: fed telemetry and goto results, it says who arrived, who is out,
and when the round is over.

Every UAV is judged all the while, so one UAV's goto retries never hide another's trouble. A UAV
whose goto has not been accepted yet is not judged for progress (it has nowhere to go yet). The
round ends when no goto is still being sent (retries are bounded) and either everybody arrived,
somebody is out (the next plan goes out without it at once), or the round timed out.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .verdicts import ProgressWatch, arrived

__all__ = ["Observation", "RoundWatch"]


@dataclass(frozen=True)
class Observation:
    here: tuple[float, float, float] | None  # mission frame (east, north, up)
    fix_age_wall_s: float | None  # how old the position is, wall seconds; None: no fix
    missing_requested: bool = False  # its supervisor already reported it lost


@dataclass
class RoundWatch:
    targets: dict[str, tuple[float, float, float]]  # uav -> node (x_m, y_m) and layer altitude
    start_s: float
    timeout_s: float
    tolerance_m: float
    # per UAV, a tighter one: a stop where it turns for its next leg (cut short, the leg clips a box)
    tolerances_m: dict[str, float] = field(default_factory=dict)
    pending: set[str] = field(default_factory=set)  # gotos still being sent
    sent: set[str] = field(default_factory=set)  # gotos accepted
    out: dict[str, str] = field(default_factory=dict)  # uav -> why it is out of the round
    arrived_s: dict[str, float] = field(default_factory=dict)
    _progress: dict[str, ProgressWatch] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.pending = set(self.targets)
        self._progress = {u: ProgressWatch.for_round(self.timeout_s, self.start_s) for u in self.targets}

    @property
    def deadline_s(self) -> float:
        return self.start_s + self.timeout_s

    def goto_done(self, uav: str, error: str | None) -> str | None:
        """A goto was answered. Returns the reason to take the UAV out, if it failed."""
        self.pending.discard(uav)
        if error is None:
            self.sent.add(uav)
            return None
        self.out[uav] = f"goto failed: {error}"
        return self.out[uav]

    def observe(self, now_s: float, obs: dict[str, Observation]) -> list[tuple[str, str]]:
        """Judge every UAV still on its way; returns [(uav, reason)] newly out and to be taken
        out of the pool by the caller ("no progress"; a UAV its supervisor already reported is
        out of the round without a second report)."""
        fails: list[tuple[str, str]] = []
        for u, (x, y, alt) in self.targets.items():
            if u in self.arrived_s or u in self.out:
                continue
            o = obs.get(u, Observation(None, None))
            if arrived(o.here, (x, y), alt, self.tolerances_m.get(u, self.tolerance_m)):
                self.arrived_s[u] = now_s
            elif u not in self.sent:
                self._progress[u].reset(now_s)
            elif self._progress[u].stuck(None if o.here is None else (o.here[0], o.here[1]), o.fix_age_wall_s, now_s):
                self.out[u] = "no progress"
                fails.append((u, "no progress"))
            elif o.missing_requested:
                self.out[u] = "missing"
        return fails

    def finished(self, now_s: float) -> bool:
        if self.pending:
            return False
        return bool(self.out) or len(self.arrived_s) == len(self.targets) or now_s >= self.deadline_s

    @property
    def interrupted(self) -> bool:
        return bool(self.out)
