"""`swarmctl bench KIND`: benchmark scripts shipped with the package, each printing JSON with --json.

Each kind lives in its own module (`swarmctl.bench.<kind>`) with two functions:
`add_arguments(parser)` and `main(args) -> int`. Benchmarks measure and print; they assert nothing
about wall-clock time (tests check their behaviour on tiny cases, never their speed).
"""

from __future__ import annotations

import argparse
import importlib
from typing import Any

__all__ = ["KINDS", "add_parser", "run"]

KINDS: dict[str, str] = {
    "planner": "plan + commit time per round and map build cost, against a networkx reference",
    "controller": "dispatch, link-loss detection, CPU and telemetry rate for 5 to 100 stub UAVs",
    "coverage": "rounds / tether lower bound over the map family (base, clutter, swarm size)",
}


def _module(kind: str) -> Any:
    return importlib.import_module(f"{__name__}.{kind}")


def add_parser(sub: Any) -> None:
    b = sub.add_parser("bench", help="benchmarks: " + ", ".join(KINDS))
    kinds = b.add_subparsers(dest="bench_kind", required=True)
    for kind, help_text in KINDS.items():
        p: argparse.ArgumentParser = kinds.add_parser(kind, help=help_text)
        p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
        try:
            _module(kind).add_arguments(p)
        except ModuleNotFoundError:  # a kind not built yet: the command says so when run
            pass


def run(args: argparse.Namespace) -> int:
    return int(_module(args.bench_kind).main(args))
