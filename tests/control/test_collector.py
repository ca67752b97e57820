"""The garbage collector kept out of a round's burst (collector.py): the hold's own rules, and
a flight's stages sending their gotos with no collection (fake vehicles, manual clock)."""

from __future__ import annotations

import gc
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from swarmctl.control import collector, commands, round_exec
from swarmctl.control.collector import HOLD_WALL_S, Hold, freeze_loaded

from .fakeflight import run_fake
from .harness import make_mission

pytestmark = pytest.mark.timeout(60)


@pytest.fixture(autouse=True)
def collector_on() -> Iterator[None]:
    gc.enable()
    yield
    assert collector._holds == 0, "a hold was left on"
    gc.enable()


def test_a_hold_switches_the_collector_off_until_released_and_overlapping_holds_until_the_last() -> None:
    a = Hold().start(0.0)
    assert not gc.isenabled() and a.on
    b = Hold().start(0.5)
    a.start(0.7)  # again: still one hold
    a.release()
    assert not gc.isenabled()  # b still holds it
    a.release()  # again: nothing
    b.release()
    assert gc.isenabled() and not a.on and not b.on


def test_a_collector_the_program_switched_off_stays_off() -> None:
    gc.disable()
    h = Hold().start(0.0)
    h.release()
    assert not gc.isenabled()


def test_a_hold_is_due_for_release_after_its_time() -> None:
    h = Hold().start(10.0)
    assert not h.due(10.0 + HOLD_WALL_S - 0.01)
    assert h.due(10.0 + HOLD_WALL_S)
    h.release()
    assert not h.due(100.0)


def test_freezing_keeps_what_was_loaded_out_of_later_collections() -> None:
    kept = [[i] for i in range(1000)]
    try:
        frozen = freeze_loaded()
        assert frozen >= 1000 and gc.get_freeze_count() == frozen
        assert not any(gc.is_tracked(x) and x in gc.get_objects(generation=2) for x in kept[:3])
    finally:
        gc.unfreeze()  # the rest of the test run walks them again, as before


async def test_every_goto_of_a_round_leaves_with_no_collection_and_the_collector_runs_again_after(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[bool] = []
    fly_route = commands.fly_route

    async def noted(fc: Any, uav: str, *args: Any) -> str | None:
        seen.append(gc.isenabled())  # a stage's send, as it starts its goto
        err = await fly_route(fc, uav, *args)
        seen.append(gc.isenabled())  # and as its goto is answered
        return err

    monkeypatch.setattr(round_exec, "TRANSITION", "legacy")  # a round's gotos all at once
    monkeypatch.setattr(round_exec, "fly_route", noted)
    ff = await run_fake(make_mission(6, ports=[20321 + i for i in range(6)]), tmp_path, max_rounds=3)
    assert ff.summary is not None and ff.summary.rounds == 3
    assert len(seen) >= 2 * 6 * 3 and not any(seen)
    assert gc.isenabled()
