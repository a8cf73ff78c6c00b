"""The ``flexarm`` command. Every user error is one line on stderr and exit code 2."""
# The docstring above is also the parser's description (``flexarm --help``): keep it to that line.
# This module owns the command line only: the parser, generated from each command's settings
# (flexarm.app.settings, by flexarm.app.flags), and the exit codes; what a command does is in
# flexarm.app.commands. It imports no kernel module and no plotting library: `flexarm --help` and a
# refused flag stay quick (tests/app/test_cli_speed.py checks it).
from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import time

from flexarm.app import commands, settings
from flexarm.app.config import refuse_unread
from flexarm.app.flags import add_command, given, settings_of
from flexarm.errors import ClusterError, ConfigError

COMMANDS = {
    "equilibria": (settings.Equilibria, commands.equilibria),
    "simulate": (settings.Simulate, commands.simulate),
    "plan": (settings.Plan, commands.plan),
    "track": (settings.Track, commands.track),
    "plot": (settings.Plot, commands.plot),
    "score": (settings.Score, commands.score),
    "presets": (settings.Presets, commands.presets),
    "robustness": (settings.Robustness, commands.robustness),
    "animate": (settings.Animate, commands.animate),
    "benchmark": (settings.Benchmark, commands.benchmark),
    "tune": (settings.Tune, commands.tune),
    "export": (settings.Export, commands.export),
    "all": (settings.All, commands.job),
}
"""Each subcommand: its settings and what runs it."""


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (the usage is one ``--help`` away)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand, generated from :data:`COMMANDS`."""
    from flexarm import __version__

    parser = _Parser(prog="flexarm", description=__doc__, epilog=EXIT_CODES,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"flexarm {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, (cls, func) in COMMANDS.items():
        add_command(sub, name, cls, func)
    return parser


EXIT_CODES = """exit codes:
  0  done, and the result reached its goal (a plan converged, a run succeeded)
  1  done, but the result missed its goal (a plan did not converge, a run missed or diverged), or a
     cluster lost its workers during the run (one line; nothing written)
  2  a user's mistake: a bad value, file or option (one line on stderr, nothing written)
  3  an internal error (a bug: set FLEXARM_DEBUG=1 for the traceback)
  130  interrupted (143: terminated); what it had not finished writing is removed"""
"""The exit codes of :func:`main`, shown at the end of ``flexarm --help``."""


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C would be, so that the same clean-up runs."""


_INTERRUPTS: list[int] = []
"""The signals (SIGINT, SIGTERM) that reached this run: a library that catches the interrupt raised in it and
fails otherwise (numba, interrupted while it compiles, then finds no compiled object) was interrupted all the same."""


def _signalled(signum, frame):
    """SIGTERM as :class:`_Terminated`, SIGINT as Python's KeyboardInterrupt; either remembered."""
    _INTERRUPTS.append(signum)
    raise _Terminated if signum == signal.SIGTERM else KeyboardInterrupt


def _interrupted(terminated: bool) -> int:
    print("flexarm: interrupted; whatever it had not finished writing was removed", file=sys.stderr)
    return 143 if terminated else 130


def _join_negative_values(argv: list[str]) -> list[str]:
    """``--x0 -0.5,0.5,0,0`` as ``--x0=-0.5,0.5,0,0``: argparse would take a value that starts with a
    minus sign for an option (no flexarm option starts with a digit, inf or nan, so this is never
    ambiguous; ``-inf`` is then refused as the number it is not)."""
    out: list[str] = []
    for arg in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and re.match(r"-(\.?\d|inf|nan)", arg):
            out[-1] = f"{out[-1]}={arg}"
        else:
            out.append(arg)
    return out


def _process_age(now: float) -> float | None:
    """Seconds this process had run at ``time.perf_counter()`` reading ``now`` (Python, numpy and numba
    starting up, before :func:`main`); None where the system does not say (it is read from /proc)."""
    try:
        with open("/proc/self/stat") as f:
            ticks = int(f.read().rsplit(")", 1)[1].split()[19])  # field 22, starttime, after the name
        age = time.clock_gettime(time.CLOCK_BOOTTIME) - ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, AttributeError):
        return None
    age -= time.perf_counter() - now
    return age if 0.0 <= age < 600.0 else None


def main(argv=None) -> int:
    """Run the command ``argv`` (default: the process's arguments); returns the exit code."""
    started = time.perf_counter()
    parser = build_parser()
    try:
        args = parser.parse_args(_join_negative_values(list(sys.argv[1:] if argv is None else argv)))
    except SystemExit as exc:  # --help, --version, or a malformed command line (already printed)
        return int(exc.code or 0)
    signal.signal(signal.SIGTERM, _signalled)  # a kill cleans up as Ctrl-C does
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:  # Python's own: Ctrl-C, remembered
        signal.signal(signal.SIGINT, _signalled)
    _INTERRUPTS.clear()
    try:
        chosen = settings_of(args)
        refuse_unread(chosen.unread(), given(chosen))  # before any work, and before loading any
        from flexarm.app.artifacts import Stopwatch

        clock = Stopwatch(before=_process_age(started) if argv is None else None, started=started)
        return args.func(chosen, clock)
    except (ValueError, FileNotFoundError, ConfigError) as exc:
        print(f"flexarm: error: {exc}", file=sys.stderr)
        return 2
    except ClusterError as exc:  # a run that failed, not the user's mistake; nothing half-written is left
        print(f"flexarm: failed: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # the reader went away (`| head`): stop quietly, as a command killed by SIGPIPE
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error as Python flushes it
        return 141
    except KeyboardInterrupt as exc:
        return _interrupted(isinstance(exc, _Terminated))
    except Exception as exc:  # a bug: one line for the user, the traceback on request
        if _INTERRUPTS:  # an interrupt that a library turned into its own error
            return _interrupted(signal.SIGTERM in _INTERRUPTS)
        if os.environ.get("FLEXARM_DEBUG"):
            raise
        print(f"flexarm: internal error: {type(exc).__name__}: {exc} (set FLEXARM_DEBUG=1 for the traceback)",
              file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
