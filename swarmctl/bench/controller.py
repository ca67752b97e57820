"""`swarmctl bench controller`: the flight controller's shell at 5, 100 and 250 stub UAVs (any
of 1..250 with `--uavs`).

Per case (`--uavs`), three parts, one after the other (controller_case.py says what each
measures and how):

1. the stub: the mission's vehicles at the base, their fault channels open; one stub process
   per `--uavs-per-stub` vehicles (100: the cases up to 100 on one, 250 on three);
2. the reference: plain MAVSDK following the same streams (idle window only);
3. the controller: `Swarm` with its guards and MAVSDK, idle window, `--rounds` rounds, a cut
   link; the case ends at the controller's verdict on it (`--land`: once everyone has landed).

The map is the issue's: 200 x 200 m at 5 m (1,600 nodes), base in a corner, range 12 m; layers
0.5 m apart from 5 m (100 UAVs reach 54.5 m, 250 129.5 m). Ports are a run leased for the case
as the tests lease theirs (sitl_stub.ports): below the kernel's ephemeral range, and no other
lease on the machine (a test run beside the bench) can take one until the case is over.
Each case also says how fast the machine was before and after it (`machine_ms_*`, see
`machine_ms`): compare runs by it, not only by the clock. Measures and prints; asserts nothing
about time.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from sitl_stub.ports import lease_consecutive_udp_ports

from ..control.mavlink.runner import LOOPS, loop_name

__all__ = ["add_arguments", "main", "bench_mission", "run_case", "KEYS"]

UAVS = (5, 100, 250)  # within 10 minutes on 2 cores; with 20 and 50 (--uavs 5,20,50,100,250) 12
KEYS = ("uavs", "dispatch_ms_median", "link_loss_detect_s", "cpu_pct", "rss_mb", "telemetry_hz_min",
        "dropped_callbacks")
UAVS_PER_STUB = 100  # the cases up to 100 on one stub process, as they were measured before


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--uavs", default=",".join(map(str, UAVS)),
                   help="swarm sizes to run, comma-separated (default: %(default)s)")
    p.add_argument("--rounds", type=int, default=3, help="rounds per case (default: %(default)s)")
    p.add_argument("--speed-factor", type=float, default=1.0,
                   help="stub and mission clock speed (telemetry rates are wall-clock; default: %(default)s)")
    p.add_argument("--no-reference", action="store_true", help="skip the plain-MAVSDK reference")
    p.add_argument("--land", action="store_true",
                   help="after the link loss verdict, fly everyone home and land (minutes more a case)")
    p.add_argument("--loop", choices=LOOPS, default=None,
                   help="the event loop of the controller and the stubs (default: uvloop where installed, "
                        "as `swarmctl run` flies; asyncio's own to compare)")
    p.add_argument("--uavs-per-mavsdk", type=int, default=None,
                   help="fly at most this many UAVs on one Mavsdk instance (default: the controller's own, "
                        "100; 250 to fly them all on one, as before 2026-12-24 night)")
    p.add_argument("--uavs-per-stub", type=int, default=UAVS_PER_STUB,
                   help="split each case's fleet over stub processes of at most this many vehicles "
                        "(default: %(default)s)")


def bench_mission(n: int, base_port: int, speed_factor: float) -> str:
    # 5 m + 0.5 m a layer: 250 UAVs reach 129.5 m, above the 120 m cap the smaller cases keep
    max_altitude_m = max(120, 10 * math.ceil((5.0 + 0.5 * (n - 1) + 5.0) / 10))
    uavs = "\n".join(f"  - {{id: uav{i + 1}, sysid: {i + 1}, url: \"udpin://127.0.0.1:{base_port + i}\"}}"
                     for i in range(n))
    return f"""# swarmctl bench controller: {n} UAVs
name: bench-controller-{n}
origin: {{lat_deg: 44.4056, lon_deg: 8.9463, alt_amsl_m: 50.0}}
area: {{width_m: 200, height_m: 200}}
grid: {{spacing_m: 5}}
base: {{x_m: 2.5, y_m: 2.5}}
comm: {{range_m: 12, link_model: horizontal, max_cost: 10, obstacle_penalty: 2, penalty_radius_m: 3}}
coverage: {{beta: 1.0, min_visits: 1}}
planner: {{solver: dual-ascent, seed: 0}}
flight: {{altitude_m: 5, layer_spacing_m: 0.5, min_separation_m: 0.5, speed_m_s: 5, arrive_tolerance_m: 1.0,
         round_timeout_s: 30, max_altitude_m: {max_altitude_m}, connect_timeout_s: 30}}
sitl: {{speed_factor: {speed_factor}}}
uavs:
{uavs}
"""


def _env() -> dict[str, str]:
    # the children import the same swarmctl and sitl_stub as this process
    root = str(Path(__file__).resolve().parents[2])
    return {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}


def _part(part: str, mission: Path, *extra: str, timeout_s: float) -> dict[str, Any]:
    cmd = [sys.executable, "-m", "swarmctl.bench.controller_case", part, str(mission), *extra]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, env=_env())
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("{")]
    if done.returncode != 0 or not lines:
        tail = " | ".join(done.stderr.strip().splitlines()[-3:])
        raise RuntimeError(f"{part} exited {done.returncode}: {tail}")
    out: dict[str, Any] = json.loads(lines[-1])
    return out


def run_case(n: int, *, rounds: int, speed_factor: float, reference: bool, workdir: Path,
             rng: random.Random, attempts: int = 3, uavs_per_stub: int = UAVS_PER_STUB,
             land: bool = False, loop: str | None = None, per_mavsdk: int | None = None) -> dict[str, Any]:
    """One case; again on fresh ports when another program took one of them meanwhile (on a
    shared machine, test runs bind ports in this range too)."""
    case: dict[str, Any] = {}
    for _ in range(attempts):
        case = _attempt(n, rounds=rounds, speed_factor=speed_factor, reference=reference, workdir=workdir, rng=rng,
                        uavs_per_stub=uavs_per_stub, land=land, loop=loop, per_mavsdk=per_mavsdk)
        if "cannot listen on port" not in case.get("error", ""):
            break
    return case


def _attempt(n: int, *, rounds: int, speed_factor: float, reference: bool, workdir: Path,
             rng: random.Random, uavs_per_stub: int, land: bool, loop: str | None,
             per_mavsdk: int | None) -> dict[str, Any]:
    loop = loop or loop_name()
    stubs_n = max(1, math.ceil(n / uavs_per_stub))
    # leased and held for the whole case: ports merely free a moment ago may be a test's that it
    # leased and has not bound yet (a five-UAV patrol beside a 250-UAV bench met a sysid 90 on one)
    lease = lease_consecutive_udp_ports(n + stubs_n, rng=rng)
    base = lease.ports[0]
    controls = [base + n + i for i in range(stubs_n)]  # the last stub serves the last UAV, the cut one
    mission = workdir / f"bench-{n}.yaml"
    mission.write_text(bench_mission(n, base, speed_factor))
    stubs = [subprocess.Popen([sys.executable, "-m", "swarmctl.bench.controller_case", "stub", str(mission),
                               "--control-port", str(port), "--speed-factor", str(speed_factor),
                               "--share", f"{i}/{stubs_n}", "--loop", loop],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=_env())
             for i, port in enumerate(controls)]
    case: dict[str, Any] = {"uavs": n, "loop": loop, "machine_ms_before": machine_ms()}
    try:
        for stub in stubs:
            assert stub.stdout is not None
            if stub.stdout.readline().strip() != "ready":
                raise RuntimeError(f"the stub did not start (exit code {stub.poll()})")
        pids = ",".join(str(stub.pid) for stub in stubs)
        budget_s = 300.0 + 6.0 * n + 120.0 * rounds / speed_factor
        if reference:
            case.update(_part("reference", mission, "--stub-pid", pids, timeout_s=120.0 + n))
            time.sleep(2.0)  # the reference's ports are closed before the controller takes them
        case.update(_part("fly", mission, "--control-port", str(controls[-1]), "--stub-pid", pids,
                          "--rounds", str(rounds), "--speed-factor", str(speed_factor), "--loop", loop,
                          *(["--land"] if land else []),
                          *(["--uavs-per-mavsdk", str(per_mavsdk)] if per_mavsdk else []),
                          timeout_s=budget_s))
        if reference and case.get("reference_cpu_pct_idle"):
            case["cpu_idle_ratio"] = round(case["cpu_pct_idle"] / case["reference_cpu_pct_idle"], 2)
    except (RuntimeError, subprocess.TimeoutExpired) as exc:
        case["error"] = str(exc)
    finally:
        for stub in stubs:
            stub.send_signal(signal.SIGINT)
        for stub in stubs:
            try:
                stub.wait(20)
            except subprocess.TimeoutExpired:
                stub.kill()
                stub.wait()
        lease.release()
    case["machine_ms_after"] = machine_ms()
    return {**{k: case.get(k) for k in KEYS}, **case}


def machine_ms(repeats: int = 3) -> float:
    """This machine's speed now: the CPU time (ms, median of `repeats`) of one fixed pure-Python
    loop. A shared 2-core guest's speed moves within the hour (40 to 91 ms here, 2026-12-24:
    frequency, or a busy sibling core), and the controller's CPU share and dispatch with it (the
    same code used 30 % of a core in rounds at 41 ms and 50 % at 80-91 ms, BENCHMARKS.md).
    CPU time, not wall time, so waiting for a core does not count; measured with nothing else of
    the bench running, before and after each case."""
    times = []
    for _ in range(repeats):
        t0, acc = time.process_time(), 0
        for i in range(1_000_000):
            acc += i * i % 7
        times.append(1000.0 * (time.process_time() - t0))
    return round(sorted(times)[len(times) // 2], 1)


def _table(cases: list[dict[str, Any]]) -> str:
    cols = [("uavs", "UAVs"), ("dispatch_ms_median", "dispatch ms"), ("link_loss_detect_s", "loss s"),
            ("cpu_pct", "CPU %"), ("cpu_pct_idle", "idle CPU %"), ("reference_cpu_pct_idle", "MAVSDK ref %"),
            ("rss_mb", "RSS MB"), ("telemetry_hz_min", "min Hz"), ("dropped_callbacks", "dropped"),
            ("false_verdicts", "false"), ("stub_cpu_pct", "stub CPU %"), ("machine_ms_before", "machine ms")]
    rows = [" | ".join(h for _, h in cols)]
    for c in cases:
        rows.append(" | ".join("-" if c.get(k) is None else str(c[k]) for k, _ in cols)
                    + (f"  ({c['error']})" if "error" in c else ""))
    return "\n".join(rows)


def main(args: argparse.Namespace) -> int:
    try:
        sizes = [int(v) for v in str(args.uavs).split(",") if v.strip()]
    except ValueError:
        print(f"swarmctl bench controller: --uavs {args.uavs}: expected numbers like 5,20", file=sys.stderr)
        return 2
    if not sizes or any(not 1 <= n <= 250 for n in sizes) or args.rounds < 1 or not args.speed_factor > 0 \
            or args.uavs_per_stub < 1 or (args.uavs_per_mavsdk is not None and args.uavs_per_mavsdk < 1):
        print("swarmctl bench controller: --uavs 1..250 each, --rounds >= 1, --speed-factor > 0, "
              "--uavs-per-stub >= 1, --uavs-per-mavsdk >= 1", file=sys.stderr)
        return 2
    rng = random.Random()
    cases = []
    with tempfile.TemporaryDirectory(prefix="swarmctl-bench-") as tmp:
        for n in sizes:
            if not args.json:
                print(f"swarmctl bench controller: {n} UAVs ...", file=sys.stderr, flush=True)
            cases.append(run_case(n, rounds=args.rounds, speed_factor=args.speed_factor,
                                  reference=not args.no_reference, workdir=Path(tmp), rng=rng,
                                  uavs_per_stub=args.uavs_per_stub, land=args.land, loop=args.loop,
                                  per_mavsdk=args.uavs_per_mavsdk))
    if args.json:
        print(json.dumps({"cases": cases}, indent=1))
    else:
        print(_table(cases))
    return 1 if any("error" in c for c in cases) else 0
