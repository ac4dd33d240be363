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
import importlib
import sys

#: Modules that contribute subcommands, in the order ``--help`` lists them.
COMMAND_MODULES = (
    "simstack.cli.paper",          # paper: the paper's scenario end to end
    "simstack.planner.cli",        # plan
    "simstack.guidance.cli",       # dr-list, simple-sim
    "simstack.glidersim.cli",      # run, tactical
    "simstack.telemetry.cli",      # listen, replay, serve
    "simstack.experiments.cli",    # experiments
    "simstack.campaign.cli",       # campaign
)


from simstack.errors import UserError  # noqa: E402,F401  (re-exported: the CLI prints it)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="simstack",
        description=(
            "Plan a time-optimal Slocum glider path through a current forecast, turn it "
            "into a dead-reckoning waypoint list or timed heading list, and fly it "
            "faster than real time in the Simple or the Glider Simulator."
        ),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except UserError as e:
        print(f"simstack {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"simstack {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
