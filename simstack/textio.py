"""One line reader for every text format simstack parses (.mi, .ma, CSV, TOML, sensor lists).

Why: ``str.splitlines()`` also breaks at form feed, vertical tab,
``\\x1c``-``\\x1e``, NEL (``\\x85``, the cp1252 ellipsis seen through latin-1)
and U+2028/U+2029, so a character inside a comment can turn the rest of the
comment into a live mission line. Gliders, SFMC and every editor pilots use
end lines with ``\\n``, ``\\r\\n`` or a bare ``\\r``; nothing else ends a line
here. A UTF-8 byte-order mark (Notepad) is dropped. Errors name the file and
the encoding that was expected.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Collection

__all__ = ["split_lines", "read_text", "read_lines", "toml_line", "load_toml", "TomlLocator", "TextFileError", "BOM",
           "read_commented_csv", "CommentedCsv", "parse_number_row"]

BOM = "\ufeff"
_EOL = re.compile(r"\r\n|\r|\n")


class TextFileError(ValueError):
    """A text file that cannot be read as text (missing, unreadable, wrong encoding)."""


def split_lines(text: str) -> list[str]:
    """Lines of ``text`` split at ``\\n``, ``\\r\\n`` and ``\\r`` only (a leading BOM dropped).

    A final line end does not make an extra empty line (as ``splitlines``).
    """
    if text.startswith(BOM):
        text = text[1:]
    lines = _EOL.split(text)
    if lines and lines[-1] == "":
        lines.pop()
    return lines


def read_text(path: str | Path, encoding: str = "utf-8") -> str:
    """The whole file as text, BOM dropped; a clear one-line error naming the file otherwise."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise TextFileError(f"{p}: no such file") from None
    except IsADirectoryError:
        raise TextFileError(f"{p}: is a folder, expected a text file") from None
    except OSError as e:
        raise TextFileError(f"{p}: cannot read ({e.strerror or e})") from None
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise TextFileError(f"{p}:{line}: not {encoding.upper()} text (byte 0x{data[e.start]:02x} at offset "
                            f"{e.start}); expected a {encoding.upper()} text file") from None
    return text[1:] if text.startswith(BOM) else text


def read_lines(path: str | Path, encoding: str = "utf-8") -> list[str]:
    """``split_lines(read_text(path))``."""
    return split_lines(read_text(path, encoding))


def toml_line(lines: list[str], table: str | None, key: str | None, nth: int = 0) -> int | None:
    """1-based line of ``key`` in the ``nth`` ``[table]`` / ``[[table]]`` of a TOML file's ``lines``.

    ``table`` None: a top-level key, or the header of a top-level table ``[key]``.
    ``key`` None: the table's header line. A key not found in its table: the header line.
    """
    start, seen = 0, -1
    if table is None and key is not None:  # a top-level table header [key] or [[key]]
        hdr = re.compile(r"^\s*\[\[?\s*" + re.escape(key) + r"\s*\]\]?\s*(#.*)?$")
        for i, ln in enumerate(lines):
            if hdr.match(ln):
                return i + 1
    if table is not None:
        hdr = re.compile(r"^\s*\[\[?\s*" + re.escape(table) + r"\s*\]\]?\s*(#.*)?$")
        for i, ln in enumerate(lines):
            if hdr.match(ln):
                seen += 1
                if seen == nth:
                    start = i
                    break
        else:
            return None
        if key is None:
            return start + 1
    if key is None:
        return None
    kre = re.compile(r"^\s*" + re.escape(key) + r"\s*=")
    for i in range(start, len(lines)):
        if re.match(r"^\s*\[", lines[i]) and (i > start or table is None):
            break
        if kre.match(lines[i]):
            return i + 1
    return start + 1 if table is not None else None


def load_toml(path: str | Path, error: type[Exception], unreadable: str = "") -> tuple[dict, str]:
    """The parsed TOML file and its text; an unreadable or malformed file raises ``error``
    with a one-line ``file:line: not valid TOML: ...`` (the spec files all report the same way).

    ``unreadable``: words put before the reason a file cannot be read (``"cannot read scenario file: "``).
    """
    path = Path(path)
    try:
        text = read_text(path)
    except TextFileError as e:
        raise error(f"{unreadable}{e}") from None
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"line (\d+)", str(e))
        line = m.group(1) if m else None
        if line is None and "end of document" in str(e):  # tomllib names no line there: the last one
            line = max(1, len(split_lines(text)))
        where = f"{path}:{line}" if line else str(path)
        raise error(f"{where}: not valid TOML: {e}") from None


class TomlLocator:
    """Where a key is in a TOML file, so a spec's errors read ``file:line: [table] key: what``."""

    def __init__(self, path: Path, text: str, error: type[Exception]) -> None:
        self.path, self.text, self.lines, self.error_type = path, text, split_lines(text), error

    def line_of(self, table: str | None, key: str | None, nth: int = 0) -> int | None:
        return toml_line(self.lines, table, key, nth)

    def error(self, table: str | None, key: str | None, msg: str, nth: int = 0) -> Exception:
        line = self.line_of(table, key, nth)
        where = f"{self.path}:{line}" if line else str(self.path)
        what = (f"[{table}] " if table else "") + (f"{key}: " if key else "")
        return self.error_type(f"{where}: {what}{msg}")


@dataclass(frozen=True)
class CommentedCsv:
    """A small CSV file of numbers: ``# key: value`` lines before the header are its metadata."""

    header: list[str]
    rows: list[tuple[int, list[float]]]  # (1-based line, values)
    meta: dict[str, tuple[str, int]]  # key: (value, 1-based line)


def read_commented_csv(path: str | Path, kind: str, headers: list[list[str]], optional: Collection[str],
                       error: type[ValueError]) -> CommentedCsv:
    """Read one of the project's commented-CSV files (path files, DR and heading lists).

    One reader so every format skips comments, takes metadata and reports ``FILE:LINE: what was
    expected`` alike; ``kind`` names the format in errors, ``error`` is its exception class.
    """
    path = Path(path)
    try:
        lines = read_lines(path)
    except TextFileError as e:
        raise error(f"cannot read {kind}: {e}") from None
    meta: dict[str, tuple[str, int]] = {}
    header: list[str] | None = None
    rows: list[tuple[int, list[float]]] = []
    for lineno, line in enumerate(lines, start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            body = s[1:].strip()
            if header is None and ":" in body:
                k, v = body.split(":", 1)
                meta[k.strip()] = (v.strip(), lineno)
            continue
        cells = [c.strip() for c in s.split(",")]
        if header is None:
            if cells not in headers:
                raise error(f"{path}:{lineno}: expected {kind} header "
                            + " or ".join(",".join(h) for h in headers) + f", got {s!r}")
            header = cells
            continue
        rows.append((lineno, parse_number_row(path, lineno, header, cells, optional, error)))
    if header is None:
        raise error(f"{path}: no {kind} header line found (expected {','.join(headers[0])})")
    return CommentedCsv(header, rows, meta)


def parse_number_row(path, lineno: int, header: list[str], cells: list[str],
                     optional: Collection[str], error: type[ValueError]) -> list[float]:
    """One CSV data row of finite numbers; an empty cell in an ``optional`` column is NaN.

    Shared by every small CSV format of the project (path files, DR and
    heading lists) so they all report ``FILE:LINE: what was expected`` alike;
    ``error`` is the format's own exception class.
    """
    if len(cells) != len(header):
        raise error(f"{path}:{lineno}: expected {len(header)} columns, got {len(cells)}")
    vals = []
    for name, c in zip(header, cells):
        if c == "" and name in optional:
            vals.append(math.nan)
            continue
        try:
            v = float(c)
        except ValueError:
            raise error(f"{path}:{lineno}: {name} must be a number, got {c!r}") from None
        if not math.isfinite(v):
            raise error(f"{path}:{lineno}: {name} must be finite, got {c!r}")
        vals.append(v)
    return vals
