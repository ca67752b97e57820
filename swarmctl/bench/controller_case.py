"""One case of `swarmctl bench controller`, each part in its own process (controller.py runs them).

    python -m swarmctl.bench.controller_case stub MISSION --control-port P [--speed-factor F] [--share I/K]
    python -m swarmctl.bench.controller_case fly MISSION --control-port P --stub-pid PID[,PID...] [--rounds R]
    python -m swarmctl.bench.controller_case reference MISSION --stub-pid PID[,PID...]

`stub` runs the bundled stub for the mission (as `swarmctl sitl` does) with its fault channel on
`P`, and prints `ready` once its sockets are open; with `--share I/K` only the I-th of K
consecutive shares of the mission's UAVs (one stub process per share, each vehicle on its
spot of the whole fleet: headroom for a round's burst, one Python loop per share). `fly`'s `P`
is the fault channel of the stub that serves the mission's last UAV (the one whose link is cut).
`fly` flies the real controller (Swarm, its guards and MAVSDK) against them and prints one JSON line of measurements:

- idle: connected, on the ground, supervisors running, no round: the shell's cost of 10 Hz
  telemetry alone (`IDLE_WALL_S`);
- rounds: `--rounds` rounds with every goto of a round sent at once (`round_exec.TRANSITION =
  "legacy"`: the chain rule flies moves in stages, so its gotos are not one burst); dispatch is
  plan ready (RoundPlanned) -> every goto of that round acknowledged (a goto is DO_REPOSITION,
  after a DO_SET_MODE to hold when the vehicle is not holding), its spread the first goto sent
  -> the last; split at the guards (the last goto called, the last command passed toward the
  vehicles, the last ack passed back to MAVSDK, the last goto returned) with the commands a
  goto took; a round's burst is the gotos started before it is over (`bursts`); and the loop's
  lag over the rounds (how late a 10 ms sleeper wakes: a garbage collection or any other
  stall of the loop shows there);
- link loss: once the last round is done, one UAV's link is cut at the stub (both directions,
  `LINK_CUT_WALL_S`) while the swarm flies home; the time until the controller's verdict for
  it is not "ok" (MAVSDK's 3 s without HEARTBEAT plus the shell's 2 s grace, by design).
  A UAV taken out before that cut is a false verdict. The run ends at that verdict (nothing
  after it is measured; the vehicles are still flying home when the stub stops); `--land`
  flies everyone home and lands them first (minutes at 100 UAVs and more: 129.5 m down).

CPU is utime + stime from /proc over a window divided by its wall time (100 = one core), for
the controller process (its loop thread and its other threads: MAVSDK's, the blocking calls',
the planner's) and for the stub process. `reference` is plain MAVSDK (one `Mavsdk`, one
`udpin` connection per vehicle, `TelemetryAsync.subscribe_*` for the same values the shell
reads) over the same idle window: the reference the shell is measured against in the same run.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import socket
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..control.mavlink.runner import LOOPS, loop_factory, settle_process

IDLE_SETTLE_WALL_S = 4.0  # rates set, guards pinned, before the idle window opens
IDLE_WALL_S = 10.0
POLL_WALL_S = 0.05
LINK_CUT_WALL_S = 15.0
DRAIN_WALL_S = 5.0  # MAVSDK gives up on a command after 2 s; a goto is two
LAG_TICK_WALL_S = 0.01  # the loop-lag probe's sleep in the rounds (loop_lag_ms_*)
BURST_WALL_S = 2.0  # gotos started this soon after their plan belong to its burst


def cpu_s(stat: Path) -> float:
    fields = stat.read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def status_kb(pid: int, key: str) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1])
    return 0


@dataclass
class CpuWindow:
    """CPU of this process (its main thread apart) and of the stub processes over one wall window."""

    stub_pids: list[int]
    t0: float = 0.0
    own0: float = 0.0
    main0: float = 0.0
    stub0: float = 0.0

    def _stubs_s(self) -> float:
        return sum(cpu_s(Path(f"/proc/{pid}/stat")) for pid in self.stub_pids)

    def start(self) -> CpuWindow:
        self.t0 = time.monotonic()
        self.own0, self.main0 = cpu_s(Path("/proc/self/stat")), cpu_s(Path(f"/proc/self/task/{os.getpid()}/stat"))
        self.stub0 = self._stubs_s()
        return self

    def stop(self) -> dict[str, float]:
        wall = time.monotonic() - self.t0
        own = cpu_s(Path("/proc/self/stat")) - self.own0
        main = cpu_s(Path(f"/proc/self/task/{os.getpid()}/stat")) - self.main0
        stub = self._stubs_s() - self.stub0

        def pct(v: float) -> float:
            return round(100 * v / wall, 1) if wall > 0 else 0.0

        return {"cpu_pct": pct(own), "cpu_pct_loop": pct(main), "cpu_pct_threads": pct(own - main),
                "stub_cpu_pct": pct(stub), "wall_s": round(wall, 1)}


def min_rate_hz(before: dict[str, int], after: dict[str, int], wall_s: float) -> float | None:
    rates = [(after[u] - before[u]) / wall_s for u in before if u in after]
    return round(min(rates), 2) if rates and wall_s > 0 else None


# --- the stub ---------------------------------------------------------------------------------
def stub_share(uav_ids: list[str], part: int, parts: int) -> list[str]:
    """The UAVs stub `part` of `parts` serves: consecutive runs, the first ones one longer."""
    size, extra = divmod(len(uav_ids), parts)
    start = part * size + min(part, extra)
    return uav_ids[start:start + size + (1 if part < extra else 0)]


async def run_stub(mission_path: str, control_port: int, speed_factor: float | None, part: int = 0,
                   parts: int = 1) -> int:
    import signal

    from sitl_stub.control import ControlChannel

    from ..control.sitl import fleet_for_mission
    from ..world import load_world

    mission = load_world(mission_path).mission
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    # The bench measures the controller's own costs on a chain planned on the map plane, which
    # the stub's radio medium would break in the air: off until the controller plans 3-D links.
    only = stub_share(list(mission.uav_ids), part, parts)
    async with fleet_for_mission(mission, speed_factor=speed_factor, radio=False, only=only) as fleet:
        channel = await ControlChannel.open(fleet, control_port)
        print("ready", flush=True)
        try:
            await stop.wait()
        finally:
            channel.close()
    return 0


async def stub_request(port: int, request: dict[str, Any], timeout_s: float = 5.0) -> dict[str, Any]:
    loop = asyncio.get_running_loop()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.setblocking(False)
        s.connect(("127.0.0.1", port))
        await loop.sock_sendall(s, json.dumps(request).encode())
        reply = await asyncio.wait_for(loop.sock_recv(s, 65536), timeout_s)
    out: dict[str, Any] = json.loads(reply)
    return out


# --- the controller -----------------------------------------------------------------------------
@dataclass
class Timings:
    gotos: list[tuple[float, float, bool]] = field(default_factory=list)  # (start, end) wall s, accepted
    goto_sysids: list[int] = field(default_factory=list)  # the vehicle of each of `gotos`
    refusals: list[str] = field(default_factory=list)  # "sysid N: why" of each goto not accepted
    commands_out: dict[int, list[float]] = field(default_factory=dict)  # by sysid: commands the guard passed on
    acks_in: dict[int, list[float]] = field(default_factory=dict)  # by sysid: COMMAND_ACKs it passed to MAVSDK


_COMMAND_INT, _COMMAND_LONG, _COMMAND_ACK = 75, 76, 77


def _msgid_of(data: bytes) -> int:
    """The message id of the first MAVLink 2 frame of a datagram (-1 if not MAVLink 2)."""
    return data[7] | data[8] << 8 | data[9] << 16 if len(data) >= 10 and data[0] == 0xFD else -1


def tap_guard(guard: Any, sysid: int, timings: Timings) -> None:
    """Note when the guard passes a command toward the vehicle and an ack back to MAVSDK (the
    guard wakes for each datagram anyway; this reads three bytes of it)."""
    to_vehicle, to_mavsdk = guard.from_mavsdk, guard.from_vehicle
    out, acks = timings.commands_out.setdefault(sysid, []), timings.acks_in.setdefault(sysid, [])

    def from_mavsdk(data: bytes, source: Any) -> None:
        to_vehicle(data, source)
        if _msgid_of(data) in (_COMMAND_INT, _COMMAND_LONG):
            out.append(time.monotonic())

    def from_vehicle(data: bytes, source: Any) -> None:
        to_mavsdk(data, source)
        if _msgid_of(data) == _COMMAND_ACK:
            acks.append(time.monotonic())

    guard.from_mavsdk, guard.from_vehicle = from_mavsdk, from_vehicle


def timing_hub_factory(timings: Timings, links: dict[str, Any], per_mavsdk: int | None = None) -> Any:
    """The controller's hub with its gotos and guards timed; `per_mavsdk`: UAVs a Mavsdk instance
    at most (None: the hub's own, SYSTEMS_PER_MAVSDK)."""
    from ..control.mavlink.mavsdk_link import SYSTEMS_PER_MAVSDK, MavsdkHub, MavsdkUavLink

    class TimedLink(MavsdkUavLink):
        async def goto(self, lat_deg: float, lon_deg: float, alt_amsl_m: float, yaw_deg: float) -> None:
            t0 = time.monotonic()
            ok = False
            try:
                await super().goto(lat_deg, lon_deg, alt_amsl_m, yaw_deg)
                ok = True
            except BaseException as exc:  # noted, and raised on as it came
                timings.refusals.append(f"sysid {self.sysid}: {type(exc).__name__} {exc}"[:120])
                raise
            finally:
                timings.gotos.append((t0, time.monotonic(), ok))
                timings.goto_sysids.append(self.sysid)

    @dataclass
    class TimingHub(MavsdkHub):
        link_type = TimedLink

        def _link(self, uav: str, sysid: int, system: Any) -> MavsdkUavLink:
            link = super()._link(uav, sysid, system)
            links[uav] = link
            return link

        async def connect(self) -> tuple[dict[str, Any], list[str]]:
            out = await super().connect()
            for uav, guard in self._guards.items():
                tap_guard(guard, self.mission.uav(uav).sysid, timings)
            return out

    def make(mission: Any, clock: Any) -> Any:
        return TimingHub(mission, clock, systems_per_mavsdk=per_mavsdk or SYSTEMS_PER_MAVSDK)
    return make


def bursts(plans_wall: list[float], ends_wall: list[float], starts_wall: list[float]) -> list[tuple[float, list[int]]]:
    """Per round: its plan's wall time and the gotos of its burst (indices into `starts_wall`):
    those started within `BURST_WALL_S` of the plan and before the round is over (the first
    after the plan of `ends_wall`, the rounds' completions, and the next plan). A round flown
    in less than `BURST_WALL_S` must not count the next round's gotos as its own: its dispatch
    would be the next one's plus the time between."""
    out = []
    for t in plans_wall:
        end = min([t + BURST_WALL_S, *(e for e in (*ends_wall, *plans_wall) if e > t)])
        burst = [i for i, s in enumerate(starts_wall) if t <= s < end]
        if burst:
            out.append((t, burst))
    return out


def dispatch_ms(plans_wall: list[float], ends_wall: list[float],
                gotos: list[tuple[float, float, bool]]) -> list[tuple[float, float]]:
    """Per round (ms): plan ready -> the last goto of its burst acknowledged, and the spread of
    the burst's sends (first goto sent -> last goto sent)."""
    out = []
    for t, burst in bursts(plans_wall, ends_wall, [g[0] for g in gotos]):
        starts = [gotos[i][0] for i in burst]
        out.append((round(1000 * (max(gotos[i][1] for i in burst) - t), 1),
                    round(1000 * (max(starts) - min(starts)), 1)))
    return out


def dispatch_split(plans_wall: list[float], ends_wall: list[float], timings: Timings) -> dict[str, Any]:
    """Where a round's dispatch goes, at the guards (medians over rounds, ms after plan ready):
    the last goto called, the last of their commands passed toward the vehicles, the last ack
    passed back to MAVSDK, the last goto returned; and the commands a goto took (1: DO_REPOSITION
    alone, 2: DO_SET_MODE to hold first; more: retransmissions, or another command to that
    vehicle meanwhile)."""
    keys = ("called", "out", "acked", "returned")
    rows: list[list[float | None]] = []  # per round, ms after its plan, in the order of `keys`
    per_goto: list[int] = []
    for t, indices in bursts(plans_wall, ends_wall, [g[0] for g in timings.gotos]):
        burst = [(timings.gotos[i], timings.goto_sysids[i]) for i in indices]
        outs, acks = [], []
        for (start, end, _), sysid in burst:
            mine = [w for w in timings.commands_out.get(sysid, []) if start <= w <= end]
            per_goto.append(len(mine))
            outs += mine
            acks += [w for w in timings.acks_in.get(sysid, []) if start <= w <= end]
        rows.append([1000 * (max(values) - t) if values else None
                     for values in ([g[0] for g, _ in burst], outs, acks, [g[1] for g, _ in burst])])
    out: dict[str, Any] = {}
    for k, column in zip(keys, list(zip(*rows, strict=True)) or [()] * len(keys), strict=True):
        seen = [v for v in column if v is not None]
        out[f"dispatch_last_{k}_ms_median"] = round(statistics.median(seen), 1) if seen else None
    # each round's called / out / acked / returned: a slow one's why
    out["dispatch_split_rounds"] = [[None if v is None else round(v, 1) for v in row] for row in rows]
    out["commands_per_goto"] = round(statistics.mean(per_goto), 2) if per_goto else None
    return out


async def fly(mission_path: str, control_port: int, stub_pids: list[int], rounds: int,
              speed_factor: float, land: bool = False, per_mavsdk: int | None = None) -> dict[str, Any]:
    from ..control import events as ev
    from ..control import round_exec
    from ..control.clock import ScaledClock
    from ..control.mavlink import mavsdk_link
    from ..control.swarm import Swarm
    from ..core import kernels
    from ..world import load_world

    round_exec.TRANSITION = "legacy"  # every goto of a round at once (see the module's docstring)
    # the planner's kernels compiled (or their cache loaded) now: on a fresh clone the first case's
    # compile ran in the idle window, 21 % of a core for 5 UAVs against 0.1 with the cache warm
    kernels.warm()
    world = load_world(mission_path)
    settle_process()  # as run_flight does once the mission is loaded (`swarmctl run`)
    n = len(world.mission.uavs)
    victim = world.mission.uavs[-1]
    timings, links = Timings(), dict[str, Any]()
    clock = ScaledClock(speed_factor)
    swarm = Swarm(world, clock=clock, hub_factory=timing_hub_factory(timings, links, per_mavsdk), max_rounds=rounds,
                  plan_in_thread=True)
    result: dict[str, Any] = {"uavs": n}
    t_connect = time.monotonic()
    async with swarm:
        result["connect_s"] = round(time.monotonic() - t_connect, 1)
        result["mavsdk_instances"] = getattr(swarm._hub, "instances", None)
        await asyncio.sleep(IDLE_SETTLE_WALL_S)
        fixes0 = {u: link.telemetry().position_fixes for u, link in links.items()}
        win = CpuWindow(stub_pids).start()
        await asyncio.sleep(IDLE_WALL_S)
        idle = win.stop()
        fixes1 = {u: link.telemetry().position_fixes for u, link in links.items()}
        result.update({f"{k}_idle": v for k, v in idle.items() if k != "wall_s"})
        result["telemetry_hz_min_idle"] = min_rate_hz(fixes0, fixes1, idle["wall_s"])
        plans_wall: list[float] = []
        ends_wall: list[float] = []  # each round's completion: the end of its burst (bursts())
        taken_out: list[tuple[str, str]] = []
        cut: dict[str, float] = {}
        window: dict[str, Any] = {}
        phases: dict[str, float] = {"connect_s": result["connect_s"], "idle_s": IDLE_SETTLE_WALL_S + idle["wall_s"]}
        t_run = time.monotonic()

        async def watch() -> None:
            async for e in swarm.events():
                # the event's own time, not its arrival here: the bus may hand it over late
                e_wall = e.t_s / clock.speed_factor + (time.monotonic() - clock.wall_s())
                if isinstance(e, ev.RoundPlanned):
                    plans_wall.append(e_wall)
                    if e.round == 0:
                        window["cpu"] = CpuWindow(stub_pids).start()
                        window["fixes"] = {u: link.telemetry().position_fixes for u, link in links.items()}
                        window["t"] = time.monotonic()
                        phases["take_off_s"] = window["t"] - t_run
                elif isinstance(e, ev.RoundCompleted):
                    ends_wall.append(e_wall)
                if isinstance(e, ev.RoundCompleted) and e.round == rounds - 1 and "t" in window:
                    window["result"] = window["cpu"].stop()
                    fixes = {u: link.telemetry().position_fixes for u, link in links.items()}
                    window["hz"] = min_rate_hz(window["fixes"], fixes, time.monotonic() - window["t"])
                    phases["rounds_s"] = time.monotonic() - window["t"]
                    await stub_request(control_port, {"kind": "link_loss", "sysid": victim.sysid,
                                                      "duration_s": LINK_CUT_WALL_S * speed_factor})
                    cut["t"] = time.monotonic()
                elif isinstance(e, ev.UavStateChanged) and e.new == "missing" and "t" not in cut:
                    taken_out.append((e.uav, e.reason))

        async def detect() -> None:
            while "t" not in cut:
                await asyncio.sleep(POLL_WALL_S)
            while True:
                status = {s.uav: s.link for s in swarm.status()}
                if status.get(victim.id, "ok") != "ok":
                    cut["detected_s"] = time.monotonic() - cut["t"]
                    return
                await asyncio.sleep(POLL_WALL_S)

        lags_ms: list[float] = []

        async def lag() -> None:
            # how late the loop wakes a sleeper in the rounds: a stall (a garbage collection, a
            # long callback) shows here whatever the rounds' gotos were doing meanwhile
            while True:
                t = time.monotonic()
                await asyncio.sleep(LAG_TICK_WALL_S)
                if "t" in window and "result" not in window:
                    lags_ms.append(1000 * (time.monotonic() - t - LAG_TICK_WALL_S))

        async with asyncio.TaskGroup() as tg:
            watcher = tg.create_task(watch())
            detector = tg.create_task(detect())
            lagger = tg.create_task(lag())
            t_run = time.monotonic()  # the tasks start at the first await
            flight = tg.create_task(swarm.run())
            if not land:  # nothing after the verdict is measured: the flight home ends there
                await asyncio.wait({flight, detector}, return_when=asyncio.FIRST_COMPLETED)
                flight.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await flight
            if not land:  # the commands it had under way answer or time out before MAVSDK goes
                await asyncio.sleep(DRAIN_WALL_S)
            t_end = time.monotonic()
            await asyncio.sleep(0.5)  # the last events reach the watcher
            watcher.cancel()
            detector.cancel()
            lagger.cancel()
        # gotos and speed changes the guards answered from the vehicles' acks (decide/acks.py)
        answered_at_guard = sum(g.acks.answered for g in getattr(swarm._hub, "_guards", {}).values())
    phases["home_s"] = t_end - t_run - phases.get("take_off_s", 0.0) - phases.get("rounds_s", 0.0)
    phases["close_s"] = time.monotonic() - t_end
    disp = dispatch_ms(plans_wall, ends_wall, timings.gotos)
    result.update(window.get("result", {}))
    result.update(dispatch_split(plans_wall, ends_wall, timings))
    result.update({
        "rounds": swarm.planner.round,
        "landed": land,
        "dispatch_ms_median": round(statistics.median(d for d, _ in disp), 1) if disp else None,
        "dispatch_ms_max": max(d for d, _ in disp) if disp else None,
        "dispatch_ms_rounds": [d for d, _ in disp],
        "loop_lag_ms_max": round(max(lags_ms), 1) if lags_ms else None,
        "loop_lag_ms_p99": round(statistics.quantiles(lags_ms, n=100)[98], 1) if len(lags_ms) >= 100 else None,
        "dispatch_spread_ms_median": round(statistics.median(s for _, s in disp), 1) if disp else None,
        "gotos": len(timings.gotos), "gotos_refused": sum(1 for g in timings.gotos if not g[2]),
        "answered_at_guard": answered_at_guard,
        "gotos_refused_why": timings.refusals[:10],
        "link_loss_detect_s": round(cut["detected_s"], 2) if "detected_s" in cut else None,
        "telemetry_hz_min": window.get("hz"),
        "dropped_callbacks": mavsdk_link.dropped_callbacks(),
        "false_verdicts": sum(1 for u, _ in taken_out if u != victim.id),
        "taken_out": sorted({f"{u}: {why}" for u, why in taken_out})[:10],
        "rss_mb": round(status_kb(os.getpid(), "VmHWM") / 1024, 1),
        "phases_wall_s": {k: round(v, 1) for k, v in phases.items()},
        "stub_rss_mb": round(sum(status_kb(pid, "VmHWM") for pid in stub_pids) / 1024, 1),
        "stubs": len(stub_pids),
    })
    return result


# --- the reference: plain MAVSDK ------------------------------------------------------------------
async def reference(mission_path: str, stub_pids: list[int]) -> dict[str, Any]:
    from ..control.mavlink.mavsdk_link import dropped_callbacks, plain_ground_station
    from ..world import load_world

    mission = load_world(mission_path).mission
    async with plain_ground_station([u.url for u in mission.uavs]) as fixes:
        await asyncio.sleep(IDLE_SETTLE_WALL_S)
        before, d0 = {str(k): v for k, v in fixes.items()}, dropped_callbacks()
        win = CpuWindow(stub_pids).start()
        await asyncio.sleep(IDLE_WALL_S)
        idle = win.stop()
        after = {str(k): v for k, v in fixes.items()}
        return {"reference_cpu_pct_idle": idle["cpu_pct"], "reference_stub_cpu_pct_idle": idle["stub_cpu_pct"],
                "reference_telemetry_hz_min_idle": min_rate_hz(before, after, idle["wall_s"]),
                "reference_dropped_callbacks_idle": dropped_callbacks() - d0, "reference_systems": len(fixes)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m swarmctl.bench.controller_case")
    parser.add_argument("part", choices=["stub", "fly", "reference"])
    parser.add_argument("mission")
    parser.add_argument("--control-port", type=int, default=0)
    parser.add_argument("--stub-pid", default="", help="the stub processes' pids, comma-separated")
    parser.add_argument("--share", default="0/1", help="stub: which share of the mission's UAVs it serves, i/k")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--speed-factor", type=float, default=1.0)
    parser.add_argument("--land", action="store_true", help="fly: home and land after the link loss verdict")
    parser.add_argument("--loop", choices=LOOPS, default=None, help="stub, fly: the event loop (default: run_flight's)")
    parser.add_argument("--uavs-per-mavsdk", type=int, default=None,
                        help="fly: UAVs a Mavsdk instance at most (default: the hub's)")
    args = parser.parse_args(argv)
    if args.part == "stub":
        part, parts = (int(v) for v in args.share.split("/"))
        with asyncio.Runner(loop_factory=loop_factory(args.loop)) as runner:
            return runner.run(run_stub(args.mission, args.control_port, args.speed_factor, part, parts))
    stub_pids = [int(v) for v in args.stub_pid.split(",") if v]
    if args.part == "fly":
        # not asyncio.run: a MAVSDK call cut off by the end of the flight may never come back
        # after destroy(), and asyncio.run (then the interpreter) would wait for its thread
        out = loop_factory(args.loop)().run_until_complete(
            fly(args.mission, args.control_port, stub_pids, args.rounds, args.speed_factor, args.land,
                args.uavs_per_mavsdk))
        print(json.dumps(out), flush=True)
        os._exit(0)
    out = asyncio.run(reference(args.mission, stub_pids))
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
