"""Subcommands that open swarmctl to the tools operators already use: QGC `.plan` files in and
out, a run report for the browser, GeoJSON for GIS tools and MCAP for Foxglove.

Each command is a thin shell: read, call the module that does the work, write, say what was
written. Bad input (a file that is not what it claims, an unknown UAV) is one line on stderr
and exit code 2, as everywhere in swarmctl.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from typing import Any, NoReturn

from ..errors import EXIT_OK, UsageError

__all__ = ["add_parsers", "COMMANDS"]


def add_parsers(sub: Any) -> None:
    i = sub.add_parser("import-plan", help="make a mission file from a QGroundControl .plan file")
    i.add_argument("plan", type=Path, help="the QGroundControl .plan file to read")
    i.add_argument("--out", type=Path, required=True, help="the mission YAML to write")
    i.add_argument("--uavs", type=int, default=5, help="how many UAVs (sysid i+1 on UDP 14540+i; default 5)")
    i.add_argument("--spacing-m", type=float, default=5.0, help="grid spacing in metres (default 5)")

    e = sub.add_parser("export-plan", help="write a mission's area, obstacles and base as a QGroundControl .plan")
    e.add_argument("mission", help="the mission YAML to export")
    e.add_argument("--out", type=Path, required=True, help="the .plan file to write")
    e.add_argument("--uav", help="also write this UAV's first rounds (offline plan) as the plan's mission "
                                  "(default: no mission items)")
    e.add_argument("--rounds", type=int, default=10, help="how many rounds for --uav (default 10)")

    r = sub.add_parser("report", help="a self-contained HTML report (and PNG figures) of a run log")
    r.add_argument("log", type=Path, help="a run log (JSONL) from simulate --log or run --log")
    r.add_argument("--out", type=Path, required=True, help="folder for index.html, the PNGs and map.geojson")

    g = sub.add_parser("export-geojson", help="a run log's nodes (with visits), obstacles and chains as GeoJSON")
    g.add_argument("log", type=Path, help="a run log (JSONL) from simulate --log or run --log")
    g.add_argument("--out", type=Path, required=True, help="the .geojson file to write")

    m = sub.add_parser("export-mcap", help="a run log as MCAP (JSON messages) for Foxglove")
    m.add_argument("log", type=Path, help="a run log (JSONL) from simulate --log or run --log")
    m.add_argument("--out", type=Path, required=True, help="the .mcap file to write")


def _fail(message: str) -> NoReturn:
    """Stop the command with one line (the CLI prints it as `swarmctl COMMAND: message`, exit 2)."""
    raise UsageError(message)


def _text_of(path: Path) -> str:
    """The plan's text for an error's line (read_plan read it already: it fits and decodes)."""
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return ""


def cmd_import_plan(args: argparse.Namespace) -> int:
    from ..exchange.planfile import PlanError, import_plan, mission_yaml, read_plan, with_line
    from ..world import parse_world

    if not 0.1 <= args.spacing_m <= 100_000:
        _fail(f"--spacing-m: {args.spacing_m} (0.1 to 100000 m)")
    try:
        data = import_plan(read_plan(args.plan), file=str(args.plan), name=args.plan.stem or "plan",
                           uavs=args.uavs, spacing_m=args.spacing_m)
    except PlanError as exc:
        raise PlanError(with_line(exc, _text_of(args.plan))) from exc
    text = mission_yaml(data, args.plan.name)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text, encoding="utf-8")
    # checked as any mission file: a problem names the line of the file just written
    w = parse_world(text, str(args.out))
    print(f"{args.out}: {w.mission.name}: area of {len(data['area']['polygon'])} vertices, "
          f"{len(w.graph.polygons)} obstacles, {len(w.mission.safety.rally_points)} rally points, "
          f"{w.graph.n_nodes} nodes, {len(w.mission.uavs)} UAVs")
    return EXIT_OK


def _rounds_of(world: Any, uav: str, rounds: int) -> list[int]:
    """The nodes `uav` flies to in the first `rounds` offline rounds (repeats dropped)."""
    from ..runlog import RunLog, read_log
    from ..sim import simulate

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "plan.jsonl"
        with RunLog(path) as log:
            simulate(world, max_rounds=rounds, log=log)
        nodes: list[int] = []
        for rec in read_log(path):
            node = rec.get("assignment", {}).get(uav) if rec.get("type") == "round" else None
            if node is not None and (not nodes or nodes[-1] != node):
                nodes.append(int(node))
    return nodes


def cmd_export_plan(args: argparse.Namespace) -> int:
    from ..exchange.planfile import export_plan, mission_items
    from ..sim.run import layer_altitudes_m
    from ..world import load_world

    world = load_world(args.mission)
    m = world.mission
    if m.origin.auto:
        _fail(f"{args.mission}: origin: auto has no position on the map until the vehicles "
              "report their homes (give origin.lat_deg / lon_deg)")
    items: list[dict[str, Any]] = []
    if args.uav is not None:
        if args.uav not in m.uav_ids:
            _fail(f"--uav: unknown UAV {args.uav!r} (one of {', '.join(m.uav_ids)})")
        if not 1 <= args.rounds <= 10_000:
            _fail(f"--rounds: {args.rounds} (1 to 10000)")
        nodes = _rounds_of(world, args.uav, args.rounds)
        items = mission_items(world, nodes, layer_altitudes_m(world)[args.uav])
    plan = export_plan(world, items=items)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(plan, indent=4) + "\n", encoding="utf-8")
    fence = plan["geoFence"]["polygons"]
    print(f"{args.out}: {m.name}: 1 inclusion polygon, {len(fence) - 1} exclusion polygons, "
          f"{len(plan['rallyPoints']['points'])} rally points, {len(items)} mission items")
    return EXIT_OK


def _read_run(path: Path) -> Any:
    from ..runlog.reader import load_run

    return load_run(path)  # RunFileError: one line, exit 2


def cmd_report(args: argparse.Namespace) -> int:
    from ..console.replay import write_replay
    from ..report.html import write_report

    run = _read_run(args.log)
    index = write_report(run, args.out)
    # the console's page, read-only, over the same log (no server, no console packages needed)
    write_replay(run, index.parent / "console.html")
    print(f"{index}: report of {args.log} ({len(run.rounds)} rounds); the console's view: console.html")
    return EXIT_OK


def cmd_export_geojson(args: argparse.Namespace) -> int:
    from ..exchange.geojson import run_geojson

    run = _read_run(args.log)
    if run.frame is None:
        _fail(f"{args.log}: the log has no origin (logs of this version have one)")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(run_geojson(run)), encoding="utf-8")
    print(f"{args.out}: GeoJSON of {args.log}")
    return EXIT_OK


def cmd_export_mcap(args: argparse.Namespace) -> int:
    from ..exchange.mcap import write_mcap

    run = _read_run(args.log)
    counts = write_mcap(run, args.out)
    print(f"{args.out}: " + ", ".join(f"{n} on {topic}" for topic, n in counts.items()))
    return EXIT_OK


COMMANDS = {"import-plan": cmd_import_plan, "export-plan": cmd_export_plan, "report": cmd_report,
            "export-geojson": cmd_export_geojson, "export-mcap": cmd_export_mcap}
