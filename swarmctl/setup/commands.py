"""`swarmctl init` and `swarmctl doctor`: the shells that listen, check and write; the
decisions are in `heard`, `write` and `checks`."""

from __future__ import annotations

import argparse
import asyncio
import sys
from pathlib import Path
from typing import Any, NoReturn

from ..control.link import SetupError
from ..errors import EXIT_CHECKS_FAILED, EXIT_INPUT, EXIT_OK, EXIT_SETUP, UsageError
from .heard import DEFAULT_PORTS, PortHeard, parse_ports, port_problems

__all__ = ["add_parsers", "cmd_init", "cmd_doctor"]

LISTEN_S = 8.0


def add_parsers(sub: Any) -> None:
    i = sub.add_parser("init", help="write a mission for the vehicles on the network (or a template)",
                       description="Listen for PX4 autopilots on UDP ports and write a commented mission for them: "
                                   "origin and base at their launch point, one UAV per vehicle (sysid, port), an "
                                   "area, layers and radios that validate. Without --discover: a template.")
    i.add_argument("--discover", nargs="?", const=DEFAULT_PORTS, metavar="PORTS",
                   help=f"listen on these UDP ports (e.g. 14540-14544 or 14540,14545; default when given alone: "
                        f"PX4 SITL's {DEFAULT_PORTS}; default without it: no listening, write a template)")
    area = i.add_mutually_exclusive_group()
    area.add_argument("--area-m", type=float, nargs=2, metavar=("W", "H"),
                      help="the area: a W x H metre rectangle centred on the base (default: a square of up to "
                           "10 m per vehicle that the fleet's chain reaches)")
    area.add_argument("--plan", type=Path, metavar="FILE.plan",
                      help="take the area, obstacles and base (planned home) from a QGroundControl plan "
                           "(default: none)")
    i.add_argument("--out", type=Path, default=Path("mission.yaml"), metavar="MISSION.yaml",
                   help="the mission file to write (default: mission.yaml; an existing file is not overwritten)")
    i.add_argument("--listen-s", type=float, default=LISTEN_S, metavar="S",
                   help=f"longest wait for the vehicles, wall-clock seconds (default {LISTEN_S:g})")

    d = sub.add_parser("doctor", help="check this machine, and a mission's ports and vehicles, before a flight",
                       description="One line per check, with its verdict (ok, FAIL, note) and the fix. Exit 0 when "
                                   "nothing failed, 7 when something did (notes are optional parts missing).")
    d.add_argument("mission", nargs="?",
                   help="the mission file whose ports and vehicles to check (default: only this machine)")
    d.add_argument("--listen-s", type=float, default=LISTEN_S, metavar="S",
                   help=f"longest wait for the vehicles, wall-clock seconds (default {LISTEN_S:g})")


def _fail(message: str, code: int = EXIT_INPUT) -> NoReturn:
    """Stop the command with one line: a bad command line (exit 2), or vehicles that are not what
    they should be (`EXIT_SETUP`, 4); the CLI prints it as `swarmctl COMMAND: message`."""
    raise (SetupError([message]) if code == EXIT_SETUP else UsageError(message))


def _check_listen_s(value: float) -> str | None:
    return None if 0.5 <= value <= 600 else f"--listen-s: {value:g} (0.5 to 600 s)"


def cmd_init(args: argparse.Namespace) -> int:
    from ..exchange.planfile import import_plan, read_plan
    from .write import Found, mission_text, plan_mission_text, px4_sitl_fleet, template_text

    if args.out.exists():
        _fail(f"--out: {args.out} exists (remove it or name another file)")
    if (bad := _check_listen_s(args.listen_s)) is not None:
        _fail(bad)
    if args.area_m is not None and not all(1 <= x <= 100_000 for x in args.area_m):
        _fail(f"--area-m: {args.area_m[0]:g} {args.area_m[1]:g} (each 1 to 100000 m)")
    plan = None
    if args.plan is not None:
        plan = import_plan(read_plan(args.plan), file=str(args.plan), name=args.plan.stem or "plan")
    heard: list[PortHeard] = []
    if args.discover is None and plan is None:
        text = template_text()
    elif args.discover is None:
        assert plan is not None
        o = plan["origin"]  # PX4 SITL's five, standing at the plan's home
        text = plan_mission_text(px4_sitl_fleet((o["lat_deg"], o["lon_deg"], o.get("alt_amsl_m", 0.0))), plan,
                                 source=f"{args.plan} and PX4 SITL's conventions (no --discover)")
    else:
        try:
            ports = parse_ports(args.discover)
        except ValueError as exc:
            _fail(f"--discover: {exc}")
        heard = asyncio.run(_listen(ports, args.listen_s))
        _print_found(heard)
        for h in heard:
            if h.bind_error is not None:
                _fail(f"UDP {h.port}: cannot listen ({h.bind_error}): another program holds it (stop "
                      "it, or leave the port out of --discover; `swarmctl doctor` names it)", EXIT_SETUP)
        problems = port_problems(heard)
        if problems:
            raise SetupError(problems)
        vehicles = [(h.port, v) for h in heard for v in h.vehicles.values()]
        if not vehicles:
            _fail(f"no autopilot heard on UDP {args.discover} in {args.listen_s:g} s (start the "
                  "vehicles or PX4 SITL first; PX4 instance i sends to 14540+i)", EXIT_SETUP)
        lost = [f"sysid {v.sysid} (UDP {p})" for p, v in vehicles if v.launch_deg_m is None]
        if lost:
            _fail(f"{', '.join(lost)}: no home or position heard (wait for a GPS fix and run "
                  "again, or a longer --listen-s)", EXIT_SETUP)
        found = sorted((Found(p, v.sysid, v.launch_deg_m) for p, v in vehicles if v.launch_deg_m), key=lambda f: f.port)
        source = f"the {len(found)} vehicles heard on UDP {args.discover}"
        text = (plan_mission_text(found, plan, source=f"{source} and {args.plan}") if plan is not None
                else mission_text(found, source=source, area_m=tuple(args.area_m) if args.area_m else None))
    return _write_checked(args.out, text, heard)


def _write_checked(out: Path, text: str, heard: list[PortHeard]) -> int:
    from ..control.mavlink.census import udp_listen_address
    from ..world import parse_world, validate_warnings
    from .checks import line, vehicle_checks

    world = parse_world(text, str(out))  # a .plan or an area this fleet cannot fly: MissionError, nothing written
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    g = world.graph
    print(f"{out}: {world.mission.name}: {len(world.mission.uavs)} UAVs, {g.n_nodes} nodes, "
          f"max hop {int(g.hop_from_base.max())} (next: swarmctl doctor {out}, then swarmctl run {out})")
    for w in validate_warnings(world):
        print(f"{out}: warning: {w}", file=sys.stderr)
    # what doctor would fail on now (a vehicle far from the others or from a plan's home, a low
    # battery, no GPS): the file is written, the line says what to fix before `run`
    by_port = {h.port: h for h in heard}
    ports = {u.id: by_port[a[1]] for u in world.mission.uavs
             if (a := udp_listen_address(u.url)) is not None and a[1] in by_port}
    for c in vehicle_checks(world.mission, ports):
        if c.failed:
            print(f"{out}: warning: {line(c)}", file=sys.stderr)
    return EXIT_OK


async def _listen(ports: list[int], timeout_s: float) -> list[PortHeard]:
    from .listen import listen

    return await listen(ports, timeout_s=timeout_s)


def _print_found(heard: list[PortHeard]) -> None:
    from rich.console import Console
    from rich.table import Table

    t = Table(title="vehicles heard", title_justify="left")
    for col in ("UDP port", "sysid", "home lat, lon, alt (deg, deg, m AMSL)", "battery %", "GPS fix"):
        t.add_column(col)
    for h in heard:
        if h.bind_error is not None:
            t.add_row(str(h.port), "-", f"cannot listen: {h.bind_error}", "", "")
        for v in h.vehicles.values():
            pos = v.launch_deg_m
            t.add_row(str(h.port), str(v.sysid), "-" if pos is None else f"{pos[0]:.7f}, {pos[1]:.7f}, {pos[2]:.1f}",
                      "-" if v.battery_percent is None else f"{v.battery_percent:.0f}",
                      "-" if v.gps_fix is None else str(v.gps_fix))
    silent = [h.port for h in heard if not h.vehicles and h.bind_error is None]
    if silent:
        t.caption = f"silent: UDP {', '.join(map(str, silent))}"
    Console(file=sys.stderr, width=120).print(t)


def cmd_doctor(args: argparse.Namespace) -> int:
    from ..control.mavlink.census import udp_listen_address
    from ..world import load_world
    from .checks import Check, layer_check, line, port_check, vehicle_checks
    from .probe import environment_checks, port_holder

    if (bad := _check_listen_s(args.listen_s)) is not None:
        _fail(bad)
    checks = environment_checks()
    if args.mission is not None:
        m = load_world(args.mission).mission  # a bad file: its problems, exit 2, as validate
        checks.append(layer_check(m))
        addresses = {u.id: udp_listen_address(u.url) for u in m.uavs}
        udp = {uid: a[1] for uid, a in addresses.items() if a is not None}
        checks += [Check("note", uid, f"{m.uav(uid).url}: only udpin:// ports are checked") for uid in addresses
                   if uid not in udp]
        heard = asyncio.run(_listen(sorted(set(udp.values())), args.listen_s))
        by_port = {h.port: h for h in heard}
        ports = {uid: by_port[p] for uid, p in udp.items()}
        for uid, h in ports.items():
            checks.append(port_check(uid, h, port_holder(h.port) if h.bind_error else None))
        checks.extend(vehicle_checks(m, ports))
    for c in checks:
        print(line(c))
    failed = sum(c.failed for c in checks)
    print(f"doctor: {len(checks)} checks, {failed} failed" + ("" if args.mission else
          " (give a MISSION to check its ports and vehicles too)"))
    return EXIT_CHECKS_FAILED if failed else EXIT_OK
