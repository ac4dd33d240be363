"""Telemetry options for ``simstack run`` (found by ``simstack.glidersim.cli``).

Defaults: every run writes ``logs/<glider>-<time>.mcap`` and publishes on
Zenoh from an embedded peer that listens on loopback only and tries to
connect to ``tcp/127.0.0.1:7447`` -- where ``simstack listen`` listens by
default -- so ``simstack listen`` in one terminal and ``simstack run`` in
another just work, and nothing leaves the machine. ``--connect`` /
``--listen`` replace those endpoints to join a real Zenoh network.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..observer import RunObserver
from . import LOCAL_ENDPOINT


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from simstack.limits import FIX_EVERY_S, arg

    g = parser.add_argument_group("telemetry (Zenoh) and MCAP log")
    g.add_argument("--glider", default=None, metavar="NAME",
                   help="glider name in key expressions simstack/NAME/... and the log name (default: the mission's)")
    g.add_argument("--mcap", default=None, metavar="PATH", help="MCAP log path (default: logs/NAME-TIME.mcap)")
    g.add_argument("--no-mcap", action="store_true", help="write no MCAP log")
    z = g.add_mutually_exclusive_group()
    z.add_argument("--zenoh", dest="zenoh", action="store_true", default=True, help="publish on Zenoh (default)")
    z.add_argument("--no-zenoh", dest="zenoh", action="store_false", help="do not publish on Zenoh")
    g.add_argument("--connect", action="append", default=None, metavar="ENDPOINT",
                   help=f"Zenoh endpoint to connect to (repeatable; default {LOCAL_ENDPOINT}, where simstack listen listens)")
    g.add_argument("--listen", action="append", default=None, metavar="ENDPOINT",
                   help="Zenoh endpoint to listen on (repeatable; default tcp/127.0.0.1 on a free port)")
    g.add_argument("--fix-every", type=arg(FIX_EVERY_S), default=20.0, metavar="S",
                   help="seconds of mission time between foxglove.LocationFix track points (0: every cycle; default 20)")


def _mission_files(args: argparse.Namespace) -> dict[str, str]:
    """The mission file the user named and, for a .mi, the .ma files beside it (attached to the log)."""
    out: dict[str, str] = {}
    p = Path(str(getattr(args, "mission", "")))
    if not p.is_file():
        return out
    try:
        out[p.name] = p.read_text(errors="replace")
    except OSError:
        return out
    if p.suffix.lower() == ".mi":
        for d in (p.parent / "mafiles", p.parent.parent / "mafiles"):
            if d.is_dir():
                for ma in sorted(d.glob("*.ma"))[:200]:
                    try:
                        out[f"mafiles/{ma.name}"] = ma.read_text(errors="replace")
                    except OSError:
                        pass
                break
    return out


def make_observers(args: argparse.Namespace) -> list[RunObserver]:
    """The telemetry observer for ``simstack run`` (none with --no-mcap --no-zenoh)."""
    from ..errors import UserError
    from .observer import telemetry_observers

    fix_every = getattr(args, "fix_every", 20.0)
    from simstack.limits import FIX_EVERY_S
    FIX_EVERY_S.check(fix_every, "--fix-every")  # the limit the service checks too
    try:
        from .schema import glider_name

        glider = glider_name(getattr(args, "glider", None), getattr(args, "mission", None))
        connect = args.connect if args.connect is not None else [LOCAL_ENDPOINT]
        obs = telemetry_observers(
            glider=glider,
            mcap_path=False if args.no_mcap else (args.mcap or True),
            zenoh=args.zenoh,
            connect=connect,
            listen=args.listen,
            fix_every_s=fix_every,
            match_wait_s=0.5 if args.connect is None else 1.0,
            files=_mission_files(args),
        )
    except ValueError as e:
        raise UserError(str(e)) from None
    return list(obs)
