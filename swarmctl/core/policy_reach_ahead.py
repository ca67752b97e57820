"""The `reach-ahead` policy: `reach`'s rounds, its cover cycle made off the round loop.

`reach` makes a pool's cover cycle (core.cover_cycle) the first time it plans for that pool
size, inside the round: measured on the map family, up to 8.2 s a map on the 2-core machine
(the integer programme is most of it; bench/cycle_stall.py), and in a flight that
stalls the round loop whenever the pool grows or shrinks (a battery swap, a lost UAV). Here
the cycles are handed to `jobs` ahead: in a flight a worker thread (control.cycle_jobs, given
by the shell) makes them while the rounds are flown; in the simulator (DeferredJobs, the
default) each is made at the round that first plays it. A pool whose cycle is not due yet has
its rounds planned each on its own (core.tree_plan, `reach`'s rule for maps too big for a
cycle).

When. A cycle is played from a due round on (rounds counted as the policy plans them; a busy
master's round or an operator target's does not ask it), never earlier, and from then on at
once: a round that needs a cycle not due yet is planned on its own, and the first round that
needs one that is due takes it, waiting for the worker if need be. So the rounds are the same
on any machine, under any load and whichever `jobs` make the cycles, and a flight's round
loop finds the cycle made, the worker having had the rounds before the due one to make it
(rounds take seconds: one move of a grid spacing at the least, then the settle).

  ahead   when the planner is made (before take-off; again when a checkpoint is resumed) it
          asks for the cycle of every pool size, the starting pool's first, due from round 0
          (the take-off's time), then the pool j smaller due from round j * AHEAD_ROUNDS: a
          battery swap or a lost UAV after that finds its pool's cycle made and plays it at
          once, as `reach` does (same rounds, bit for bit), and a pool that shrinks and grows
          back plays its earlier cycle;
  later   a cycle not asked ahead (a policy whose planner did not prepare it), asked at the
          policy's round n, is due from round n + AHEAD_ROUNDS.

Measured (bench/cycle_stall.py, 18 maps of the family): `reach`'s longest plan after a UAV
leaves 1.6 s, its first round up to 8.2 s; reach-ahead's 0.007 s and, 3 s of take-off given,
up to 5.1 s (the first round plays the starting pool's cycle).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Generic, Protocol, TypeVar

import numpy as np
from numpy.typing import NDArray

from .cover_cycle import cover_cycle
from .graph import MapGraph
from .policy import StepContext
from .policy_reach import MAX_CYCLE_TARGETS, ReachPolicy
from .tree_plan import Tree

__all__ = ["AHEAD_ROUNDS", "DeferredJobs", "Job", "Jobs", "ReachAheadPolicy"]

T = TypeVar("T")
T_co = TypeVar("T_co", covariant=True)

# rounds of flight the worker has for each cycle: a pool j smaller than the start may play its
# cycle from round j * AHEAD_ROUNDS; 4 rounds (each seconds long) outlast the smaller pools' cycles
AHEAD_ROUNDS = 4

class Job(Protocol[T_co]):
    def result(self) -> T_co: ...


class Jobs(Protocol):
    """Where the cycles are made: `submit` hands a computation over and returns its job at once."""

    def submit(self, fn: Callable[..., T], *args: Any) -> Job[T]: ...


class _Deferred(Generic[T]):
    """A computation run when its result is first asked for, in the caller's thread."""

    def __init__(self, fn: Callable[..., T], args: tuple[Any, ...]):
        self._fn, self._args = fn, args
        self._done: tuple[T] | None = None

    def result(self) -> T:
        if self._done is None:
            self._done = (self._fn(*self._args),)
        return self._done[0]


class DeferredJobs:
    """The planner's own jobs, for the simulator and the tests: each runs at the round that first
    plays it (the core starts no thread; a flight hands the planner control.cycle_jobs'). The
    rounds are the same: only when a cycle is computed changes, never which round plays it."""

    def submit(self, fn: Callable[..., T], *args: Any) -> Job[T]:
        return _Deferred(fn, args)


class ReachAheadPolicy(ReachPolicy):
    name = "reach-ahead"

    def __init__(self, jobs: Jobs | None = None) -> None:
        super().__init__()
        self._jobs: Jobs = jobs if jobs is not None else DeferredJobs()
        self._rounds = 0  # rounds this policy planned before this one (configuration calls)
        self._asked: dict[tuple[int, bytes], tuple[Job[tuple[Tree, ...]], int]] = {}
        self._made: tuple[MapGraph, dict[tuple[int, bytes], tuple[Tree, ...]]] | None = None

    def prepare(self, g: MapGraph, k: int, targets: NDArray[np.bool_]) -> None:
        """Ask ahead (the planner is made before take-off) for the cycle of every pool size, the
        starting pool's first, due from round 0, and each size j below it from round
        j * AHEAD_ROUNDS (see the module)."""
        for j, size in enumerate(range(k, 0, -1)):
            if int((targets & (g.hop_from_base <= size)).sum()) <= MAX_CYCLE_TARGETS:
                self._ask(g, size, targets, due=j * AHEAD_ROUNDS)
                if j == 0:
                    self._asked_start(g, size, targets, self._asked[(size, targets.tobytes())][0])

    def _asked_start(self, g: MapGraph, k: int, targets: NDArray[np.bool_], job: Job[tuple[Tree, ...]]) -> None:
        """Called once the starting pool's cycle is asked, before the smaller pools' are: what a
        subclass hands the worker here runs right after that cycle."""

    def adopt(self, g: MapGraph, k: int, targets: NDArray[np.bool_], cycle: tuple[Tree, ...]) -> None:
        """Play `cycle` (made elsewhere: a trial run of this policy's rounds) for a pool of k
        from the next round on, as if it had been made and due."""
        self._made_for(g)[(k, targets.tobytes())] = cycle

    def configuration(self, ctx: StepContext) -> Tree | None:
        try:
            return super().configuration(ctx)
        finally:
            self._rounds += 1

    def cycle(self, g: MapGraph, k: int, targets: NDArray[np.bool_]) -> tuple[Tree, ...]:
        """The cycle at once (a caller that wants it now: tests, benches); the rounds use
        `playable_cycle`."""
        made = self._ready(g, k, targets, wait=True)
        assert made is not None  # waiting, it is always made
        return made

    def playable_cycle(self, g: MapGraph, k: int, targets: NDArray[np.bool_]) -> tuple[Tree, ...] | None:
        """The cycle once it is due (see the module), else None: this round is planned on its own."""
        if int((targets & (g.hop_from_base <= k)).sum()) > MAX_CYCLE_TARGETS:
            return None
        return self._ready(g, k, targets, wait=False)

    def _ask(self, g: MapGraph, k: int, targets: NDArray[np.bool_], due: int) -> None:
        """Hand the cycle for (k, targets) to the worker, to be played from round `due` on."""
        self._made_for(g)
        layers = self._layers_of(g)  # made here: the worker only reads
        job = self._jobs.submit(cover_cycle, g, layers, k, targets.copy())
        self._asked[(k, targets.tobytes())] = (job, due)

    def _made_for(self, g: MapGraph) -> dict[tuple[int, bytes], tuple[Tree, ...]]:
        if self._made is None or self._made[0] is not g:
            self._made, self._asked = (g, {}), {}
        return self._made[1]

    def _ready(self, g: MapGraph, k: int, targets: NDArray[np.bool_], wait: bool) -> tuple[Tree, ...] | None:
        made = self._made_for(g)
        key = (k, targets.tobytes())
        if key in made:
            return made[key]
        if key not in self._asked:
            self._ask(g, k, targets, due=self._rounds + AHEAD_ROUNDS)
        job, due = self._asked[key]
        if not wait and self._rounds < due:
            return None
        made[key] = job.result()  # at its due round whatever the machine: the same rounds every run
        del self._asked[key]
        return made[key]
