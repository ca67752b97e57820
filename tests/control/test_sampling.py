"""The 2 Hz position samples keep their beat when writing a sample takes time (a loaded machine):
fake clock, fake flight context, no sockets."""

from __future__ import annotations

import asyncio
import contextlib
from types import SimpleNamespace
from typing import Any

import pytest

from swarmctl.control.clock import ManualClock
from swarmctl.control.supervisor import SAMPLE_MISSION_S, sample_positions


@pytest.mark.parametrize("speed_factor", [0.5, 1.0, 5.0, 20.0])
async def test_samples_keep_two_hertz_of_mission_time_when_writing_is_slow(speed_factor: float) -> None:
    clock = ManualClock(speed_factor)
    written: list[dict[str, Any]] = []
    period_wall_s = min(SAMPLE_MISSION_S, SAMPLE_MISSION_S / speed_factor)

    def write(rec: dict[str, Any]) -> None:
        written.append(rec)
        clock.advance(0.4 * period_wall_s)  # each record takes 40 % of the period: the loop is busy

    fc = SimpleNamespace(clock=clock, recorder=SimpleNamespace(logging=True, write=write), links={"uav1": None},
                         now_s=clock.now_s, position_record=lambda u: [1.0, 2.0, 10.0], telemetry=lambda u: None)
    async with clock.running():
        task = asyncio.create_task(sample_positions(fc))  # type: ignore[arg-type]
        await clock.sleep(60.0)
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task
    times = [r["t_s"] for r in written]
    per_mission_s = 1 / min(SAMPLE_MISSION_S, SAMPLE_MISSION_S * speed_factor)  # 2 Hz, more when slowed
    assert len(times) >= per_mission_s * 60 - 2, (len(times), speed_factor)
    assert max(b - a for a, b in zip(times, times[1:], strict=False)) <= 1.5 / per_mission_s
