"""Log targets claimed before a flight starts, never overwritten, and failures that fail the run.

Why: a run whose log is lost is a run lost -- ``--mcap /dev/full`` and
``--dbd`` into a folder that cannot be written used to print a line and exit
0; a later service run named like an earlier one overwrote its MCAP; two runs
into one ``--dbd`` folder raced on the Dinkum mission number. Every log file
is therefore created with ``O_CREAT | O_EXCL`` (atomic: of two processes
exactly one wins a name, the other takes the next), probed with a write
before the flight starts, and a logger that fails mid-run is reported in the
run's summary and makes the command exit 1.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any, Iterable, Sequence

__all__ = ["LogTargetError", "claim_new_file", "claim_unique", "check_dir_writable", "claim_number",
           "log_failures", "PROBE_BYTES"]

#: bytes written (then truncated away) to prove a target takes data before the flight
PROBE_BYTES = 4096


class LogTargetError(ValueError):
    """A log target that cannot be used: the message names it and why."""


def _create_excl(path: Path) -> int:
    return os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o644)


def _probe(fd: int) -> None:
    left = memoryview(b"\0" * PROBE_BYTES)
    while left:  # a short write is not a failure: the next one says why (ENOSPC, EFBIG)
        left = left[os.write(fd, left):]
    os.fsync(fd)
    os.ftruncate(fd, 0)


def claim_new_file(path: str | os.PathLike, what: str = "log") -> Path:
    """Create ``path`` (and its folders) exclusively and prove it takes a write; an empty file is left.

    Raises LogTargetError if it exists (simstack never overwrites a log), is not
    writable, or the write fails (a full disk).
    """
    p = Path(path)
    if p.exists() and not p.is_file():
        raise LogTargetError(f"{what} {p}: is not a regular file; a log goes into a new file")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        fd = _create_excl(p)
    except FileExistsError:
        raise LogTargetError(f"{what} {p}: exists; simstack never overwrites a log "
                             "(remove it or name another)") from None
    except OSError as e:
        raise LogTargetError(f"{what} {p}: cannot create ({e.strerror or e})") from None
    try:
        _probe(fd)
    except OSError as e:
        os.close(fd)
        p.unlink(missing_ok=True)
        raise LogTargetError(f"{what} {p}: cannot write ({e.strerror or e})") from None
    os.close(fd)
    return p


def claim_unique(directory: str | os.PathLike, stem: str, suffix: str, what: str = "log") -> Path:
    """``directory/stem.suffix``, or ``stem-2.suffix``, ``-3`` ... the first name nobody holds (claimed)."""
    d = Path(directory)
    for k in range(1, 10_000):
        p = d / (f"{stem}{suffix}" if k == 1 else f"{stem}-{k}{suffix}")
        try:
            return claim_new_file(p, what)
        except LogTargetError:
            if not p.exists():
                raise
    raise LogTargetError(f"{what} {d / stem}{suffix}: 10000 names taken")


def check_dir_writable(directory: str | os.PathLike, what: str) -> Path:
    """Create ``directory`` if needed and prove a file can be created and written in it."""
    d = Path(directory)
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise LogTargetError(f"{what} {d}: cannot create the folder ({e.strerror or e})") from None
    probe = d / f".simstack-probe-{os.getpid()}"
    try:
        fd = _create_excl(probe)
    except OSError as e:
        raise LogTargetError(f"{what} {d}: cannot write in the folder ({e.strerror or e})") from None
    try:
        _probe(fd)
    except OSError as e:
        raise LogTargetError(f"{what} {d}: cannot write in the folder ({e.strerror or e})") from None
    finally:
        os.close(fd)
        probe.unlink(missing_ok=True)
    return d


def claim_number(directories: Sequence[Path], stem: str, start: int, limit: int = 9999) -> int:
    """The first number n >= ``start`` (past any ``stem-NN-*`` file there) claimed in every directory.

    A claim is the hidden file ``.stem-NN.claim`` created with O_EXCL in each
    directory: of two runs starting at once exactly one gets ``n``. Used for
    the Dinkum mission number of a day (``glider-YYYY-DDD-NN-SSS``).
    """
    pat = re.compile(re.escape(stem) + r"-(\d+)-\d+\.")
    claim = re.compile(r"\." + re.escape(stem) + r"-(\d+)\.claim$")
    used = [start - 1]
    for d in directories:
        if d.is_dir():
            for p in d.iterdir():
                m = pat.match(p.name) or claim.match(p.name)
                if m:
                    used.append(int(m.group(1)))
    n = max(used) + 1
    while n <= limit:
        got: list[Path] = []
        try:
            for d in directories:
                d.mkdir(parents=True, exist_ok=True)
                c = d / f".{stem}-{n:02d}.claim"
                os.close(_create_excl(c))
                got.append(c)
            return n
        except FileExistsError:
            for c in got:
                c.unlink(missing_ok=True)
            n += 1
    raise LogTargetError(f"{stem}: no free mission number up to {limit} in {', '.join(map(str, directories))}")


def log_failures(observers: Iterable[Any], summary: dict[str, Any]) -> list[str]:
    """Why a run lost (some of) its logs: dropped observers and sidecar errors; empty if none."""
    out = [str(e) for e in summary.get("observer_errors") or []]
    for o in observers:
        rep = getattr(o, "report", None)
        if isinstance(rep, dict):
            for key in ("mcap_error", "error", "last_error"):
                if rep.get(key):
                    out.append(f"{type(o).__name__}: {key.replace('_', ' ')}: {rep[key]}")
            if rep.get("returncode") not in (None, 0) and not out:
                out.append(f"{type(o).__name__}: its log writer exited with code {rep['returncode']}")
    return out
