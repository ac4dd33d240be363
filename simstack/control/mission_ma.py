""".ma files: the b_args and data blocks (``<start:waypoints>``) one behaviour loads.

Why a module of its own: a .ma has its own grammar (a ``behavior_name=`` header,
``<start:...>`` / ``<end:...>`` blocks of numeric rows) and its own checks (DDMM
waypoints, increasing heading times, row counts against ``num_waypoints``);
:mod:`simstack.control.mission_file` reads the .mi and hands each ``args_from_file``
here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from simstack.control.behavior_args import BLOCKS
from simstack.control.mission_lines import _BEHNAME_RE, _BLOCK_RE, _assignment, _check_arg, _err, _number, _strip
from simstack.control.mission_model import ArgValue, MissionFileError
from simstack.textio import split_lines


@dataclass
class _Beh:
    name: str
    file: str
    line: int
    args: dict[str, ArgValue] = field(default_factory=dict)
    ma_args: dict[str, ArgValue] = field(default_factory=dict)
    blocks: dict[str, list[tuple[float, ...]]] = field(default_factory=dict)
    block_lines: dict[str, int] = field(default_factory=dict)
    first_row_lines: dict[str, int] = field(default_factory=dict)  # block -> line of its first row
    files: list[str] = field(default_factory=list)


def _parse_ma(text: str, label: str, b: _Beh) -> None:
    """Read one .ma into behaviour ``b`` (its own b_args and blocks)."""
    header_seen = False
    block: str | None = None
    block_start = 0
    block_specs = BLOCKS.get(b.name, {})
    lineno = 0
    for lineno, raw in enumerate(split_lines(text), start=1):
        s = _strip(raw)
        if not s:
            continue
        if not header_seen:
            m = _BEHNAME_RE.match(s)
            if not m:
                raise _err(label, lineno, f"expected 'behavior_name={b.name}' as the first line, found {s!r}")
            if m.group(1).lower() != b.name:
                raise _err(label, lineno, f"expected behavior_name={b.name} (this file is loaded by "
                                          f"{b.name} at {b.file}:{b.line}), found behavior_name={m.group(1)}")
            header_seen = True
            continue
        bm = _BLOCK_RE.match(s)
        if bm:
            kind, bname = bm.group(1).lower(), bm.group(2).lower()
            if kind == "start":
                if block is not None:
                    raise _err(label, lineno, f"expected <end:{block}> (block opened at line {block_start}) "
                                              f"before a new block, found {s!r}")
                if bname != "b_arg" and bname not in block_specs:
                    known = ", ".join(["b_arg", *block_specs])
                    raise _err(label, lineno, f"expected a block of {b.name} ({known}), "
                                              f"found unknown block <start:{bm.group(2)}>")
                if bname in b.block_lines or (bname == "b_arg" and "b_arg" in b.block_lines):
                    raise _err(label, lineno, f"expected one <start:{bname}> block, found a second "
                                              f"(first at line {b.block_lines[bname]})")
                block, block_start = bname, lineno
                b.block_lines[bname] = lineno
                if bname != "b_arg":
                    b.blocks[bname] = []
            else:
                if block is None or bname != block:
                    opened = f"<start:{block}> at line {block_start}" if block else "no open block"
                    raise _err(label, lineno, f"expected a matching <end:...> for {opened}, found {s!r}")
                block = None
            continue
        key, sep, body = s.partition(":")
        if sep and key.strip().lower() == "b_arg":
            if block != "b_arg":
                raise _err(label, lineno, f"expected b_arg lines inside <start:b_arg> ... <end:b_arg>, found {s!r}")
            aname, unit, value = _assignment(label, lineno, body.strip(), "b_arg")
            aname = aname.lower()
            if aname == "args_from_file":
                raise _err(label, lineno, f"expected b_args of {b.name}, found args_from_file inside a .ma file")
            _check_arg(b.name, aname, unit, value, label, lineno)
            if aname in b.ma_args:
                raise _err(label, lineno, f"b_arg {aname} of {b.name}: expected each b_arg once per "
                                          f"file, found it again (first at line {b.ma_args[aname].line})")
            b.ma_args[aname] = ArgValue(value, unit, label, lineno)
            continue
        if block is not None and block != "b_arg":
            spec = block_specs[block]
            cells = s.split()
            if len(cells) != len(spec.columns):
                raise _err(label, lineno, f"<{block}> row: expected {len(spec.columns)} numbers "
                                          f"({' '.join(spec.columns)}), found {s!r}")
            row = tuple(_number(label, lineno, c, f"<{block}> {col}") for c, col in zip(cells, spec.columns))
            _check_row(block, row, label, lineno)
            b.blocks[block].append(row)
            b.first_row_lines.setdefault(block, lineno)
            continue
        raise _err(label, lineno, f"expected b_arg: lines or <start:...>/<end:...> markers, found {s!r}")
    if not header_seen:
        raise _err(label, max(lineno, 1), f"expected 'behavior_name={b.name}', found an empty file")
    if block is not None:
        raise _err(label, block_start, f"<start:{block}> is never closed: expected <end:{block}> "
                                       f"before the end of the file")


def _ddmm_ok(v: float, max_deg: int) -> str | None:
    a = abs(v)
    deg = math.floor(a / 100.0)
    minutes = a - deg * 100.0
    if minutes >= 60.0:
        return f"minutes {minutes:.4g} >= 60"
    if deg + minutes / 60.0 > max_deg:
        return f"more than {max_deg} degrees"
    return None


def _check_row(block: str, row: tuple[float, ...], label: str, lineno: int) -> None:
    if block == "waypoints":
        for v, what, lim in ((row[0], "longitude", 180), (row[1], "latitude", 90)):
            bad = _ddmm_ok(v, lim)
            if bad:
                raise _err(label, lineno, f"waypoint {what}: expected DDMM.mmm within +-{lim} deg with "
                                          f"minutes < 60, found {v:g} ({bad})")
        if abs(row[1]) >= 9000.0:  # the local mission frame has no east at a pole
            raise _err(label, lineno, f"waypoint latitude: expected DDMM.mmm below 90 deg, found {row[1]:g}")
    elif block == "headings":
        t, h = row
        if t < 0:
            raise _err(label, lineno, f"<headings> t_s: expected >= 0 s, found {t:g}")
        if not 0.0 <= h < 360.0:
            raise _err(label, lineno, f"<headings> heading_deg: expected 0 <= heading < 360, found {h:g}")


def _check_blocks(b: _Beh, args: dict[str, ArgValue]) -> None:
    for bname, spec in BLOCKS.get(b.name, {}).items():
        rows = b.blocks.get(bname)
        count = args[spec.count_arg]
        label = b.files[-1]
        if not rows and bname == "waypoints" and "wpt_x_0" in args:
            continue  # waypoints given inline as wpt_x_N / wpt_y_N / wpt_units_N b_args (MIT-LL's form)
        if not rows:
            where = f"{label}:{b.block_lines[bname]}" if bname in b.block_lines else f"{b.file}:{b.line}"
            raise MissionFileError(f"{where}: behavior {b.name}: expected a <start:{bname}> block with at "
                                   f"least one row (in the .ma its args_from_file loads), found "
                                   f"{'an empty block' if rows is not None else 'none'}")
        if count.given and 0 < int(count.value) < len(rows):
            # the glider reads the first num_waypoints rows (NOC's generated files keep more)
            del rows[int(count.value):]
        elif count.given and int(count.value) != len(rows):
            raise _err(count.file or label, count.line,
                       f"{spec.count_arg} of {b.name}: expected it to equal the {len(rows)} rows of "
                       f"<start:{bname}> (line {b.block_lines[bname]}), found {count.value:g}")
        if not count.given:
            args[spec.count_arg] = ArgValue(float(len(rows)), count.unit, label, b.block_lines[bname], given=True)
        if bname == "headings":
            t = [r[0] for r in rows]
            for k in range(1, len(t)):
                if t[k] <= t[k - 1]:
                    raise _err(label, b.block_lines[bname],
                               f"<headings>: expected strictly increasing t_s, found {t[k]:g} after {t[k - 1]:g}")
