"""`swarmctl run` and `swarmctl sitl`: the command-line shell around Swarm and the stub.

Ctrl-C (SIGINT), SIGTERM (a service manager, `kill`) and SIGHUP (a dropped SSH login) all ask
the swarm to abort: every UAV returns and lands on its own layer, the log gets its summary, and
the exit code is 130. The handlers are installed before anything connects, so a signal during
set-up aborts too. A second signal stops at once (the vehicles' own failsafes take over).
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib.util
import signal
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any, TextIO

from pydantic import ValidationError

from ..control import events as ev
from ..control.clock import ScaledClock
from ..control.link import SetupError
from ..control.mavlink.census import udp_listen_address
from ..control.mavlink.runner import run_flight
from ..control.swarm import RunSummary, Swarm
from ..errors import (
    EXIT_DATA_LOST,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_RUNTIME,
    EXIT_SETUP,
    EXIT_UNCOVERED,
    EXIT_UNREACHABLE,
    ExitCode,
    UsageError,
)
from ..exchange.foxglove_live import FoxgloveLive, parse_foxglove_address
from ..mission import Mission
from ..mission.gcs import Gcs, gcs_problem
from ..mission.schema_errors import clean_message
from ..world import World, load_world

__all__ = ["run_from_cli", "sitl_from_cli", "format_status"]


def format_status(swarm: Swarm) -> str:
    rows = ["  uav      role          link             battery  target  dist_m"]
    for s in swarm.status():
        battery = "   -" if s.battery_percent is None else f"{s.battery_percent:4.0f}%"
        target = "-" if s.target_node is None else str(s.target_node)
        dist = "-" if s.distance_m is None else f"{s.distance_m:.1f}"
        rows.append(f"  {s.uav:<8} {s.role:<13} {s.link:<16} {battery:>7}  {target:>6}  {dist:>6}")
    return "\n".join(rows)


def event_line(e: ev.SwarmEvent) -> str | None:
    """The one line an event prints (None: an event the status view does not show)."""
    if isinstance(e, ev.RoundCompleted):
        note = " (interrupted)" if e.interrupted else ""
        return f"[t={e.t_s:7.1f}s] round {e.round}: visited {list(e.visits)}{note}"
    if isinstance(e, ev.UavStateChanged):
        return f"[t={e.t_s:7.1f}s] {e.uav}: {e.old} -> {e.new} ({e.reason})"
    if isinstance(e, ev.MasterChanged):
        return f"[t={e.t_s:7.1f}s] master {e.old} -> {e.new} ({e.reason})"
    if isinstance(e, ev.TargetFound):
        return f"[t={e.t_s:7.1f}s] target found at node {e.node} by {e.uav}"
    if isinstance(e, ev.CoverageReached):
        return f"[t={e.t_s:7.1f}s] coverage reached after {e.round} rounds"
    if isinstance(e, ev.WaitingForUav):
        if e.uav is None or e.ready_in_s is None:
            return f"[t={e.t_s:7.1f}s] nobody can fly and nobody is on the way back: the run ends if none returns"
        return f"[t={e.t_s:7.1f}s] nobody can fly: waiting for {e.uav}, ready in about {e.ready_in_s:.0f} s"
    return None


async def _print_events(swarm: Swarm, out: TextIO) -> None:
    """A live table on a terminal; plain lines (the table after every round) anywhere else."""
    isatty = getattr(out, "isatty", None)
    if callable(isatty) and isatty():
        await _live_events(swarm, out)
        return
    async for e in swarm.events():
        line = event_line(e)
        if line is not None:
            out.write(f"{line}\n{format_status(swarm)}\n" if isinstance(e, ev.RoundCompleted) else f"{line}\n")
            out.flush()


async def _live_events(swarm: Swarm, out: TextIO, refresh_s: float = 0.5) -> None:
    from ..report.live import LiveStatus

    async def refresh(view: LiveStatus) -> None:  # battery and distances move between rounds too
        while True:
            view.update(swarm.status())
            await asyncio.sleep(refresh_s)

    with LiveStatus(out) as view:
        async with asyncio.TaskGroup() as tg:
            ticker = tg.create_task(refresh(view))
            async for e in swarm.events():
                line = event_line(e)
                if line is not None:
                    view.note(line)
                if isinstance(e, ev.RoundCompleted):
                    view.update(swarm.status(), f"round {e.round}, t={e.t_s:.1f} s")
            ticker.cancel()


def _summary_text(s: RunSummary) -> str:
    lines = [f"swarmctl run: {s.reason}: {s.rounds} rounds, covered={s.covered}, max visits {s.max_visits}, "
             f"avg visits {s.avg_visits:.2f}, {s.t_s:.0f} mission s"]
    lines.append(f"  landed: {', '.join(s.landed) or '-'}")
    if s.not_landed:
        lines.append(f"  NOT landed (check them!): {', '.join(s.not_landed)}")
    if s.lost:
        lines.append(f"  LOST (no link, last seen airborne): {', '.join(s.lost)}")
    if s.records_lost:
        lines.append(f"  RECORDS LOST (could not be written to the end): {', '.join(s.records_lost)}")
    return "\n".join(lines)


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class _Stopper:
    """Turns the first stop signal into an abort of the swarm (as soon as there is one) and a
    second into a stop at once."""

    def __init__(self, main: asyncio.Task[Any]):
        self.main = main
        self.signals: list[str] = []
        self.swarm: Swarm | None = None

    def __call__(self, sig: signal.Signals) -> None:
        if self.signals:
            print(f"\nswarmctl: {sig.name} again: stopping at once", file=sys.stderr)
            self.main.cancel()
            return
        self.signals.append(sig.name)
        print(f"\nswarmctl: {sig.name}: returning and landing every UAV ({sig.name} again to stop at once)",
              file=sys.stderr)
        if self.swarm is not None:
            self.swarm.abort()

    def attach(self, swarm: Swarm) -> None:
        self.swarm = swarm
        if self.signals:
            swarm.abort()


async def _run(world: World, args: Any, speed_factor: float) -> int:
    loop = asyncio.get_running_loop()
    main = asyncio.current_task()
    assert main is not None
    stopper = _Stopper(main)
    for sig in STOP_SIGNALS:
        loop.add_signal_handler(sig, stopper, sig)
    try:
        return await _fly(world, args, speed_factor, stopper)
    except asyncio.CancelledError:
        if stopper.signals:
            return EXIT_INTERRUPTED
        raise
    finally:
        for sig in STOP_SIGNALS:
            loop.remove_signal_handler(sig)


async def _fly(world: World, args: Any, speed_factor: float, stopper: _Stopper) -> int:
    from ..control.sitl import fleet_for_mission

    mission = world.mission
    async with contextlib.AsyncExitStack() as stack:
        if args.sitl:
            radio = not getattr(args, "no_radio", False)
            await stack.enter_async_context(fleet_for_mission(mission, speed_factor=speed_factor, radio=radio))
            print(f"swarmctl: sitl_stub started: {len(mission.uavs)} vehicles at speed factor {speed_factor:g}, "
                  + (f"radio range {mission.comm.range_m:g} m" if radio else "no radio medium"), file=sys.stderr)
        live = None
        if getattr(args, "foxglove", None) is not None:
            live = FoxgloveLive(*parse_foxglove_address(args.foxglove))
            try:
                live.start()
            except OSError as exc:
                raise SetupError([f"--foxglove {args.foxglove}: {exc}"]) from exc
            stack.callback(live.close)
            print(f"swarmctl: Foxglove live stream on ws://{live.host}:{live.port} (open it in Foxglove: "
                  "Open connection, Foxglove WebSocket)", file=sys.stderr)
        swarm = Swarm(world, clock=ScaledClock(speed_factor), log_path=args.log, checkpoint_path=args.checkpoint,
                      resume=args.resume, max_rounds=args.max_rounds, policy=args.policy,
                      max_time_s=getattr(args, "duration", None), record_tap=live.offer if live else None)
        console = _console(swarm, args) if getattr(args, "console", None) is not None else None
        if console is not None:
            stack.callback(console.close)
        # vehicles that are not the mission's (SetupError), a checkpoint or an output that cannot
        # be used: raised before anything flies, printed by the CLI's one handler
        await stack.enter_async_context(swarm)
        stopper.attach(swarm)
        async with asyncio.TaskGroup() as tg:
            printer = tg.create_task(_print_events(swarm, sys.stderr)) if not args.quiet else None
            streamer = tg.create_task(live.run()) if live is not None else None
            serving = tg.create_task(console.run()) if console is not None else None
            if console is not None:
                print(f"console: {console.url}", file=sys.stderr, flush=True)
            summary = await swarm.run()
            if live is not None:
                await live.drain()
            if console is not None:
                await console.stop()
            for task in (printer, streamer, serving):
                if task is not None:
                    task.cancel()
    print(_summary_text(summary))
    if console is not None:
        print(f"  console: {console.check.refused} requests refused (no or wrong token), "
              f"{console.limit.limited} rate-limited" + (f"; it stopped: {console.failed}" if console.failed else ""))
    return exit_code(summary, interrupted=bool(stopper.signals))


def _console(swarm: Swarm, args: Any) -> Any:
    """The console, its port taken before anything flies (a taken port is a set-up error)."""
    from ..console.address import parse_console_address
    from ..console.auth import new_token, read_token_file
    from ..console.server import Console

    host, port = parse_console_address(args.console)
    token = read_token_file(args.console_token_file) if args.console_token_file is not None else new_token()
    console = Console(swarm, host, port, token)
    try:
        console.bind()
    except OSError as exc:
        raise SetupError([f"--console {args.console}: cannot serve there: {exc.strerror or exc}"]) from exc
    return console


def exit_code(summary: RunSummary, *, interrupted: bool) -> ExitCode:
    """What a finished flight exits with; the first that applies wins."""
    if interrupted:
        return EXIT_INTERRUPTED
    if summary.not_landed or summary.reason == "no_uav":
        return EXIT_RUNTIME
    if summary.records_lost:
        return EXIT_DATA_LOST
    if summary.reason == "unreachable":
        return EXIT_UNREACHABLE
    if summary.patrol:  # a patrol has no coverage goal: it is done when it has run its time
        return EXIT_OK if summary.reason in ("time_limit", "round_limit") else EXIT_UNCOVERED
    return EXIT_OK if summary.covered else EXIT_UNCOVERED


def with_gcs(mission: Mission, url: str | None, allow_commands: bool) -> Mission:
    """The mission with `--gcs URL` / `--gcs-allow-commands` applied over its `gcs` key;
    ValueError with one line when they do not fit."""
    if url is None:
        if mission.gcs is None:
            if allow_commands:
                raise ValueError("--gcs-allow-commands needs a ground station (--gcs URL or the mission's gcs.url)")
            return mission
        url = mission.gcs.url
    try:
        gcs = Gcs(url=url, allow_commands=allow_commands or (mission.gcs is not None and mission.gcs.allow_commands))
    except ValidationError as exc:
        raise ValueError(f"--gcs {url}: {clean_message(exc.errors()[0]['msg'])}") from None
    ports = {p: u.id for u in mission.uavs if (a := udp_listen_address(u.url)) is not None for p in (a[1],)}
    why = gcs_problem(url, ports)
    if why is not None:
        raise ValueError(f"--gcs: {why}")
    return mission.model_copy(update={"gcs": gcs})


def _with_gcs_options(mission: Mission, args: Any) -> Mission:
    try:
        return with_gcs(mission, getattr(args, "gcs", None), bool(getattr(args, "gcs_allow_commands", False)))
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def _foxglove_problem(address: str | None) -> str | None:
    """Why `--foxglove ADDRESS` cannot work here (bad address, no SDK), checked before anything flies."""
    if address is None:
        return None
    try:
        parse_foxglove_address(address)
    except ValueError as exc:
        return str(exc)
    if importlib.util.find_spec("foxglove") is None:
        return ("--foxglove needs the foxglove-sdk package: pip install 'swarmctl[foxglove]' "
                "(or pip install foxglove-sdk)")
    return None


def _console_problem(address: str | None, token_file: Path | None) -> str | None:
    """Why `--console ADDRESS` cannot work here (bad address, a field network without a token
    file, an unusable token file, no packages), checked before anything flies."""
    if address is None:
        return "--console-token-file needs --console [HOST:]PORT" if token_file is not None else None
    missing = [name for name in ("fastapi", "uvicorn") if importlib.util.find_spec(name) is None]
    if missing:
        return (f"--console needs the {' and '.join(missing)} package{'s' if len(missing) > 1 else ''}: "
                "pip install 'swarmctl[console]'")
    from ..console.address import is_loopback, parse_console_address
    from ..console.auth import read_token_file

    try:
        host, _ = parse_console_address(address)
        if token_file is not None:
            read_token_file(token_file)
    except ValueError as exc:
        return str(exc)
    if not is_loopback(host) and token_file is None:
        return (f"--console {address}: serving beyond this machine needs --console-token-file FILE "
                "(a token you hand to the operators), so that no console opens by accident on a field network")
    return None


def run_from_cli(args: Any) -> int:
    why = (_foxglove_problem(getattr(args, "foxglove", None))
           or _console_problem(getattr(args, "console", None), getattr(args, "console_token_file", None)))
    if why is not None:
        raise UsageError(why)
    world = load_world(args.mission)
    mission = _with_gcs_options(world.mission, args)
    world = replace(world, mission=mission)
    if args.resume and args.checkpoint is None:
        raise UsageError("--resume needs --checkpoint FILE")
    if args.speed_factor is not None and not args.speed_factor > 0:
        raise UsageError("--speed-factor must be > 0")
    # the controller's mission clock must run at the simulator's speed
    speed = args.speed_factor if args.speed_factor is not None else (mission.sitl.speed_factor if args.sitl else 1.0)
    return run_flight(_run(world, args, speed))


async def _sitl(mission: Mission, speed_factor: float | None, radio: bool = True) -> int:
    from ..control.mavlink.gcs import FleetMirror
    from ..control.sitl import fleet_for_mission

    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    fleet = fleet_for_mission(mission, speed_factor=speed_factor, radio=radio)
    async with fleet, asyncio.TaskGroup() as tg:
        for u in mission.uavs:
            print(f"{u.id}: sysid {u.sysid} -> {u.url}", file=sys.stderr)
        mirror = None
        if mission.gcs is not None:
            g = mission.gcs
            relay = FleetMirror({u.sysid: fleet.local_address(u.sysid) for u in mission.uavs}, g.url, g.allow_commands)
            try:
                await relay.open()
            except OSError as exc:
                print(f"swarmctl sitl: --gcs {g.url}: cannot open it: {exc.strerror or exc}", file=sys.stderr)
                return EXIT_SETUP
            mirror = tg.create_task(relay.run())
            print(f"swarmctl sitl: every vehicle mirrored to the ground station at {g.url} "
                  f"({'its commands let through' if g.allow_commands else 'read-only'})", file=sys.stderr)
        print(f"swarmctl sitl: {len(mission.uavs)} vehicles at the base of {mission.name}, "
              f"speed factor {fleet.speed_factor:g}, "
              + (f"radio range {mission.comm.range_m:g} m" if radio else "no radio medium") + "; Ctrl-C stops",
              file=sys.stderr)
        await stop.wait()
        if mirror is not None:
            mirror.cancel()
    return EXIT_OK


def sitl_from_cli(args: Any) -> int:
    mission = _with_gcs_options(load_world(args.mission).mission, args)
    if args.speed_factor is not None and not args.speed_factor > 0:
        raise UsageError("--speed-factor must be > 0")
    return run_flight(_sitl(mission, args.speed_factor, radio=not args.no_radio))
