"""What can go wrong for a user, in one place: the exit codes of the `swarmctl` command and the
one error type, `SwarmctlError`, whose kinds (a bad mission file, a bad command line, vehicles
that are not what the mission says, ...) each carry their exit code and the lines to print.
The CLI maps every one of them in one handler (`cli.app.main`).

Scripts branch on the numbers (README documents them), so they never change; each member's
docstring is the line the CLI's help text gives for it (a test keeps the two equal).
"""

from __future__ import annotations

from enum import IntEnum
from typing import ClassVar

__all__ = [
    "SwarmctlError",
    "UsageError",
    "ExitCode",
    "EXIT_OK",
    "EXIT_RUNTIME",
    "EXIT_INPUT",
    "EXIT_UNCOVERED",
    "EXIT_SETUP",
    "EXIT_UNREACHABLE",
    "EXIT_DATA_LOST",
    "EXIT_CHECKS_FAILED",
    "EXIT_INTERRUPTED",
]


class ExitCode(IntEnum):
    """A process exit status; an int, so it goes straight to `sys.exit` or `SystemExit`."""

    def __new__(cls, value: int, doc: str) -> ExitCode:
        member = int.__new__(cls, value)
        member._value_ = value
        member.__doc__ = doc
        return member

    OK = 0, "done (validate: the file is good; simulate / run: coverage reached, or a patrol ran to its end)"
    RUNTIME = 1, "the run failed at run time (a link, a vehicle, an internal error)"
    INPUT = 2, "bad input: the mission file or the command line (one line per problem on stderr)"
    UNCOVERED = 3, "the run ended without coverage (round or time limit reached)"
    SETUP = 4, "the vehicles are not what the mission says (wrong sysid, duplicates, too few answered, init: none)"
    UNREACHABLE = 5, "the goal became unreachable (too few UAVs left to reach every target in time)"
    DATA_LOST = 6, "the flight ended, but its log or checkpoint could not be written (records lost)"
    CHECKS_FAILED = 7, "doctor: at least one check failed (its line says the fix)"
    INTERRUPTED = 130, "interrupted (Ctrl-C, SIGTERM, SIGHUP); in flight, everyone was landed first"


# the names the CLI and the runner have always used
EXIT_OK = ExitCode.OK
EXIT_RUNTIME = ExitCode.RUNTIME
EXIT_INPUT = ExitCode.INPUT
EXIT_UNCOVERED = ExitCode.UNCOVERED
EXIT_SETUP = ExitCode.SETUP
EXIT_UNREACHABLE = ExitCode.UNREACHABLE
EXIT_DATA_LOST = ExitCode.DATA_LOST
EXIT_CHECKS_FAILED = ExitCode.CHECKS_FAILED
EXIT_INTERRUPTED = ExitCode.INTERRUPTED


def help_table() -> str:
    """The exit-code table as the CLI's docstring writes it (two-space indent, code, text)."""
    return "\n".join(f"  {int(c):<2} {c.__doc__}" for c in ExitCode)


class SwarmctlError(Exception):
    """An error a user can act on, not a crash: `lines` are printed on stderr (one per problem),
    and the command ends with `exit_code`. Every kind of it is a subclass that sets the code
    (and, where its text names its own file, prints it bare)."""

    exit_code: ClassVar[ExitCode] = ExitCode.RUNTIME
    prefixed: ClassVar[bool] = True  # print as `swarmctl COMMAND: line`

    def lines(self, command: str, source: str = "") -> list[str]:
        """What to print when `command` (a subcommand's name) given the input file `source` fails
        with this error."""
        lines = str(self).splitlines() or [type(self).__name__]
        return [f"swarmctl {command}: {line}" for line in lines] if self.prefixed else lines


class UsageError(SwarmctlError):
    """A command line that cannot be run (a bad option value, options that do not go together)."""

    exit_code = ExitCode.INPUT
