"""bench/mavsdk_instances.py on a small fleet: every vehicle connects on one instance and on
two (the script raises when one does not), and it prints both layouts' CPU shares; the figures
themselves are the bench's business."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
pytestmark = [pytest.mark.flight, pytest.mark.timeout(180)]  # a stub and MAVSDK on leased UDP ports


def test_the_script_measures_one_and_two_instances() -> None:
    done = subprocess.run([sys.executable, str(REPO / "bench" / "mavsdk_instances.py"), "--uavs", "3",
                           "--instances", "1", "2", "--window-s", "2", "--repeats", "1"],
                          capture_output=True, text=True, timeout=170)
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.splitlines()
    assert [ln.split()[0] for ln in lines] == ["1", "2"]
    stub_pct = [float(re.search(r"stub ([0-9.]+) %", ln).group(1)) for ln in lines]  # type: ignore[union-attr]
    assert all(pct > 0 for pct in stub_pct), lines  # the stub streamed to someone in both layouts
