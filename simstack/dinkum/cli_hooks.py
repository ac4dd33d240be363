"""``simstack run`` options for glider-native logs: ``--dbd DIR``, ``--dba DIR``, ``--sbd-sensors LIST``.

``simstack run`` calls :func:`add_arguments` on its parser and
:func:`make_observers` on the parsed namespace; both live here so the run
command needs to know nothing about Dinkum files.
"""

from __future__ import annotations

import argparse
import difflib
from pathlib import Path

from simstack.observer import RunObserver

__all__ = ["add_arguments", "make_observers"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("glider-native logs (Dinkum binary / ASCII, readable with dbdreader)")
    g.add_argument(
        "--dbd", metavar="DIR", type=Path, default=None,
        help="write .dbd files (every sensor, truth xs_* included) to DIR, one per segment; "
        "the sensor list also goes to DIR/cache/<crc>.cac",
    )
    g.add_argument("--dba", metavar="DIR", type=Path, default=None, help="write the same data as .dba text to DIR")
    g.add_argument(
        "--sbd-sensors", metavar="LIST", default=None,
        help="also write .sbd files with just these comma-separated sensors (needs --dbd), "
        "e.g. m_depth,m_lat,m_lon,xs_lat,xs_lon",
    )
    g.add_argument(
        "--dbd-factored", action="store_true",
        help="binary files carry no sensor list, only its CRC (as sent by a glider); read them with "
        "cacheDir=DIR/cache",
    )


def _user_error(msg: str) -> Exception:
    from simstack.errors import UserError

    return UserError(msg)


def _check_dir(opt: str, d: Path | None) -> None:
    if d is not None and d.exists() and not d.is_dir():
        raise _user_error(f"{opt} {d}: exists and is not a directory")


def make_observers(args: argparse.Namespace) -> list[RunObserver]:
    """The Dinkum observers the options ask for (none without --dbd / --dba)."""
    dbd = getattr(args, "dbd", None)
    dba = getattr(args, "dba", None)
    sbd_arg = getattr(args, "sbd_sensors", None)
    factored = bool(getattr(args, "dbd_factored", False))
    if sbd_arg and dbd is None:
        raise _user_error("--sbd-sensors needs --dbd DIR (the .sbd files go beside the .dbd files)")
    if factored and dbd is None:
        raise _user_error("--dbd-factored needs --dbd DIR")
    if dbd is None and dba is None:
        return []
    _check_dir("--dbd", dbd)
    _check_dir("--dba", dba)
    from simstack.logtargets import LogTargetError, check_dir_writable

    try:  # before the flight: a logger that cannot write is refused, not dropped mid-run with exit 0
        for opt, d in (("--dbd", dbd), ("--dbd", dbd / "cache" if dbd else None), ("--dba", dba)):
            if d is not None:
                check_dir_writable(d, opt)
    except LogTargetError as e:
        raise _user_error(str(e)) from None
    from simstack.dinkum.observer import DinkumLogger, table_sensors

    sbd = None
    if sbd_arg:
        sbd = [s.strip() for s in sbd_arg.split(",") if s.strip()]
        if not sbd:
            raise _user_error("--sbd-sensors: empty list")
        known = [s.name for s in table_sensors()[0]]
        for name in sbd:
            if name not in known:
                close = difflib.get_close_matches(name, known, n=1)
                hint = f" (did you mean {close[0]}?)" if close else ""
                raise _user_error(f"--sbd-sensors: unknown sensor {name}{hint}")
    return [DinkumLogger(dbd_dir=dbd, dba_dir=dba, sbd_sensors=sbd, factored=factored)]
