"""Helpers for the report tests: headless Chromium (Debian's package) and PNG checks."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
# Flags for a machine with no network and no display: no background fetches, no GPU, no sandbox
# (the tests run as root), a fresh profile each time.
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000"]

needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="chromium is not installed (Debian: apt-get install -y chromium; see the README)")


def chromium(page: Path, *extra: str, timeout_s: float = 120) -> subprocess.CompletedProcess[str]:
    """Run headless Chromium on a local page; stdout is what --dump-dom prints, stderr its log."""
    assert CHROMIUM is not None
    with tempfile.TemporaryDirectory() as profile:
        return subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *extra, page.resolve().as_uri()],
                              capture_output=True, text=True, timeout=timeout_s, check=False,
                              env={**os.environ, "HOME": profile})


def console_lines(stderr: str) -> list[str]:
    """Every line the page wrote to its console (errors, uncaught exceptions and logs alike): our
    pages write nothing, so any line is a fault."""
    return [line for line in stderr.splitlines() if ":CONSOLE" in line or "Uncaught" in line]


def png_pixels(path: Path) -> np.ndarray:
    from matplotlib import image

    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return np.asarray(image.imread(path))


def assert_not_blank(path: Path, min_inked: float = 0.02) -> None:
    """A real picture: many colours, and a good share of pixels that are not the background."""
    px = png_pixels(path)[..., :3]
    background = np.median(px.reshape(-1, 3), axis=0)
    inked = np.abs(px - background).max(axis=-1) > 0.1
    assert inked.mean() > min_inked, f"{path}: only {inked.mean():.1%} of the pixels differ from the background"
    assert len(np.unique((px.reshape(-1, 3) * 255).astype(np.uint8), axis=0)) > 50, f"{path}: too few colours"
