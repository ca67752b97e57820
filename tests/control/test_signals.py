"""The run's stop signals: INT, TERM and HUP each abort the swarm once (everyone comes home);
a second one stops at once. Real signals, sent to this process, through the runner's handler."""

from __future__ import annotations

import asyncio
import os
import signal

import pytest

from swarmctl.cli.run import STOP_SIGNALS, _Stopper


class _Swarm:
    def __init__(self) -> None:
        self.aborts = 0

    def abort(self) -> None:
        self.aborts += 1


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=lambda s: s.name)
async def test_each_stop_signal_aborts_the_swarm_and_a_second_stops_at_once(sig: signal.Signals) -> None:
    assert sig in STOP_SIGNALS
    loop = asyncio.get_running_loop()

    async def main() -> str:
        try:
            await asyncio.sleep(30)
        except asyncio.CancelledError:
            return "stopped at once"
        return "slept"

    task = asyncio.ensure_future(main())
    stopper = _Stopper(task)
    swarm = _Swarm()
    for s in STOP_SIGNALS:
        loop.add_signal_handler(s, stopper, s)
    try:
        stopper.attach(swarm)  # type: ignore[arg-type]
        os.kill(os.getpid(), sig)
        for _ in range(100):
            await asyncio.sleep(0.01)
            if swarm.aborts:
                break
        assert swarm.aborts == 1 and stopper.signals == [sig.name] and not task.done()
        os.kill(os.getpid(), sig)
        assert await asyncio.wait_for(task, 5) == "stopped at once"
    finally:
        for s in STOP_SIGNALS:
            loop.remove_signal_handler(s)


async def test_a_signal_before_the_swarm_exists_aborts_it_as_soon_as_it_does() -> None:
    task = asyncio.ensure_future(asyncio.sleep(0))
    stopper = _Stopper(task)
    stopper(signal.SIGTERM)  # during set-up: nothing to abort yet
    swarm = _Swarm()
    stopper.attach(swarm)  # type: ignore[arg-type]
    assert swarm.aborts == 1
    await task
