"""The output folders and files of long runs (campaign, ensemble): checked before flying, state written
atomically, a failed write named in one line.

Why: a campaign or an ensemble writes for minutes to hours. A folder that cannot be written must be found
before the first flight (a :class:`~simstack.errors.UserError`: exit 2); a disk that fills, a file system
that turns read-only or a permission that goes away during the run ends it with the file and the error
named (:class:`OutputWriteError`: exit 1, with what was kept) instead of a traceback; and the state a
``--resume`` reads is never left half-written: it goes to a temporary file in the same folder, is
``fsync``-ed, then ``os.replace``-d over the old one (atomic on POSIX), so a kill or a full disk leaves the
old file or the new one. The folder probe is :func:`simstack.logtargets.check_dir_writable`'s (one probe
for every output).
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import secrets
from pathlib import Path
from typing import Any, Iterator

from simstack.errors import UserError

__all__ = ["OutputWriteError", "write_whole", "atomic_write_bytes", "atomic_write_text", "atomic_write_json", "writing",
           "check_output_dir", "describe_os_error"]


def describe_os_error(e: OSError) -> str:
    """``No space left on device (ENOSPC)``: the system's words and the code a pilot can search for."""
    name = errno.errorcode.get(e.errno or 0, "")
    text = e.strerror or str(e)
    return f"{text} ({name})" if name else text


class OutputWriteError(Exception):
    """A file of the run's output could not be written (disk full, read-only, permission): exit code 1."""

    def __init__(self, path: str | os.PathLike, err: OSError | str) -> None:
        self.path = Path(path)
        self.reason = describe_os_error(err) if isinstance(err, OSError) else str(err)
        super().__init__(f"{self.path}: cannot write ({self.reason})")


@contextlib.contextmanager
def writing(path: str | os.PathLike, *, discard: tuple[str | os.PathLike, ...] = ()) -> Iterator[Path]:
    """Any OSError while the block writes ``path`` becomes an :class:`OutputWriteError` naming it.

    ``discard``: files the block may leave half-written (a figure, a temp file); removed if it fails."""
    try:
        yield Path(path)
    except (OutputWriteError, OSError) as e:
        for f in discard:
            with contextlib.suppress(OSError):
                os.unlink(f)
        if isinstance(e, OutputWriteError):
            raise
        raise OutputWriteError(path, e) from None


def _fsync_dir(d: Path) -> None:
    try:
        fd = os.open(d, os.O_RDONLY)
    except OSError:  # a platform without directory handles: the rename is still atomic
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_whole(path: str | os.PathLike, data: bytes, *, durable: bool = False) -> Path:
    """Write ``data`` as the file ``path`` whole or not at all: a temp file in the same folder, renamed
    over ``path`` once complete (``durable``: fsync-ed first, and the folder after).

    Why: a file cut by a full disk or a file size limit is worse than none (a ``.dbd`` that dbdreader
    cannot open hides the complete ones beside it; a half ``state.json`` stops a resume). On an OSError
    the temp file is removed (freeing its space), an old ``path`` is untouched and the error is raised
    with ``filename`` = ``path``."""
    p = Path(path)
    # O_EXCL on a fresh name (two writers never share a temp file); mode 0o666 less the umask, as open()
    tmp = p.with_name(f".{p.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                if durable:
                    os.fsync(f.fileno())
            os.replace(tmp, p)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
    except OSError as e:
        raise OSError(e.errno, e.strerror, str(p)) from None
    if durable:
        _fsync_dir(p.parent)
    return p


def atomic_write_bytes(path: str | os.PathLike, data: bytes, *, durable: bool = True) -> Path:
    """:func:`write_whole`, durable by default; a failure is an :class:`OutputWriteError` naming ``path``.

    ``durable=False`` skips the two fsyncs: still all or nothing against a kill or a full disk, not
    against a power cut (for many small files a reader checks anyway: 1-2 ms a file instead of 7-17 ms on
    ext4 here: benchmarks/outfiles.py)."""
    with writing(path):
        return write_whole(path, data, durable=durable)


def atomic_write_text(path: str | os.PathLike, text: str, *, durable: bool = True) -> Path:
    """:func:`atomic_write_bytes` of ``text`` in UTF-8."""
    return atomic_write_bytes(path, text.encode("utf-8"), durable=durable)


def atomic_write_json(path: str | os.PathLike, obj: Any, *, durable: bool = True, **dumps: Any) -> Path:
    """:func:`atomic_write_bytes` of ``json.dumps(obj, **dumps)`` and a final newline."""
    return atomic_write_text(path, json.dumps(obj, **dumps) + "\n", durable=durable)


def check_output_dir(path: str | os.PathLike, what: str, *, keep: bool = True) -> Path:
    """Prove ``path`` can be created and written (a probe file written, fsync-ed, removed) before any flight.

    Raises :class:`UserError` (exit 2) naming the folder and why; the folders this check created are then
    removed again (a refused run leaves nothing behind), and also after a pass with ``keep=False`` (for a
    caller whose other checks come first, the folder made later)."""
    from simstack.logtargets import LogTargetError, check_dir_writable

    d = Path(path)
    if d.exists() and not d.is_dir():
        raise UserError(f"{what} {d}: is not a folder")
    missing = []
    a = d.absolute()
    while not a.exists() and a != a.parent:
        missing.append(a)
        a = a.parent
    ok = False
    try:
        check_dir_writable(d, what)
        ok = True
    except LogTargetError as e:
        raise UserError(f"{e}; expected a folder simstack can create and write in (free space, write "
                        "permission, a file system mounted read-write)") from None
    finally:
        if not (ok and keep):
            for m in missing:  # deepest first
                with contextlib.suppress(OSError):
                    m.rmdir()
    return d
