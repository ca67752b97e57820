"""The `swarmctl` command: one parser and one place that maps errors to exit codes (`app`), the
doors' subcommands (`doors`: QGroundControl plans, GeoJSON, MCAP, the report), and `run` (a
mission flown from the command line: signals, the live table, the outputs)."""

from .app import main

__all__ = ["main"]
