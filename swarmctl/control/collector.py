"""Python's cyclic garbage collector, kept out of a flight's hot moments.

CPython frees most objects by reference counting; its cyclic collector also walks, now and
then, every object it tracks, holding the GIL (and so the event loop, the guards and MAVSDK's
callback threads) while it does. Measured in the 250-UAV bench (`swarmctl bench controller
--uavs 250`, BENCHMARKS.md "the garbage collector"): a full collection took 106 to 390 ms,
most of it walking what a flight loads once and keeps (the modules, the world's graph, the
planner, MAVSDK's plugins), and one landing in a round's burst of gotos held every goto up by
as long. Two things here:

- `freeze_loaded()`: collect once, then move everything alive into the collector's permanent
  generation (`gc.freeze`), which no later collection walks. `run_flight` does it once
  (`runner.settle_process`), when the mission is loaded and before anything flies. What is
  frozen is never collected as a cycle any more: anything frozen that later becomes cyclic
  garbage stays (a one-off, bounded by what was alive then; reference counting still frees
  the rest). A program embedding the Swarm decides this for its own process
  (docs/controller.md).
- `Hold`: no collection while a round's gotos go out (`round_exec.fly_stage`), at most
  `HOLD_WALL_S`; what piles up meanwhile is left to the first collection after it. Reference
  counting goes on freeing everything that is not a cycle. Process-wide, as the collector is:
  holds may overlap, and the collector runs again when the last is released; one that was off
  before the first (the embedding program's choice) stays off.
"""

from __future__ import annotations

import gc
import threading

__all__ = ["HOLD_WALL_S", "Hold", "freeze_loaded"]

HOLD_WALL_S = 1.0  # a burst's gotos are answered within a few hundred ms even at 250 UAVs

_lock = threading.Lock()
_holds = 0
_switched_off = False  # whether the first hold switched the collector off (and the last turns it on)


def freeze_loaded() -> int:
    """Collect, then freeze what is alive (see the module); returns how many objects were frozen."""
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()


class Hold:
    """The collector held off from `start()` to `release()` (both idempotent); the caller
    releases it by `HOLD_WALL_S` after the start (`due`)."""

    def __init__(self) -> None:
        self.on = False
        self.since_wall_s = 0.0

    def start(self, now_wall_s: float) -> Hold:
        global _holds, _switched_off
        if not self.on:
            with _lock:
                if _holds == 0:
                    _switched_off = gc.isenabled()
                    gc.disable()
                _holds += 1
            self.on, self.since_wall_s = True, now_wall_s
        return self

    def due(self, now_wall_s: float) -> bool:
        return self.on and now_wall_s - self.since_wall_s >= HOLD_WALL_S

    def release(self) -> None:
        global _holds
        if self.on:
            self.on = False
            with _lock:
                _holds -= 1
                if _holds == 0 and _switched_off:
                    gc.enable()
