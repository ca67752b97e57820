"""The `swarmctl` command: parse arguments, call one function per subcommand, map errors to exit codes
(the text users see is ABOUT, the exit codes below and EXAMPLES).

Exit codes (swarmctl.exitcodes; a test keeps this table equal to it):
  0  done (validate: the file is good; simulate / run: coverage reached, or a patrol ran to its end)
  1  the run failed at run time (a link, a vehicle, an internal error)
  2  bad input: the mission file or the command line (one line per problem on stderr)
  3  the run ended without coverage (round or time limit reached)
  4  the vehicles are not what the mission says (wrong sysid, duplicates, too few answered, init: none)
  5  the goal became unreachable (too few UAVs left to reach every target in time)
  6  the flight ended, but its log or checkpoint could not be written (records lost)
  7  doctor: at least one check failed (its line says the fix)
  130 interrupted (Ctrl-C, SIGTERM, SIGHUP); in flight, everyone was landed first
"""

from __future__ import annotations

import argparse
import difflib
import importlib.metadata
import json
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from ..core.vocab import POLICY_NAMES
from ..errors import EXIT_INPUT, EXIT_INTERRUPTED, EXIT_OK, EXIT_UNCOVERED, SwarmctlError, UsageError, help_table
from ..mission.model import DAY_S
from ..sim.seeds import parse_seeds
from ..world import load_world, validate_warnings

__all__ = ["main"]


ABOUT = """\
swarmctl flies a swarm of PX4 quadcopters over MAVLink (MAVSDK): the UAVs keep a radio chain
from a base station to a master UAV while they cover an area, each round re-planned. It also
simulates missions offline, sweeps them, and writes reports, QGroundControl plans, GeoJSON and
MCAP. Start with `swarmctl init --discover` with the vehicles (or PX4 SITL) running, then
`swarmctl doctor MISSION`. Each subcommand's own --help says more."""

EXAMPLES = """\
examples:
  swarmctl run missions/demo.yaml --sitl                # the demo: 5 simulated vehicles, about 30 s
  swarmctl init --discover 14540-14544 --out m.yaml     # a mission for the vehicles on the network
  swarmctl simulate missions/paper_70x70.yaml --policy lookahead --seeds 0-9   # a sweep offline"""

POLICY_HELP = ("planner policy (default: the mission's planner.policy, reach-cheap when it names none): "
               "`reach-cheap` reach-ahead's rounds with each round's master where the chain is cheapest (chains "
               "cheaper than the chapter's naive chain), or lookahead's where a trial of both says they cover "
               "sooner; `lookahead` swarmctl's one-round lookahead, the quickest to plan; `reach` near the tether "
               "bound on every map shape and the best patrols (idleness in seconds, revisit compliance), slower "
               "to plan; `reach-ahead` reach's rounds with its cover cycle made in the background (a flight's "
               "round loop never waits for it); `chapter` the "
               "chapter's loop as written, only to reproduce its tables (many more rounds to cover)")
MISSION_HELP = "the mission file (YAML; see docs/mission-file.md)"


class _Parser(argparse.ArgumentParser):
    """An argparse parser whose errors end with `did you mean ...?` for a mistyped subcommand or
    option."""

    argv: Sequence[str] = ()  # what main parses: the subcommand typed picks the options to suggest

    def error(self, message: str) -> NoReturn:
        hint = suggestion(self, message, self.argv)
        super().error(message + (f"; did you mean {hint}?" if hint else ""))


def _known_options(parser: argparse.ArgumentParser, argv: Sequence[str]) -> list[str]:
    """The option strings of this parser and of the subcommand (and sub-subcommand) in argv."""
    out: list[str] = []
    for a in parser._actions:
        out.extend(a.option_strings)
        if isinstance(a, argparse._SubParsersAction):
            chosen = next((w for w in argv if w in a.choices), None)
            if chosen is not None:
                out.extend(_known_options(a.choices[chosen], argv[list(argv).index(chosen) + 1:]))
    return out


def suggestion(parser: argparse.ArgumentParser, message: str, argv: Sequence[str] = ()) -> str | None:
    """The nearest known subcommand (for `invalid choice`) or option (for `unrecognized
    arguments`) to what was typed, or None."""
    if (m := re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)) is not None:
        words, choices = [m.group(1)], re.findall(r"'([^']*)'", m.group(2))
    elif message.startswith("unrecognized arguments: "):
        words = [w.split("=", 1)[0] for w in message.split(": ", 1)[1].split() if w.startswith("--")]
        choices = sorted(set(_known_options(parser, argv)))
    else:
        return None
    for word in words:
        close: list[str] = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
        if close:
            return close[0]
    return None


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="swarmctl", description=ABOUT, formatter_class=argparse.RawDescriptionHelpFormatter,
                epilog="exit codes:\n" + help_table() + "\n\n" + EXAMPLES)
    p.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)

    v = sub.add_parser("validate", help="check a mission file (one line per problem; warnings for bad news)")
    v.add_argument("mission", help=MISSION_HELP)

    s = sub.add_parser("simulate", help="run the rounds offline (no MAVLink), print metrics")
    s.add_argument("mission", help=MISSION_HELP)
    s.add_argument("--beta", type=float, nargs="+", help="one or more beta values, >= 0 (default: the mission's)")
    s.add_argument("--seeds", default="0", help="seed offsets: 3, 0-9 or 0,2,5 (default 0)")
    s.add_argument("--min-visits", type=int, help="coverage goal, visits per target (default: the mission's)")
    s.add_argument("--policy", choices=list(POLICY_NAMES), help=POLICY_HELP)
    s.add_argument("--solver", choices=["dual-ascent", "exact"],
                   help="chain solver (default: the mission's planner.solver)")
    s.add_argument("--max-rounds", type=int, help="round cap (default: planner.max_rounds)")
    s.add_argument("--duration", type=float, metavar="S",
                   help="mission seconds to run for (default: coverage.duration_s); a patrol's length")
    s.add_argument("--log", type=Path,
                   help="JSONL run log (FILE-b<beta>-s<seed>.jsonl for several runs; default: none)")
    s.add_argument("--plots", type=Path, help="write PNG figures to this folder (default: none)")
    s.add_argument("--report", type=Path,
                   help="write a sweep report (index.html: every run, medians) to this folder (default: none)")
    s.add_argument("--json", action="store_true", help="print results as JSON")
    s.add_argument("--jobs", type=int, default=1, help="parallel worker processes for sweeps (default 1)")
    s.add_argument("--cluster", metavar="tcp://HOST:8786",
                   help="run the sweep on this Dask distributed scheduler (pip install 'swarmctl[cluster]'; "
                        "default: local processes)")
    s.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")

    r = sub.add_parser("run", help="fly the mission over MAVLink")
    r.add_argument("mission", help=MISSION_HELP)
    r.add_argument("--sitl", action="store_true", help="start the bundled sitl_stub for the mission's UAVs first")
    r.add_argument("--speed-factor", type=float,
                   help="simulation speed factor: the stub's with --sitl, else that of the PX4 SITL you run "
                        "(default: the mission's sitl.speed_factor with --sitl, else 1)")
    r.add_argument("--max-rounds", type=int, help="round cap (default: planner.max_rounds)")
    r.add_argument("--duration", type=float, metavar="S",
                   help="mission seconds to fly for (default: coverage.duration_s); a patrol's length")
    r.add_argument("--log", type=Path, help="write the flight's JSONL run log here (default: none)")
    r.add_argument("--checkpoint", type=Path,
                   help="keep the mission state in this file after every round, for --resume (default: none)")
    r.add_argument("--resume", action="store_true", help="carry on from --checkpoint's state (needs --checkpoint)")
    r.add_argument("--policy", choices=list(POLICY_NAMES), help=POLICY_HELP)
    r.add_argument("--quiet", action="store_true", help="no live status")
    r.add_argument("--foxglove", metavar="[HOST:]PORT",
                   help="stream the run live to Foxglove (WebSocket server; host default 127.0.0.1): the topics "
                        "export-mcap writes; needs the foxglove-sdk package (extra `foxglove`; default: off)")
    r.add_argument("--console", metavar="[HOST:]PORT",
                   help="serve the operator's console beside the flight (a page and an HTTP API; host default "
                        "127.0.0.1; port 0: any free one): it prints `console: URL` with the run's token once; "
                        "needs the extra `console` (default: off)")
    r.add_argument("--console-token-file", type=Path, metavar="FILE",
                   help="the console's token (first line of FILE, 16-256 characters) instead of a random one; "
                        "needed to bind the console to anything but loopback (default: a new random token per run)")

    t = sub.add_parser("sitl", help="run the bundled sitl_stub: one vehicle per mission UAV, at the base")
    t.add_argument("mission", help=MISSION_HELP)
    t.add_argument("--speed-factor", type=float, help="simulation speed factor (default: the mission's "
                                                      "sitl.speed_factor)")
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

    from ..bench import add_parser as add_bench_parser
    from ..setup.commands import add_parsers as add_setup_parsers
    from .doors import add_parsers as add_door_parsers

    add_setup_parsers(sub)
    add_bench_parser(sub)
    add_door_parsers(sub)
    return p


def _version() -> str:
    try:
        return importlib.metadata.version("swarmctl")
    except importlib.metadata.PackageNotFoundError:  # run from a source tree, not installed
        return "unknown (not installed)"


def cmd_validate(args: argparse.Namespace) -> int:
    w = load_world(args.mission)
    m = w.mission
    g = w.graph
    n_obstacles = len(g.boxes) + len(g.polygons)
    print(f"{args.mission}: ok: {m.name}: {g.n_nodes} nodes, {g.n_edges} edges, {n_obstacles} obstacles, "
          f"{len(m.uavs)} UAVs, max hop {int(g.hop_from_base.max())}, lower bound {w.lower_bound} rounds")
    for line in validate_warnings(w):
        print(f"{args.mission}: warning: {line}", file=sys.stderr)
    return EXIT_OK


def cmd_simulate(args: argparse.Namespace) -> int:
    from ..sim.sweep import SweepSpec, print_patrol_table, print_table, run_sweep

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
    # a scheduler that cannot be used: ClusterError, `swarmctl simulate: --cluster: why`, exit 1
    results = run_sweep(m, spec, jobs=args.jobs, cluster=args.cluster,
                        progress=not args.no_progress and sys.stderr.isatty())
    if args.report is not None:
        from ..sim.report import write_sweep_report
        from ..sim.sweep import summarise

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
    from .run import run_from_cli

    check_duration(args.duration)
    return run_from_cli(args)


def cmd_sitl(args: argparse.Namespace) -> int:
    from .run import sitl_from_cli

    return sitl_from_cli(args)


def cmd_bench(args: argparse.Namespace) -> int:
    from ..bench import run

    return run(args)


def cmd_init(args: argparse.Namespace) -> int:
    from ..setup.commands import cmd_init as init

    return init(args)


def cmd_doctor(args: argparse.Namespace) -> int:
    from ..setup.commands import cmd_doctor as doctor

    return doctor(args)


COMMANDS = {"validate": cmd_validate, "simulate": cmd_simulate, "run": cmd_run, "sitl": cmd_sitl, "bench": cmd_bench,
            "init": cmd_init, "doctor": cmd_doctor}


def _door(args: argparse.Namespace) -> int:
    from .doors import COMMANDS as DOORS

    return DOORS[args.command](args)


COMMANDS.update(dict.fromkeys(("import-plan", "export-plan", "report", "export-geojson", "export-mcap"), _door))


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    _Parser.argv = tuple(sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its usage line
        return EXIT_INPUT if exc.code else EXIT_OK
    try:
        return COMMANDS[args.command](args)
    except SwarmctlError as exc:  # every error a user can act on, mapped here and only here
        for line in exc.lines(args.command, str(getattr(args, "mission", "") or "")):
            print(line, file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("swarmctl: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
