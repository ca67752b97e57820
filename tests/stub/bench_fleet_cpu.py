"""Measure the stub's CPU with N vehicles flown by one MAVSDK ground station (not a test).

    python3 tests/stub/bench_fleet_cpu.py --count 100 [--speed-factor 1] [--seconds 20]

Runs `python -m sitl_stub` as a subprocess (so its CPU is its own), connects one Mavsdk with
one udpin connection per vehicle, arms and takes off all of them, sends each a goto, and reads
the stub's utime+stime from /proc over the flying window.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from tests.conftest import free_udp_ports  # noqa: E402
from tests.stub.mavsdk_helpers import bounded, ground_station, offset_deg  # noqa: E402
from tests.stub.ports import consecutive_free_ports  # noqa: E402


def cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


async def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--count", type=int, default=100)
    parser.add_argument("--speed-factor", type=float, default=1.0)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--stream-profile", default="onboard", help="the stub's --stream-profile")
    args = parser.parse_args()
    base = consecutive_free_ports(free_udp_ports, args.count)
    stub = subprocess.Popen(
        [sys.executable, "-m", "sitl_stub", "--count", str(args.count), "--base-port", str(base),
         "--speed-factor", str(args.speed_factor), "--stream-profile", args.stream_profile],
        cwd=Path(__file__).resolve().parents[2],
    )
    try:
        time.sleep(1.0)
        idle0 = cpu_s(stub.pid)
        time.sleep(5.0)
        print(f"stub idle, no GCS: {(cpu_s(stub.pid) - idle0) / 5.0 * 100:.1f}% of one core")
        ports = [base + i for i in range(args.count)]
        start = time.monotonic()
        async with ground_station(ports, timeout_s=30.0) as (_, drones):
            print(f"discovered {len(drones)} systems in {time.monotonic() - start:.2f} s")
            await asyncio.gather(*(bounded(d.action.set_takeoff_altitude(10.0), 20) for d in drones.values()))
            await asyncio.gather(*(bounded(d.action.arm(), 20) for d in drones.values()))
            await asyncio.gather(*(bounded(d.action.takeoff(), 20) for d in drones.values()))
            await asyncio.sleep(12.0 / args.speed_factor)
            homes = await asyncio.gather(*(bounded(d.telemetry.home(), 20) for d in drones.values()))
            await asyncio.gather(
                *(
                    bounded(d.action.goto_location(
                        *offset_deg(h.latitude_deg, h.longitude_deg, 200.0, 0.0), h.absolute_altitude_m + 10.0, 0.0
                    ), 20)
                    for d, h in zip(drones.values(), homes, strict=True)
                )
            )
            c0, g0, t0 = cpu_s(stub.pid), cpu_s(os.getpid()), time.monotonic()
            await asyncio.sleep(args.seconds)
            used, gcs_used = cpu_s(stub.pid) - c0, cpu_s(os.getpid()) - g0
            wall = time.monotonic() - t0
            print(f"stub flying {len(drones)} vehicles with a MAVSDK GCS ({args.stream_profile}): "
                  f"{used / wall * 100:.1f}% of one core over {wall:.1f} s; "
                  f"the MAVSDK GCS itself {gcs_used / wall * 100:.1f}%")
            positions = await asyncio.gather(*(bounded(d.telemetry.position(), 20) for d in drones.values()))
            airborne = sum(1 for p in positions if p.relative_altitude_m > 9.0)
            print(f"{airborne}/{len(drones)} vehicles at 10 m")
    finally:
        stub.send_signal(2)
        print(f"stub exit code on SIGINT: {stub.wait(10)}")


if __name__ == "__main__":
    asyncio.run(main())
