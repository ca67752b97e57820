"""How a round's gotos leave: all of a stage's before its watch first looks at anyone, and the
round's passes over the movers working out each UAV's place once per telemetry snapshot.
Against fake vehicles under a manual clock (the 250-UAV figures are in BENCHMARKS.md)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest

from swarmctl.control import round_exec
from swarmctl.control.clock import ManualClock
from swarmctl.control.decide.watch import Observation, RoundWatch
from swarmctl.control.fake import FakeHub, FakeLink
from swarmctl.control.link import Telemetry
from swarmctl.control.swarm import Swarm

from .fakeflight import run_fake
from .harness import make_mission

pytestmark = pytest.mark.timeout(60)


async def test_every_goto_of_a_stage_leaves_before_its_watch_first_looks(tmp_path: Path,
                                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    happened: list[tuple[str, Any]] = []

    class Watched(RoundWatch):
        def __post_init__(self) -> None:
            super().__post_init__()
            happened.append(("watch", self))

        def observe(self, now_s: float, obs: dict[str, Observation]) -> list[tuple[str, str]]:
            happened.append(("look", self))
            return super().observe(now_s, obs)

    goto = FakeLink.goto

    async def counted(self: FakeLink, *args: Any) -> None:
        happened.append(("goto", self.uav))
        await goto(self, *args)

    monkeypatch.setattr(round_exec, "TRANSITION", "legacy")  # a round's gotos all at once
    monkeypatch.setattr(round_exec, "RoundWatch", Watched)
    monkeypatch.setattr(FakeLink, "goto", counted)
    ff = await run_fake(make_mission(6, ports=[20301 + i for i in range(6)]), tmp_path, max_rounds=3)
    assert ff.summary is not None and ff.summary.rounds == 3
    checked = 0
    for i, (kind, watch) in enumerate(happened):
        if kind != "watch" or not watch.targets:
            continue
        first_look = next(j for j in range(i + 1, len(happened)) if happened[j] == ("look", watch))
        sent = {u for k, u in happened[i + 1:first_look] if k == "goto"}
        assert sent == set(watch.targets), f"sent before the first look: {sorted(sent)} of {sorted(watch.targets)}"
        checked += 1
    assert checked >= 3  # the three rounds at least (the flight home's stage too, when it flies one)


class _Still:
    """A link whose telemetry is whatever snapshot the test last gave it."""

    def __init__(self, tel: Telemetry):
        self.tel = tel

    def telemetry(self) -> Telemetry:
        return self.tel


async def test_a_uavs_place_is_worked_out_once_per_snapshot_and_anew_for_a_new_one() -> None:
    m = make_mission(2, ports=[20311, 20312])
    clock = ManualClock(10.0)
    async with clock.running(limit_wall_s=60.0):
        async with Swarm(m, clock=clock, hub_factory=FakeHub(m, clock)) as swarm:
            fc = swarm._fc
            assert fc is not None
            fake = fc.links["uav1"]
            first = fake.telemetry()
            still = _Still(first)
            fc.links["uav1"] = still  # type: ignore[assignment]
            worked: list[Telemetry] = []
            real = fc._local

            def counting(tel: Telemetry) -> tuple[float, float, float] | None:
                worked.append(tel)
                return real(tel)

            fc._local = counting  # type: ignore[method-assign]
            here = fc.local("uav1")
            assert here is not None and fc.local("uav1") == here and fc.local("uav1") is here
            assert worked == [first]
            assert here == pytest.approx(real(first))

            moved = dataclasses.replace(first, lat_deg=(first.lat_deg or 0.0) + 1e-4)  # 11 m north
            still.tel = moved
            there = fc.local("uav1")
            assert worked == [first, moved]
            assert there is not None and there[1] - here[1] == pytest.approx(11.1, abs=0.1)
            assert there[0] == pytest.approx(here[0], abs=0.01)

            still.tel = dataclasses.replace(moved, lat_deg=None)  # no fix any more: no place
            assert fc.local("uav1") is None
            still.tel = first  # an older snapshot again: worked out again, not mistaken for the last
            assert fc.local("uav1") == here and worked[-1] is first
            fc.links["uav1"] = fake
