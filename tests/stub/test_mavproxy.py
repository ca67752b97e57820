"""The real MAVProxy (`mavproxy.py`, a subprocess, headless: commands on stdin, no console, no
map, no state files) against one stub vehicle: the whole parameter list, PX4 mode names, arm /
disarm, and a QGC WPL 110 mission loaded with `wp load` and read back with `wp list`.

Each step is checked twice: in what MAVProxy prints and in the vehicle's true state."""

from __future__ import annotations

import asyncio
import re
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from pymavlink import mavutil

from sitl_stub import Fleet, grid_specs
from sitl_stub.vehicle.param_table import PX4_PARAMS
from sitl_stub.wire.modes import FlightMode

pytest.importorskip("MAVProxy", reason="MAVProxy is not installed (pip install MAVProxy, in the test extra)")

HOME = (47.397742, 8.545594, 488.0)
# QGC WPL 110: seq, current, frame, command, p1..p4, x (lat), y (lon), z, autocontinue.
# Item 0 is home (MAVProxy's convention; PX4 keeps it as an ordinary item), then a takeoff and two waypoints.
MISSION = [
    (0, 1, 0, 16, 0.0, 0.0, 0.0, 0.0, HOME[0], HOME[1], HOME[2], 1),
    (1, 0, 3, 22, 0.0, 0.0, 0.0, 0.0, HOME[0], HOME[1], 10.0, 1),
    (2, 0, 3, 16, 0.0, 0.0, 0.0, 0.0, 47.3980, 8.5456, 15.0, 1),
    (3, 0, 3, 16, 0.0, 0.0, 0.0, 0.0, 47.3980, 8.5460, 20.0, 1),
]


def _mavproxy_command() -> list[str]:
    # The MAVProxy of this interpreter (a `mavproxy.py` on PATH may belong to another one).
    return [sys.executable, "-m", "MAVProxy.mavproxy"]


class MavProxy:
    """mavproxy.py with stdin / stdout pipes; `expect` waits (bounded) for a line matching a pattern."""

    def __init__(self, proc: asyncio.subprocess.Process) -> None:
        self.proc = proc
        self.lines: list[str] = []
        self._seen = 0  # lines before this index were consumed by an earlier expect()
        self._reader = asyncio.create_task(self._read())

    async def _read(self) -> None:
        assert self.proc.stdout is not None
        async for raw in self.proc.stdout:
            self.lines.append(raw.decode(errors="replace").rstrip())

    async def send(self, command: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(command.encode() + b"\n")
        await self.proc.stdin.drain()

    async def expect(self, pattern: str, timeout_s: float) -> re.Match[str]:
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        while True:
            for index in range(self._seen, len(self.lines)):
                match = regex.search(self.lines[index])
                if match:
                    self._seen = index + 1
                    return match
            if time.monotonic() > deadline or self._reader.done():
                tail = "\n".join(self.lines[-40:])
                raise AssertionError(f"MAVProxy never printed /{pattern}/ within {timeout_s} s; output:\n{tail}")
            await asyncio.sleep(0.05)

    async def close(self) -> None:
        """End of input: MAVProxy's input loop sees EOF and shuts down cleanly ("exit" needs the
        requireexit setting)."""
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        try:
            await asyncio.wait_for(self.proc.wait(), 10.0)
        except TimeoutError:
            self.proc.kill()
            await self.proc.wait()
        await asyncio.wait_for(self._reader, 5.0)


async def _until(predicate: Callable[[], bool], timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s} s waiting for: {what}")
        await asyncio.sleep(0.05)


async def _set_mode(mp: MavProxy, name: str) -> None:
    """`mode NAME`; MAVProxy 1.8.75 with pymavlink 2.4.50 hands the px4_map tuple to set_mode() and
    fails ("required argument is not a float") against any PX4, so then send what pymavlink's
    set_mode_px4() means to send (DO_SET_MODE base_mode, main mode, sub mode) with `long`."""
    await mp.send(f"mode {name}")
    # A marker: commands run in order, so the mode command's own output is printed before this.
    await mp.send(f"marker_{name}")
    await mp.expect(rf"Unknown command 'marker_{name}'", 5.0)
    if any("ERROR in command ['" + name + "']" in line for line in mp.lines):
        base_mode, main_mode, sub_mode = mavutil.px4_map[name]
        await mp.send(f"long DO_SET_MODE {base_mode} {main_mode} {sub_mode}")
        await mp.expect(r"Got COMMAND_ACK: DO_SET_MODE: ACCEPTED", 5.0)


def _write_wpl(path: Path) -> None:
    rows = ["QGC WPL 110"]
    for seq, cur, frame, cmd, p1, p2, p3, p4, lat, lon, alt, auto in MISSION:
        rows.append(f"{seq}\t{cur}\t{frame}\t{cmd}\t{p1}\t{p2}\t{p3}\t{p4}\t{lat:.8f}\t{lon:.8f}\t{alt:.6f}\t{auto}")
    path.write_text("\n".join(rows) + "\n")


@pytest.mark.slow
async def test_mavproxy_params_modes_arming_and_waypoints(udp_ports, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    (port,) = udp_ports(1)
    wpl = tmp_path / "mission.txt"
    _write_wpl(wpl)
    async with Fleet(grid_specs(1, base_port=port, home=HOME), speed_factor=1.0) as fleet:
        proc = await asyncio.create_subprocess_exec(
            *_mavproxy_command(), f"--master=udpin:127.0.0.1:{port}", "--no-state", "--target-system=1",
            stdin=asyncio.subprocess.PIPE, stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.STDOUT,
            cwd=tmp_path, env={"HOME": str(tmp_path), "PATH": "/usr/bin:/bin", "PYTHONUNBUFFERED": "1"},
        )
        mp = MavProxy(proc)
        try:
            await mp.expect(r"Detected vehicle 1:1", 15.0)
            await mp.expect(r"Mode LOITER", 5.0)  # the stub boots in HOLD (AUTO.LOITER), as PX4 does

            # The whole table. MAVProxy first asks for @PARAM/param.pck over MAVLink FTP; PX4 main
            # (and the stub) serves it, but in its one session, 0, while MAVProxy 1.8.75 picks a
            # random session of its own (ArduPilot's convention) and drops replies for any other:
            # its open times out (~11 s) and it falls back to PARAM_REQUEST_LIST, as against PX4.
            await mp.send("param fetch")
            got = await mp.expect(r"Received (\d+) parameters", 40.0)
            assert int(got.group(1)) == len(PX4_PARAMS)
            # FTP requests without a session: PX4's answers reach MAVProxy.
            await mp.send("ftp list /")
            # the listing may start on the prompt's line ("LOITER>  D log"), as MAVProxy prints it
            await mp.expect(r"^(?:\S+>)?\s*D log", 10.0)
            await mp.send("ftp get /fs/microsd/nothing.txt")
            await mp.expect(r"ftp open failed", 10.0)  # NAK FileNotFound, at once
            await mp.send("param show MIS_TAKEOFF_ALT")
            value = await mp.expect(r"MIS_TAKEOFF_ALT\s+(\S+)", 5.0)
            assert float(value.group(1)) == pytest.approx(2.5)
            await mp.send("param set MPC_XY_CRUISE 7")
            await _until(lambda: fleet.vehicle(1).params["MPC_XY_CRUISE"] == 7.0, 5.0, "MPC_XY_CRUISE set")
            await mp.send("param fetch MPC_XY_CRUISE")  # one PARAM_REQUEST_READ, its answer printed
            await mp.expect(r"^MPC_XY_CRUISE = 7\.0+$", 5.0)

            # PX4 mode names as pymavlink's px4_map has them (there is no GUIDED on PX4).
            for name, mode in (("POSCTL", FlightMode.POSCTL), ("ALTCTL", FlightMode.ALTCTL),
                               ("LOITER", FlightMode.HOLD)):
                await _set_mode(mp, name)
                await mp.expect(rf"Mode {name}$", 5.0)
                assert fleet.state(1).mode is mode
            await mp.send("mode GUIDED")
            await mp.expect(r"Unknown mode GUIDED", 5.0)

            # wp load, then wp list: the same items come back from the vehicle.
            await mp.send(f"wp load {wpl}")
            await mp.expect(rf"Loaded {len(MISSION)} waypoints", 15.0)
            assert len(fleet.vehicle(1).commander.nav.store.lists[0]) == len(MISSION)
            await mp.send("wp list")
            await mp.expect(rf"Requesting {len(MISSION)} waypoints", 10.0)
            for _seq, _cur, frame, cmd, _p1, _p2, _p3, _p4, lat, lon, alt, _auto in MISSION:
                row = await mp.expect(rf"^{cmd} {frame} (\S+) (\S+) (\S+) p1=", 10.0)
                assert float(row.group(1)) == pytest.approx(lat, abs=1e-7)
                assert float(row.group(2)) == pytest.approx(lon, abs=1e-7)
                assert float(row.group(3)) == pytest.approx(alt, abs=1e-3)

            await mp.send("arm throttle")
            await mp.expect(r"COMPONENT_ARM_DISARM: ACCEPTED", 5.0)
            await mp.expect(r"^ARMED", 5.0)
            assert fleet.state(1).armed
            await mp.send("disarm")
            await mp.expect(r"^DISARMED", 5.0)
            assert not fleet.state(1).armed
        finally:
            await mp.close()
            print("\n".join(mp.lines))  # shown by pytest on failure
