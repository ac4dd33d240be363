"""The ``simstack`` command: one entry point, one subcommand per job.

Each subcommand lives next to the code it drives (``simstack/<pkg>/cli.py``)
and exposes ``register(subparsers)``, adding its parser(s) with
``set_defaults(func=handler)``; a handler takes the parsed ``argparse``
namespace and returns the process exit code. This file only collects them.

Exit codes: 0 success, 1 the job ran but failed (e.g. no path to the goal),
2 bad input (unknown argument, malformed file) -- the message says which.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import re
import sys
import warnings
from typing import NoReturn

#: Modules that contribute subcommands, in the order ``--help`` lists them.
COMMAND_MODULES = (
    "simstack.cli.paper",          # paper: the paper's scenario end to end
    "simstack.planner.cli",        # plan
    "simstack.ocean.cli",          # currents
    "simstack.guidance.cli",       # dr-list, simple-sim
    "simstack.glidersim.cli",      # run, tactical
    "simstack.telemetry.cli",      # listen, replay, recover, serve
    "simstack.experiments.cli",    # experiments
    "simstack.campaign.cli",       # campaign
    "simstack.ensemble.cli",       # ensemble: many members on Dask
)

#: command -> (module that registers it, its one-line help), so that
#: ``simstack --help`` imports no subcommand module and ``simstack CMD``
#: imports only CMD's: importing all of them costs ~0.1 s CPU even with their
#: heavy imports deferred (numpy alone ~0.1 s), paid by every command and
#: every ensemble/campaign worker. A module in COMMAND_MODULES whose commands
#: are not listed here still works -- it is imported for every command, as
#: before. ``tests/test_cli_startup.py`` checks each line against what the
#: module registers, so the two cannot drift apart.
COMMAND_INDEX: dict[str, tuple[str, str]] = {
    "paper": ("simstack.cli.paper", "the paper's Table XI scenario end to end: plan, DR list, Simple and "
              "Glider Simulator, Zenoh + MCAP"),
    "plan": ("simstack.planner.cli", "plan a time-optimal path for a scenario file (A*TVE + smoothing)"),
    "currents": ("simstack.ocean.cli", "what simstack reads in current file(s): variables, units, grid, "
                 "times, land"),
    "dr-list": ("simstack.guidance.cli", "turn a planned path into a DR waypoint list / timed heading list "
                "(CALC, SIM or OPT headings)"),
    "simple-sim": ("simstack.guidance.cli", "fly a DR waypoint list or timed heading list in the Simple "
                   "Simulator; where does the glider end up?"),
    "run": ("simstack.glidersim.cli", "fly a mission (.mi, DR list / heading list .csv, goto_list .ma) in "
            "the Glider Simulator"),
    "tactical": ("simstack.glidersim.cli", "tactical data: actual climb-to/dive-to depths, DR and true "
                 "speed (paper VI.C)"),
    "listen": ("simstack.telemetry.cli", "subscribe to simstack telemetry and print / record it"),
    "replay": ("simstack.telemetry.cli", "republish runs' MCAP logs on Zenoh with their original pacing"),
    "recover": ("simstack.telemetry.cli", "rewrite a cut MCAP log (killed run, full disk) as a complete file"),
    "serve": ("simstack.telemetry.cli", "a service on Zenoh that flies submitted missions (submit / status "
              "/ cancel)"),
    "campaign": ("simstack.campaign.cli", "plan on a forecast, fly in the truth, re-plan at every surfacing: "
                 "strategies side by side"),
    "ensemble": ("simstack.ensemble.cli", "an ensemble / Monte Carlo of one plan on Dask: perturbed forecast, "
                 "departure, start, vehicle"),
    "experiments": ("simstack.experiments.cli", "reproduce the paper's section VI (Tables IX-XII, Figs 4-8) "
                    "with a report"),
}


from simstack.errors import UserError  # noqa: E402,F401  (re-exported: the CLI prints it)


class _OneLineParser(argparse.ArgumentParser):
    """argparse whose usage errors are one line (the house rule for bad input), exit 2, worded as a
    :class:`UserError` is; ``--help`` shows the usage. Subcommand parsers inherit the class
    (``add_subparsers`` builds them with the parent's)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _top_parser() -> tuple[argparse.ArgumentParser, argparse._SubParsersAction]:
    parser = _OneLineParser(
        prog="simstack",
        description=(
            "Plan a time-optimal Slocum glider path through a current forecast, turn it "
            "into a dead-reckoning waypoint list or timed heading list, and fly it "
            "faster than real time in the Simple or the Glider Simulator."
        ),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    return parser, sub


def _unindexed_modules() -> list[str]:
    indexed = {module for module, _ in COMMAND_INDEX.values()}
    return [m for m in COMMAND_MODULES if m not in indexed]


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``simstack`` parser.

    ``command=None``: every subcommand fully registered (all modules
    imported; for tests and documentation). ``command`` a name from
    COMMAND_INDEX: only its module is imported (plus any module not in the
    index); any other string (``--help``, a typo): the indexed commands are
    listed by name and one-line help without importing their modules.
    """
    parser, sub = _top_parser()
    if command is None:
        modules = list(COMMAND_MODULES)
    elif command in COMMAND_INDEX:
        modules = [COMMAND_INDEX[command][0], *_unindexed_modules()]
    else:
        modules = _unindexed_modules()
        for name, (_module, help_line) in COMMAND_INDEX.items():
            sub.add_parser(name, help=help_line)
    for name in dict.fromkeys(modules):
        importlib.import_module(name).register(sub)
    return parser


@contextlib.contextmanager
def _notes_as_lines(command: str):
    """A :class:`~simstack.errors.UserNote` raised by the library as one ``warning:`` line on stderr
    (not Python's file:line and source line); other warnings as Python shows them."""
    from simstack.errors import UserNote

    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, UserNote):
            print(f"simstack {command}: warning: {message}", file=sys.stderr)
        else:
            shown(message, category, filename, lineno, file, line)

    warnings.showwarning = show
    try:
        yield
    finally:
        warnings.showwarning = shown


_NEGATIVE_PAIR = re.compile(r"^-\s*[\d.].*[,\s]")


def negative_values_attached(argv: list[str]) -> list[str]:
    """``--start -38.5,30.0`` as ``--start=-38.5,30.0``: argparse reads a value that starts with '-'
    and is not a plain number as an option, so a southern/western LAT,LON could not be typed."""
    out: list[str] = []
    for a in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and _NEGATIVE_PAIR.match(a):
            out[-1] = f"{out[-1]}={a}"
        else:
            out.append(a)
    return out


def main(argv: list[str] | None = None) -> int:
    argv = negative_values_attached(sys.argv[1:] if argv is None else list(argv))
    parser = build_parser(argv[0] if argv else "")
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # a usage error (its one line printed) is bad input like any other: the exit code
        if not e.code:       # --help: argparse's own exit, as before
            raise
        return int(e.code) if isinstance(e.code, int) else 2
    from simstack.resources import resolve_args

    resolve_args(args)  # missions/... from any folder: the repository's own copy
    try:
        with _notes_as_lines(args.command):
            rc = int(args.func(args) or 0)
        sys.stdout.flush()  # a reader that left shows here, not in the interpreter's exit
        return rc
    except BrokenPipeError:  # `simstack run ... | head -2`: the reader left; nothing more to say
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except UserError as e:
        print(f"simstack {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"simstack {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
