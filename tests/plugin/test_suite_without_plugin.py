"""`python -m pytest -p no:sitl_stub` still runs this suite: tests/conftest.py loads the plugin
module by its module name when the entry point is off or not installed."""

from __future__ import annotations

import os
import subprocess
import sys

from tests.plugin.setup_plugin import REPO


def run_suite(*args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")}  # not this run's settings
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:sitl_stub", "-p", "no:cacheprovider", *args],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=240,
    )


def test_the_whole_suite_collects_without_errors() -> None:
    result = run_suite("--collect-only", "-q", "tests")
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert " error" not in result.stdout.splitlines()[-1]
    assert "tests/plugin/test_fleet_handle.py::" in result.stdout


def test_tests_using_px4_stub_get_it_from_the_conftest() -> None:
    result = run_suite("-q", "tests/plugin/test_fleet_handle.py::test_mistakes_raise_in_the_test_not_in_the_fleet")
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "1 passed" in result.stdout
