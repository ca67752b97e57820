"""`swarmctl run` and `swarmctl sitl`: the command-line shell around Swarm and the stub.

Ctrl-C during a run asks the swarm to abort: every UAV returns and lands on its own layer,
the log gets its summary, and the exit code is 130. A second Ctrl-C stops at once.
"""

from __future__ import annotations

import asyncio
import contextlib
import signal
import sys
from typing import Any, TextIO

from ..exitcodes import EXIT_INPUT, EXIT_INTERRUPTED, EXIT_OK, EXIT_RUNTIME, EXIT_SETUP, EXIT_UNCOVERED
from ..mission import Mission
from ..world import World, load_world
from . import events as ev
from .checkpoint import CheckpointError
from .clock import ScaledClock
from .link import SetupError
from .swarm import RunSummary, Swarm

__all__ = ["run_from_cli", "sitl_from_cli", "format_status"]


def format_status(swarm: Swarm) -> str:
    rows = ["  uav      role          link             battery  target  dist_m"]
    for s in swarm.status():
        battery = "   -" if s.battery_percent is None else f"{s.battery_percent:4.0f}%"
        target = "-" if s.target_node is None else str(s.target_node)
        dist = "-" if s.distance_m is None else f"{s.distance_m:.1f}"
        rows.append(f"  {s.uav:<8} {s.role:<13} {s.link:<16} {battery:>7}  {target:>6}  {dist:>6}")
    return "\n".join(rows)


async def _print_events(swarm: Swarm, out: TextIO) -> None:
    async for e in swarm.events():
        if isinstance(e, ev.RoundCompleted):
            note = " (interrupted)" if e.interrupted else ""
            out.write(f"[t={e.t_s:7.1f}s] round {e.round}: visited {list(e.visits)}{note}\n{format_status(swarm)}\n")
        elif isinstance(e, ev.UavStateChanged):
            out.write(f"[t={e.t_s:7.1f}s] {e.uav}: {e.old} -> {e.new} ({e.reason})\n")
        elif isinstance(e, ev.MasterChanged):
            out.write(f"[t={e.t_s:7.1f}s] master {e.old} -> {e.new} ({e.reason})\n")
        elif isinstance(e, ev.TargetFound):
            out.write(f"[t={e.t_s:7.1f}s] target found at node {e.node} by {e.uav}\n")
        elif isinstance(e, ev.CoverageReached):
            out.write(f"[t={e.t_s:7.1f}s] coverage reached after {e.round} rounds\n")
        out.flush()


def _summary_text(s: RunSummary) -> str:
    lines = [f"swarmctl run: {s.reason}: {s.rounds} rounds, covered={s.covered}, max visits {s.max_visits}, "
             f"avg visits {s.avg_visits:.2f}, {s.t_s:.0f} mission s"]
    lines.append(f"  landed: {', '.join(s.landed) or '-'}")
    if s.not_landed:
        lines.append(f"  NOT landed (check them!): {', '.join(s.not_landed)}")
    if s.lost:
        lines.append(f"  LOST (no link, last seen airborne): {', '.join(s.lost)}")
    return "\n".join(lines)


async def _run(world: World, args: Any, speed_factor: float) -> int:
    mission = world.mission
    from .sitl import fleet_for_mission

    clock = ScaledClock(speed_factor)
    loop = asyncio.get_running_loop()
    interrupted = False
    async with contextlib.AsyncExitStack() as stack:
        if args.sitl:
            await stack.enter_async_context(fleet_for_mission(mission, speed_factor=speed_factor))
            print(f"swarmctl: sitl_stub started: {len(mission.uavs)} vehicles at speed factor {speed_factor:g}",
                  file=sys.stderr)
        swarm = Swarm(world, clock=clock, log_path=args.log, checkpoint_path=args.checkpoint,
                      resume=args.resume, max_rounds=args.max_rounds, policy=args.policy)
        try:
            await stack.enter_async_context(swarm)
        except SetupError as exc:
            for p in exc.problems:
                print(f"swarmctl run: {p}", file=sys.stderr)
            return EXIT_SETUP
        except CheckpointError as exc:
            print(f"swarmctl run: {exc}", file=sys.stderr)
            return EXIT_INPUT

        def on_sigint() -> None:
            nonlocal interrupted
            if interrupted:
                raise SystemExit(EXIT_INTERRUPTED)
            interrupted = True
            print("\nswarmctl: Ctrl-C: returning and landing every UAV (Ctrl-C again to stop at once)",
                  file=sys.stderr)
            swarm.abort()

        loop.add_signal_handler(signal.SIGINT, on_sigint)
        try:
            async with asyncio.TaskGroup() as tg:
                printer = tg.create_task(_print_events(swarm, sys.stderr)) if not args.quiet else None
                summary = await swarm.run()
                if printer is not None:
                    printer.cancel()
        finally:
            loop.remove_signal_handler(signal.SIGINT)
    print(_summary_text(summary))
    if interrupted:
        return EXIT_INTERRUPTED
    if summary.not_landed or summary.reason == "no_uav":
        return EXIT_RUNTIME
    return EXIT_OK if summary.covered else EXIT_UNCOVERED


def run_from_cli(args: Any) -> int:
    world = load_world(args.mission)
    mission = world.mission
    if args.resume and args.checkpoint is None:
        print("swarmctl run: --resume needs --checkpoint FILE", file=sys.stderr)
        return EXIT_INPUT
    if args.speed_factor is not None and not args.speed_factor > 0:
        print("swarmctl run: --speed-factor must be > 0", file=sys.stderr)
        return EXIT_INPUT
    # the controller's mission clock must run at the simulator's speed
    speed = args.speed_factor if args.speed_factor is not None else (mission.sitl.speed_factor if args.sitl else 1.0)
    return asyncio.run(_run(world, args, speed))


async def _sitl(mission: Mission, speed_factor: float | None) -> int:
    from .sitl import fleet_for_mission

    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    fleet = fleet_for_mission(mission, speed_factor=speed_factor)
    async with fleet:
        for u in mission.uavs:
            print(f"{u.id}: sysid {u.sysid} -> {u.url}", file=sys.stderr)
        print(f"swarmctl sitl: {len(mission.uavs)} vehicles at the base of {mission.name}, "
              f"speed factor {fleet.speed_factor:g}; Ctrl-C stops", file=sys.stderr)
        await stop.wait()
    return EXIT_OK


def sitl_from_cli(args: Any) -> int:
    mission = load_world(args.mission).mission
    if args.speed_factor is not None and not args.speed_factor > 0:
        print("swarmctl sitl: --speed-factor must be > 0", file=sys.stderr)
        return EXIT_INPUT
    return asyncio.run(_sitl(mission, args.speed_factor))
