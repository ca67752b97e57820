"""run_flight: a blocking call that never returns (a MAVSDK request whose vehicle is gone) holds
neither the loop's close nor the process's exit, where asyncio.run waits for it for good; nor
with the MAVSDK hub open, which sets the loop's executor for MAVSDK's calls (its pool sized to
the fleet used to replace run_flight's, and such a flight waited for good too). On either loop
run_flight makes: uvloop's (its default where installed) and asyncio's own."""

from __future__ import annotations

import asyncio
import gc
import subprocess
import sys
from pathlib import Path

import pytest

from swarmctl.control.mavlink.runner import SWITCH_INTERVAL_S, loop_factory, loop_name, run_flight

DEMO = Path(__file__).resolve().parents[3] / "missions" / "demo.yaml"

BLOCKED = """
import asyncio, functools, threading
from swarmctl.control.mavlink.runner import run_flight

never = threading.Event()

async def flight():
    loop = asyncio.get_running_loop()
    try:  # a bounded await, as every one of swarmctl's is
        await asyncio.wait_for(loop.run_in_executor(None, never.wait), 0.2)
    except TimeoutError:
        return "gave up waiting"

print({runner}(flight()))
"""

IN_HUB = f"""
import asyncio, functools, threading
from swarmctl.control.clock import ScaledClock
from swarmctl.control.mavlink.mavsdk_link import MavsdkHub
from swarmctl.control.mavlink.runner import run_flight
from swarmctl.world import load_world

never = threading.Event()

async def flight():
    async with MavsdkHub(load_world({str(DEMO)!r}).mission, ScaledClock()):
        loop = asyncio.get_running_loop()
        try:
            await asyncio.wait_for(loop.run_in_executor(None, never.wait), 0.2)
        except TimeoutError:
            return "gave up waiting"

print({{runner}}(flight()))
"""


def _run(runner: str, timeout_s: float = 30.0, program: str = BLOCKED) -> subprocess.CompletedProcess[str] | None:
    try:
        return subprocess.run([sys.executable, "-c", program.format(runner=runner)], capture_output=True,
                              text=True, timeout=timeout_s, check=False)
    except subprocess.TimeoutExpired:
        return None


RUNNERS = ["run_flight", "functools.partial(run_flight, loop='asyncio')"]


@pytest.mark.parametrize("runner", RUNNERS)
def test_a_call_never_answered_holds_neither_the_close_nor_the_exit(runner: str) -> None:
    done = _run(runner)
    assert done is not None and done.returncode == 0, done
    assert done.stdout.strip() == "gave up waiting"


def test_asyncio_run_is_held_by_it_for_good() -> None:
    # the same flight under asyncio.run: the loop's close waits for the executor's thread
    assert _run("asyncio.run", timeout_s=5.0) is None  # still waiting 5 s on


@pytest.mark.parametrize("runner", RUNNERS)
def test_the_mavsdk_hubs_executor_holds_neither_either(runner: str) -> None:
    done = _run(runner, program=IN_HUB)
    assert done is not None and done.returncode == 0, done
    assert done.stdout.strip() == "gave up waiting"


SETTLED = """
import gc, sys
from swarmctl.control.mavlink.runner import run_flight

loaded = [[i] for i in range(1000)]  # what a mission's world is: loaded before the flight

async def flight():
    return sys.getswitchinterval(), gc.get_freeze_count(), gc.is_tracked(loaded[0])

print(sys.getswitchinterval(), *run_flight(flight()))
"""


def test_a_flight_runs_with_what_was_loaded_frozen_and_the_gil_handed_over_within_a_millisecond() -> None:
    done = subprocess.run([sys.executable, "-c", SETTLED], capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0, done.stderr
    before, during, frozen, tracked = done.stdout.split()
    assert float(before) == 0.005 and float(during) == SWITCH_INTERVAL_S == 0.001
    assert int(frozen) >= 1000 and tracked == "True"  # frozen: still tracked, in no generation walked


def test_the_flight_loop_is_uvloops_where_installed_and_asyncios_on_request() -> None:
    uvloop = pytest.importorskip("uvloop")  # a dependency everywhere but Windows (pyproject)

    async def which() -> type:
        return type(asyncio.get_running_loop())

    interval = sys.getswitchinterval()
    try:
        assert loop_name() == "uvloop" and issubclass(run_flight(which()), uvloop.Loop)
        assert not issubclass(run_flight(which(), loop="asyncio"), uvloop.Loop)
    finally:  # run_flight settled this process too: the rest of the tests run as before
        sys.setswitchinterval(interval)
        gc.unfreeze()
    assert loop_factory("asyncio") is asyncio.new_event_loop
    with pytest.raises(ValueError, match="one of uvloop, asyncio"):
        loop_name("trio")
