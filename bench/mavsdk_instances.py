"""What MAVSDK itself costs for an idle fleet on one `Mavsdk` instance against several, in one run.

A stub fleet of `--uavs` vehicles on the ground (`python -m sitl_stub`, the trimmed `fleet`
stream profile) is connected to plainly, one `udpin` connection per vehicle, with no guards in
between: on one instance, then split into `k` instances of consecutive blocks (as
control/mavlink/mavsdk_link.py's `mavsdk_groups` splits a mission). Once every vehicle is
connected and a settle has passed, the CPU time of this process (MAVSDK's threads and all) and
of the stub is taken over `--window-s`. Every System of an instance pings every connection of
it, N^2 / 5 pings a second, so more instances mean fewer pings. Repeats alternate the layouts,
so a shared machine's speed, which moves within minutes, falls on each alike; prints each
layout's median and the ratio to one instance.

    python3 bench/mavsdk_instances.py [--uavs 250] [--instances 1 3] [--window-s 20] [--repeats 2]
"""

from __future__ import annotations

import argparse
import asyncio
import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from sitl_stub.ports import lease_consecutive_udp_ports  # noqa: E402
from swarmctl.control.mavlink.mavsdk_link import _MavsdkLog, ground_station, mavsdk_groups  # noqa: E402
from swarmctl.control.mavlink.runner import DaemonCalls  # noqa: E402


def _cpu_s(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime + stime


async def measure(n: int, k: int, window_s: float, settle_s: float = 5.0) -> tuple[float, float]:
    """(this process's CPU %, the stub's CPU %) over the window, the fleet on k instances."""
    asyncio.get_running_loop().set_default_executor(DaemonCalls())
    lease = lease_consecutive_udp_ports(n)  # held to the end: another lessee keeps off these ports
    base = lease.ports[0]
    stub = subprocess.Popen([sys.executable, "-m", "sitl_stub", "--count", str(n), "--base-port", str(base),
                             "--stream-profile", "fleet"], cwd=REPO, stderr=subprocess.DEVNULL)
    instances = []
    try:
        for group in mavsdk_groups(n, -(-n // k), mirrored=False):
            instance = ground_station()
            instances.append(instance)
            for i in group:
                await instance.add_any_connection(f"udpin://127.0.0.1:{base + i}")
        deadline = time.monotonic() + 60.0 + n / 5
        while True:
            connected = 0
            for instance in instances:
                for system in await instance.get_systems():
                    connected += bool(await system.is_connected())
            if connected >= n:
                break
            if time.monotonic() > deadline:
                raise RuntimeError(f"only {connected} of {n} vehicles connected")
            await asyncio.sleep(0.5)
        await asyncio.sleep(settle_s)
        own0, stub0, t0 = _cpu_s(os.getpid()), _cpu_s(stub.pid), time.monotonic()
        await asyncio.sleep(window_s)
        own1, stub1, t1 = _cpu_s(os.getpid()), _cpu_s(stub.pid), time.monotonic()
        return 100 * (own1 - own0) / (t1 - t0), 100 * (stub1 - stub0) / (t1 - t0)
    finally:
        for instance in instances:
            instance.destroy()
        stub.send_signal(signal.SIGINT)
        stub.wait(20)
        lease.release()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="bench/mavsdk_instances.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--uavs", type=int, default=250)
    p.add_argument("--instances", type=int, nargs="+", default=[1, 3])
    p.add_argument("--window-s", type=float, default=20.0)
    p.add_argument("--repeats", type=int, default=2)
    args = p.parse_args(argv)
    from mavsdk import logging as mavsdk_logging

    mavsdk_logging.log_subscribe(_MavsdkLog.route)  # MAVSDK's log off the terminal, as the hub does
    seen: dict[int, list[tuple[float, float]]] = {k: [] for k in args.instances}
    for _ in range(args.repeats):
        for k in args.instances:
            seen[k].append(asyncio.run(measure(args.uavs, k, args.window_s)))
    first = statistics.median(c for c, _ in seen[args.instances[0]])
    for k, runs in seen.items():
        own = statistics.median(c for c, _ in runs)
        ratio = f"{own / first:.2f}" if first > 0 else "n/a"  # a tiny fleet's window may see no tick
        print(f"{k} instance(s): MAVSDK process {own:.1f} % of a core (runs {', '.join(f'{c:.1f}' for c, _ in runs)}), "
              f"stub {statistics.median(s for _, s in runs):.1f} %; ratio to {args.instances[0]}: {ratio}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
