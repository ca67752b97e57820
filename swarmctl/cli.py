"""The `swarmctl` command: parse arguments, call one function per subcommand, map errors to exit codes.

Exit codes (swarmctl.exitcodes; a test keeps this table equal to it):
  0  done (validate: the file is good; simulate / run: coverage reached, or a patrol ran to its end)
  1  the run failed at run time (a link, a vehicle, an internal error)
  2  bad input: the mission file or the command line (one line per problem on stderr)
  3  the run ended without coverage (round or time limit reached)
  4  the vehicles are not what the mission says (wrong sysid, duplicates, too few answered)
  5  the goal became unreachable (too few UAVs left to reach every target in time)
  6  the flight ended, but its log or checkpoint could not be written (records lost)
  130 interrupted (Ctrl-C, SIGTERM, SIGHUP); in flight, everyone was landed first
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from .exitcodes import EXIT_INPUT, EXIT_INTERRUPTED, EXIT_OK, EXIT_RUNTIME, EXIT_UNCOVERED
from .link_reach import plane_warning
from .mission import DAY_S, MissionError, radios
from .world import MapBuildError, load_world, logistics_warnings

__all__ = ["main"]


class UsageError(Exception):
    pass


def parse_seeds(text: str) -> list[int]:
    """'3' -> [3]; '0-9' -> [0..9]; '0,2,5' -> [0, 2, 5]."""
    seeds: list[int] = []
    try:
        for part in text.split(","):
            part = part.strip()
            if "-" in part[1:]:
                lo, hi = part.split("-", 1) if not part.startswith("-") else part[1:].split("-", 1)
                lo_i, hi_i = int(lo), int(hi)
                if hi_i < lo_i:
                    raise ValueError
                seeds.extend(range(lo_i, hi_i + 1))
            else:
                seeds.append(int(part))
    except ValueError:
        raise UsageError(f"--seeds: {text!r} is not a seed list (e.g. 3, 0-9, 0,2,5)") from None
    if any(s < 0 for s in seeds):
        raise UsageError(f"--seeds: {text!r} has a negative seed (seeds are >= 0)")
    if len(set(seeds)) != len(seeds):
        # two runs of one seed would write the same log file and count twice in the medians
        raise UsageError(f"--seeds: {text!r} names a seed twice (each seed once)")
    return seeds


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="swarmctl", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    v = sub.add_parser("validate", help="check a mission file")
    v.add_argument("mission")

    s = sub.add_parser("simulate", help="run the rounds offline (no MAVLink), print metrics")
    s.add_argument("mission")
    s.add_argument("--beta", type=float, nargs="+", help="one or more beta values (default: the mission's)")
    s.add_argument("--seeds", default="0", help="seed offsets: 3, 0-9 or 0,2,5 (default 0)")
    s.add_argument("--min-visits", type=int, help="coverage goal (default: the mission's)")
    s.add_argument("--policy", choices=["default", "chapter", "reach"])
    s.add_argument("--solver", choices=["dual-ascent", "exact"])
    s.add_argument("--max-rounds", type=int, help="round cap (default: planner.max_rounds)")
    s.add_argument("--duration", type=float, metavar="S",
                   help="mission seconds to run for (default: coverage.duration_s); a patrol's length")
    s.add_argument("--log", type=Path, help="JSONL run log (FILE-b<beta>-s<seed>.jsonl for several runs)")
    s.add_argument("--plots", type=Path, help="write PNG figures to this folder")
    s.add_argument("--report", type=Path, help="write a sweep report (index.html: every run, medians) to this folder")
    s.add_argument("--json", action="store_true", help="print results as JSON")
    s.add_argument("--jobs", type=int, default=1, help="parallel worker processes for sweeps")
    s.add_argument("--cluster", metavar="tcp://HOST:8786",
                   help="run the sweep on this Dask distributed scheduler (pip install 'swarmctl[cluster]')")
    s.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")

    r = sub.add_parser("run", help="fly the mission over MAVLink")
    r.add_argument("mission")
    r.add_argument("--sitl", action="store_true", help="start the bundled sitl_stub for the mission's UAVs first")
    r.add_argument("--speed-factor", type=float,
                   help="simulation speed factor: the stub's with --sitl, else that of the PX4 SITL you run")
    r.add_argument("--max-rounds", type=int)
    r.add_argument("--duration", type=float, metavar="S",
                   help="mission seconds to fly for (default: coverage.duration_s); a patrol's length")
    r.add_argument("--log", type=Path)
    r.add_argument("--checkpoint", type=Path)
    r.add_argument("--resume", action="store_true")
    r.add_argument("--policy", choices=["default", "chapter", "reach"])
    r.add_argument("--quiet", action="store_true", help="no live status")
    r.add_argument("--foxglove", metavar="[HOST:]PORT",
                   help="stream the run live to Foxglove (WebSocket server; host default 127.0.0.1): the topics "
                        "export-mcap writes; needs the foxglove-sdk package (extra `foxglove`)")

    t = sub.add_parser("sitl", help="run the bundled sitl_stub: one vehicle per mission UAV, at the base")
    t.add_argument("mission")
    t.add_argument("--speed-factor", type=float)
    for parser in (r, t):
        parser.add_argument("--gcs", metavar="URL",
                            help="mirror every UAV's MAVLink to a ground station, e.g. QGroundControl's "
                                 "udpout://127.0.0.1:14550 (default: the mission's gcs.url); read-only")
        parser.add_argument("--gcs-allow-commands", action="store_true",
                            help="let the ground station's commands through to the vehicles")
        parser.add_argument("--no-radio", action="store_true",
                            help="the bundled stub delivers every datagram whatever the distance (default: its "
                                 "radio medium drops those of vehicles beyond comm.range_m of the base and of "
                                 "every relay, in 3-D)")

    from .bench import add_parser as add_bench_parser
    from .doors_cli import add_parsers as add_door_parsers

    add_bench_parser(sub)
    add_door_parsers(sub)
    return p


def cmd_validate(args: argparse.Namespace) -> int:
    w = load_world(args.mission)
    m = w.mission
    g = w.graph
    n_obstacles = len(g.boxes) + len(g.polygons)
    print(f"{args.mission}: ok: {m.name}: {g.n_nodes} nodes, {g.n_edges} edges, {n_obstacles} obstacles, "
          f"{len(m.uavs)} UAVs, max hop {int(g.hop_from_base.max())}, lower bound {w.lower_bound} rounds")
    warning = plane_warning(radios(m))
    if warning is not None:
        print(f"{args.mission}: warning: {warning}", file=sys.stderr)
    for line in logistics_warnings(m, g):
        print(f"{args.mission}: warning: {line}", file=sys.stderr)
    if int(g.hop_from_base.max()) > len(m.uavs):
        print(f"{args.mission}: warning: some nodes are more than {len(m.uavs)} hops from the base and can "
              "never be covered", file=sys.stderr)
    return EXIT_OK


def cmd_simulate(args: argparse.Namespace) -> int:
    from .sweep import ClusterError, SweepSpec, print_patrol_table, print_table, run_sweep

    m = load_world(args.mission).mission  # the sweep builds a world per beta and seed
    if args.max_rounds is not None and args.max_rounds < 1:
        raise UsageError("--max-rounds: must be >= 1")
    if args.min_visits is not None and args.min_visits < 1:
        raise UsageError("--min-visits: must be >= 1")
    if args.jobs < 1:
        raise UsageError("--jobs: must be >= 1")
    check_duration(args.duration)
    if args.cluster is not None and args.jobs != 1:
        raise UsageError("--cluster: runs on the cluster's workers; leave out --jobs")
    betas = args.beta if args.beta else [m.coverage.beta]
    if any(not b >= 0 or b == float("inf") for b in betas):
        raise UsageError("--beta: values must be finite and >= 0")
    if len(set(betas)) != len(betas):
        raise UsageError("--beta: a value given twice (each beta once)")
    spec = SweepSpec(
        mission_path=args.mission,
        betas=tuple(betas),
        seeds=tuple(parse_seeds(args.seeds)),
        policy=args.policy or m.planner.policy,
        solver=args.solver or m.planner.solver,
        min_visits=args.min_visits,
        max_rounds=args.max_rounds,
        log=args.log,
        plots=args.plots,
        duration_s=args.duration,
    )
    try:
        results = run_sweep(m, spec, jobs=args.jobs, cluster=args.cluster,
                            progress=not args.no_progress and sys.stderr.isatty())
    except ClusterError as exc:
        print(f"swarmctl simulate: --cluster: {exc}", file=sys.stderr)
        return EXIT_RUNTIME
    if args.report is not None:
        from .report.sweep import write_sweep_report
        from .sweep import summarise

        index = write_sweep_report(m.name, spec.policy, spec.solver, results, summarise(results), args.report)
        print(f"swarmctl simulate: sweep report in {index}", file=sys.stderr)
    if args.json:
        print(json.dumps({"results": [r.row() for r in results]}, indent=1))
    elif m.coverage.mode == "patrol":
        print_patrol_table(results, sys.stdout)
    else:
        print_table(results, sys.stdout)
    return EXIT_OK if all(r.ended_well for r in results) else EXIT_UNCOVERED


def check_duration(duration_s: float | None) -> None:
    if duration_s is not None and not 0 < duration_s <= DAY_S:
        raise UsageError(f"--duration: {duration_s:g} is no mission time (seconds > 0 and <= {DAY_S:g})")


def cmd_run(args: argparse.Namespace) -> int:
    from .control.runner import run_from_cli

    check_duration(args.duration)
    return run_from_cli(args)


def cmd_sitl(args: argparse.Namespace) -> int:
    from .control.runner import sitl_from_cli

    return sitl_from_cli(args)


def cmd_bench(args: argparse.Namespace) -> int:
    from .bench import run

    return run(args)


COMMANDS = {"validate": cmd_validate, "simulate": cmd_simulate, "run": cmd_run, "sitl": cmd_sitl, "bench": cmd_bench}


def _door(args: argparse.Namespace) -> int:
    from .doors_cli import COMMANDS as DOORS

    return DOORS[args.command](args)


COMMANDS.update(dict.fromkeys(("import-plan", "export-plan", "report", "export-geojson", "export-mcap"), _door))


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its usage line
        return EXIT_INPUT if exc.code else EXIT_OK
    try:
        return COMMANDS[args.command](args)
    except MissionError as exc:
        for problem in exc.problems:
            print(problem, file=sys.stderr)
        return EXIT_INPUT
    except UsageError as exc:
        print(f"swarmctl {args.command}: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except MapBuildError as exc:  # a seed offset whose random obstacles leave no usable map
        print(f"{getattr(args, 'mission', '')}: obstacles: cannot build the map: {exc} "
              "(other seeds, or fewer / smaller random obstacles)", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("swarmctl: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
