"""Fly the real Swarm against FakeHub under a ManualClock: the shell's behaviour, fast and
deterministic. `run_fake(mission, script)` runs the whole mission while `script(ff)` acts as
the operator and the fault injector; it returns the FakeFlight with the summary, the events
and the log records."""

from __future__ import annotations

import asyncio
import json
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from swarmctl.control import events as ev
from swarmctl.control.clock import ManualClock
from swarmctl.control.fake import FakeHub, FakeLink
from swarmctl.control.swarm import RunSummary, Swarm
from swarmctl.mission import Mission


@dataclass
class FakeFlight:
    mission: Mission
    clock: ManualClock
    hub: FakeHub
    swarm: Swarm
    log_path: Path
    seen: list[ev.SwarmEvent] = field(default_factory=list)
    summary: RunSummary | None = None

    def link(self, uav: str) -> FakeLink:
        return self.hub.links[uav]

    async def until(self, predicate: Callable[[], bool], limit_s: float = 600.0) -> None:
        """Wait (in simulated time) until predicate() holds; fails past `limit_s` mission s."""
        deadline = self.clock.now_s() + limit_s
        while not predicate():
            if self.clock.now_s() > deadline:
                raise AssertionError(f"not reached within {limit_s} mission s")
            await self.clock.sleep(0.1)

    async def rounds_done(self, n: int) -> None:
        await self.until(lambda: sum(isinstance(e, ev.RoundCompleted) for e in self.seen) >= n)

    def records(self, kind: str | None = None) -> list[dict[str, Any]]:
        recs = [json.loads(line) for line in self.log_path.read_text().splitlines() if line.strip()]
        return recs if kind is None else [r for r in recs if r["type"] == kind]

    def states(self, uav: str) -> list[str]:
        return [r["new"] for r in self.records("event") if r["kind"] == "uav_state" and r["uav"] == uav]

    def reasons(self, uav: str) -> list[str]:
        return [r["reason"] for r in self.records("event") if r["kind"] == "uav_state" and r["uav"] == uav]


async def run_fake(mission: Mission, tmp_path: Path, script: Callable[[FakeFlight], Awaitable[None]] | None = None,
                   *, speed_factor: float = 10.0, hub_options: dict[str, Any] | None = None,
                   limit_wall_s: float = 20_000.0, hub: FakeHub | None = None, **swarm_options: Any) -> FakeFlight:
    """`hub`: a FakeHub made (and its links set up) by the test, with its own ManualClock."""
    if hub is None:
        hub = FakeHub(mission, ManualClock(speed_factor), **(hub_options or {}))
    clock = hub.clock
    assert isinstance(clock, ManualClock)
    log_path = tmp_path / "run.jsonl"
    async with clock.running(limit_wall_s=limit_wall_s):
        async with Swarm(mission, clock=clock, hub_factory=hub, log_path=log_path, **swarm_options) as swarm:
            ff = FakeFlight(mission, clock, hub, swarm, log_path)

            async def collect() -> None:
                async for e in swarm.events():
                    ff.seen.append(e)

            async with asyncio.TaskGroup() as tg:
                collector = tg.create_task(collect())
                operator = tg.create_task(script(ff)) if script is not None else None
                ff.summary = await swarm.run()
                if operator is not None and not operator.done():
                    operator.cancel()
                collector.cancel()
    assert hub.exited
    return ff
