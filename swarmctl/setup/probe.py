"""What `swarmctl doctor` reads from this machine (the I/O half of its checks): the Python and
packages installed, whether MAVSDK's native library loads, which optional parts are present,
and which process holds a UDP port (Linux's /proc; elsewhere it cannot say)."""

from __future__ import annotations

import importlib.metadata as md
import importlib.util
import os
import shutil
import sys
from pathlib import Path

from packaging.requirements import InvalidRequirement, Requirement

from .checks import MIN_PYTHON, Check

__all__ = ["environment_checks", "port_holder"]

_INSTALL = "python3 -m pip install -e . (or pip install swarmctl) in this environment"


def _python() -> Check:
    v = sys.version_info
    text = f"{v.major}.{v.minor}.{v.micro} ({sys.executable})"
    if (v.major, v.minor) >= MIN_PYTHON:
        return Check("ok", "python", text)
    return Check("FAIL", "python", f"{text}: older than {'.'.join(map(str, MIN_PYTHON))}", "a newer Python")


def _packages() -> list[Check]:
    try:
        reqs = md.requires("swarmctl") or []
    except md.PackageNotFoundError:
        return [Check("FAIL", "swarmctl", "not installed as a package", _INSTALL)]
    out = [Check("ok", "swarmctl", md.version("swarmctl"))]
    for text in reqs:
        try:
            req = Requirement(text)
        except InvalidRequirement:
            continue
        if req.marker is not None and "extra" in str(req.marker):
            continue  # extras are the optional checks' business
        try:
            have = md.version(req.name)
        except md.PackageNotFoundError:
            out.append(Check("FAIL", req.name, f"missing (swarmctl needs {req})", _INSTALL))
            continue
        if req.specifier and not req.specifier.contains(have, prereleases=True):
            out.append(Check("FAIL", req.name, f"{have}, swarmctl needs {req.specifier}", f"pip install '{req}'"))
        else:
            out.append(Check("ok", req.name, have))
    return out


def _mavsdk_native() -> Check:
    try:
        from ..control.mavlink.mavsdk_link import native_library_path

        return Check("ok", "mavsdk native library", f"loads ({native_library_path()})")
    except Exception as exc:  # noqa: BLE001 - whatever stops it loading is the verdict
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        return Check("FAIL", "mavsdk native library", f"does not load: {first}",
                     "pip install --force-reinstall 'mavsdk>=4.1,<5' (its wheel carries libcmavsdk for this platform)")


def _optional() -> list[Check]:
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    found = {
        "chromium (report screenshots, report tests)": (chromium, "apt-get install -y chromium"),
        "dask distributed (simulate --cluster)": (importlib.util.find_spec("distributed") and "installed",
                                                  "pip install 'swarmctl[cluster]'"),
        "foxglove-sdk (run --foxglove)": (importlib.util.find_spec("foxglove") and "installed",
                                          "pip install 'swarmctl[foxglove]'"),
        "rich (the live status console)": (importlib.util.find_spec("rich") and "installed", "pip install rich"),
    }
    return [Check("ok", name, str(where)) if where else Check("note", name, "not found (optional)", fix)
            for name, (where, fix) in found.items()]


def environment_checks() -> list[Check]:
    return [_python(), *_packages(), _mavsdk_native(), *_optional()]


def port_holder(port: int) -> str | None:
    """'pid 123 (python3 -m sitl_stub ...)' for the process with a UDP socket bound on `port`, or
    None when /proc cannot tell (not Linux, or another user's process)."""
    inodes: set[str] = set()
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            rows = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            cols = row.split()
            if len(cols) > 9 and int(cols[1].rsplit(":", 1)[1], 16) == port:
                inodes.add(cols[9])
    if not inodes:
        return None
    wanted = {f"socket:[{i}]" for i in inodes}
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            fds = os.listdir(f"/proc/{pid}/fd")
            if any(os.readlink(f"/proc/{pid}/fd/{fd}") in wanted for fd in fds):
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace").strip()
                return f"pid {pid} ({cmd[:80]})"
        except OSError:
            continue
    return None
