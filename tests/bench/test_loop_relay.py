"""bench/loop_relay.py on a small case: every datagram comes through the relays on both loops,
and the figure it prints is a CPU time per datagram (speed is the bench's business)."""

from __future__ import annotations

import asyncio
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "bench"))
import loop_relay  # noqa: E402

uvloop = pytest.importorskip("uvloop")
pytestmark = pytest.mark.flight  # loopback UDP on ports the kernel picks (tests/README.md)


@pytest.mark.parametrize("factory", [asyncio.new_event_loop, uvloop.new_event_loop])
def test_every_burst_comes_through_and_costs_some_cpu(factory) -> None:  # type: ignore[no-untyped-def]
    # a datagram lost on the way would leave its burst's wait to time out (10 s) and raise
    assert loop_relay._once(factory, relays=20, datagrams=400) > 0.0


def test_the_script_prints_both_loops_and_their_ratio() -> None:
    done = subprocess.run([sys.executable, str(REPO / "bench" / "loop_relay.py"), "--relays", "5",
                           "--datagrams", "100", "--repeats", "1"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert [ln.split()[0] for ln in lines] == ["asyncio", "uvloop", "uvloop"]
    assert float(lines[-1].split(":")[1]) > 0
