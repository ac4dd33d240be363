"""Teledyne Slocum mission files (``.mi`` + ``.ma``): parser and data model.

A mission is a ``.mi`` file of ``sensor:`` settings and ``behavior:`` sections
with ``b_arg: name(unit) value`` lines; a behaviour may load more arguments, and
data blocks such as ``<start:waypoints>``, from a ``.ma`` file with
``b_arg: args_from_file(enum) N``. On a glider the .mi lives in ``missions/``
and the .ma in the sibling ``mafiles/``; the file is
``mafiles/<first 6 letters of the behaviour><N, 2 digits>.ma``.

Rules (what the glider does, and where simstack is stricter on purpose):

* ``#`` starts a comment anywhere on a line; blank lines, leading blanks and
  tabs are ignored. Behaviour names and ``behavior_name=`` compare
  case-insensitively (``behavior_name=Goto_list`` loads ``goto_list``).
* Behaviour order is priority: the first behaviour in the file is the highest.
* Precedence of one argument: masterdata default < ``.mi`` b_arg < ``.ma``
  b_arg. The .ma values are loaded over the .mi's, wherever the
  ``args_from_file`` line sits in the behaviour; ``.mi`` arguments the .ma does
  not set (comet's ``start_when`` of its surface behaviours) stay in force.
  Each override is noted in :attr:`Mission.notes`.
* Everything unknown is an error naming file and line: behaviour, argument,
  block, a unit from another family than the schema's, a value that is not a
  finite number or breaks the argument's range, a ``.ma`` that is missing.
  A b_arg simstack does not fly but public missions give that behaviour
  (:func:`simstack.control.vocabulary.behavior_args_seen`) is accepted with
  its unit checked, and kept. Names of behaviours, b_args and sensors
  compare case-insensitively (canonical: lower case). ``sensor:`` names are
  checked only against ``known_sensors`` when given (a mapping name -> unit
  also checks the unit; :func:`simstack.control.vocabulary.sensor_vocabulary`
  is every sensor a real glider knows), with "did you mean" for a near miss.
* ``num_waypoints`` (``num_headings``) larger than the rows of the block is an
  error; smaller, the glider reads the first ``num_waypoints`` rows (NOC's
  generated files keep spare rows). goto_list also takes MIT-LL's inline
  ``wpt_x_N`` / ``wpt_y_N`` / ``wpt_units_N`` b_args instead of a block.
* ``.ma`` files are found in ``mafiles/`` beside ``missions/`` (or inside it),
  the folder and file names in any case (``MAFILES/GOTO_L10.MA``).
* Files: only the .mi named and the .ma files its ``args_from_file`` lines
  name are opened; ``N`` must be an integer 0..99, so no path can be formed.

:func:`parse_mission_text` parses a mission handed over as text (the network
service), never touching the file system.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Collection, Mapping

import numpy as np

from simstack.control.behavior_args import (
    BEHAVIORS,
    BLOCKS,
    ArgSpec,
    ma_file_name,
    unit_family,
    units_compatible,
)
from simstack.geo import ddmm_to_deg
from simstack.control.vocabulary import behavior_args_seen
from simstack.textio import split_lines

__all__ = [
    "ArgValue",
    "BehaviorSpec",
    "Mission",
    "MissionFileError",
    "SensorSetting",
    "load_mission",
    "parse_mission_text",
]


class MissionFileError(ValueError):
    """A mission that cannot be used. The message is ``FILE:LINE: expected ..., found ...``."""


# ----------------------------------------------------------------------------
# Data model
# ----------------------------------------------------------------------------


@dataclass(frozen=True)
class SensorSetting:
    """``sensor: name(unit) value`` -- a sensor the mission sets at its start."""

    name: str
    unit: str
    value: float
    file: str
    line: int


@dataclass(frozen=True)
class ArgValue:
    """One behaviour argument: its value and where it came from.

    ``given`` is False for a schema default (then ``file`` is None, ``line`` 0).
    ``unit`` is the unit as written (or the schema's for a default).
    """

    value: float
    unit: str
    file: str | None
    line: int
    given: bool = True

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line}" if self.given else "default"


@dataclass(frozen=True)
class BehaviorSpec:
    """One ``behavior:`` section, with every schema argument filled in.

    ``index`` is its position in the mission (0 = first = highest priority).
    ``blocks`` maps a block name (``waypoints``, ``headings``) to its rows.
    ``source_files`` are the files it was read from (.mi, then its .ma).
    """

    name: str
    index: int
    args: dict[str, ArgValue]
    blocks: dict[str, list[tuple[float, ...]]]
    file: str
    line: int
    source_files: tuple[str, ...]

    def __getitem__(self, arg: str) -> float:
        """The argument's value: ``beh["d_target_depth"]``."""
        return self.args[arg].value

    def waypoints_lonlat_deg(self) -> np.ndarray:
        """The ``waypoints`` block as (N, 2) decimal degrees (lon, lat)."""
        rows = self.blocks.get("waypoints", [])
        if not rows:
            return np.zeros((0, 2))
        return np.asarray(ddmm_to_deg(np.asarray(rows, dtype=float)), dtype=float).reshape(-1, 2)


@dataclass(frozen=True)
class Mission:
    """A parsed mission: sensor settings and behaviours in priority order.

    ``notes`` lists what a pilot may want to know but is not an error
    (an .mi argument overridden by the .ma, a sensor set twice).
    """

    path: str
    name: str
    sensors: dict[str, SensorSetting]
    behaviors: list[BehaviorSpec]
    source_files: tuple[str, ...]
    notes: tuple[str, ...] = field(default=())

    def find(self, name: str) -> list[BehaviorSpec]:
        """All behaviours called ``name``, in priority order."""
        return [b for b in self.behaviors if b.name == name]


# ----------------------------------------------------------------------------
# Line grammar
# ----------------------------------------------------------------------------

_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_UNIT = r"[A-Za-z%/^0-9_.\-]+"
_ASSIGN_RE = re.compile(rf"^({_NAME})\s*\(\s*([^)]*?)\s*\)\s+(\S+)$")
_UNIT_RE = re.compile(rf"^{_UNIT}$")
_BLOCK_RE = re.compile(r"^<\s*(start|end)\s*:\s*([A-Za-z_0-9]*)\s*>$", re.IGNORECASE)
_BEHNAME_RE = re.compile(r"^behavior_name\s*=\s*(\S*)\s*$", re.IGNORECASE)


def _strip(raw: str) -> str:
    return raw.split("#", 1)[0].strip()


def _err(label: str, line: int, msg: str) -> MissionFileError:
    return MissionFileError(f"{label}:{line}: {msg}" if line else f"{label}: {msg}")


def _number(label: str, line: int, text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise _err(label, line, f"{what}: expected a number, found {text!r}") from None
    if not math.isfinite(v):
        raise _err(label, line, f"{what}: expected a finite number, found {text!r}")
    return v


def _assignment(label: str, line: int, body: str, keyword: str) -> tuple[str, str, float]:
    """``name(unit) value`` after ``keyword:`` -> (name, unit, value)."""
    m = _ASSIGN_RE.match(body)
    if not m:
        raise _err(label, line, f"expected '{keyword}: name(unit) value', found {keyword}: {body!r}")
    name, unit, value = m.groups()
    if not _UNIT_RE.match(unit):
        raise _err(label, line, f"{keyword} {name}: expected a unit like (m), (s), (enum) in the "
                                f"parentheses, found ({unit})")
    return name, unit, _number(label, line, value, f"{keyword} {name}")


# ----------------------------------------------------------------------------
# Parsing
# ----------------------------------------------------------------------------

#: ``read_ma(file_name, mi_label, mi_line, behavior) -> (label, text)``; raises MissionFileError if absent.
MaReader = Callable[[str, str, int, str], tuple[str, str]]


@dataclass
class _Beh:
    name: str
    file: str
    line: int
    args: dict[str, ArgValue] = field(default_factory=dict)
    ma_args: dict[str, ArgValue] = field(default_factory=dict)
    blocks: dict[str, list[tuple[float, ...]]] = field(default_factory=dict)
    block_lines: dict[str, int] = field(default_factory=dict)
    files: list[str] = field(default_factory=list)


def _one_of(name: str, known: Collection[str], what: str) -> str:
    """'a known WHAT (did you mean X?)' for a near miss, else the whole list."""
    close = difflib.get_close_matches(name.lower(), list(known), n=1, cutoff=0.75)
    if close:
        return f"a known {what} (did you mean {close[0]!r}?)"
    return f"a known {what} (one of {', '.join(sorted(known))})"


def _check_arg(beh: str, name: str, unit: str, value: float, label: str, line: int) -> None:
    schema = BEHAVIORS[beh]
    spec = schema.get(name)
    if spec is None:
        seen = behavior_args_seen().get(beh, {})
        if name in seen:  # a b_arg real missions give this behaviour, which simstack does not fly
            if not units_compatible(unit, seen[name]):
                raise _err(label, line, f"b_arg {name} of {beh}: expected unit ({seen[name]}), found ({unit})")
            return
        raise _err(label, line, f"behavior {beh}: expected {_one_of(name, [*schema, *seen], 'b_arg')}, "
                                f"found unknown b_arg {name!r}")
    if not units_compatible(unit, spec.unit):
        accepted = ", ".join(sorted(unit_family(spec.unit)))
        raise _err(label, line, f"b_arg {name} of {beh}: expected unit ({spec.unit}) "
                                f"(accepted: {accepted}), found ({unit})")
    _check_value(spec, beh, name, value, label, line)


def _check_value(spec: ArgSpec, beh: str, name: str, value: float, label: str, line: int) -> None:
    if (spec.integer or spec.choices is not None) and value != int(value):
        raise _err(label, line, f"b_arg {name} of {beh}: expected a whole number, found {value:g}")
    if spec.choices is not None and int(value) not in spec.choices:
        raise _err(label, line, f"b_arg {name} of {beh}: expected one of "
                                f"{sorted(spec.choices)}, found {value:g}")
    if spec.minimum is not None and value < spec.minimum:
        raise _err(label, line, f"b_arg {name} of {beh}: expected >= {spec.minimum:g}, found {value:g}")


def _resolve_sensor(known: Collection[str] | None, name: str, label: str, line: int) -> str:
    """The canonical (lower-case) name of sensor ``name``, matched case-insensitively as the glider does.

    An unknown name is an error with the closest known one ("did you mean").
    """
    low = name.lower()
    if known is None or low in known or name in known:
        return low if (known is None or low in known) else name
    lower = {str(k).lower(): k for k in known}
    if low in lower:
        return lower[low]
    suggest = getattr(known, "suggest", None)
    close = suggest(name) if suggest else next(iter(difflib.get_close_matches(low, list(lower), n=1, cutoff=0.7)), None)
    hint = f" (did you mean {close!r}?)" if close else ""
    raise _err(label, line, f"sensor: expected a sensor the glider knows, found unknown sensor {name!r}{hint}")


def _sensor_unit(known: Collection[str] | None, name: str) -> str | None:
    """The unit the sensor table gives ``name`` (a str value, or a value's ``.unit``), if any."""
    if not isinstance(known, Mapping):
        return None
    v = known[name]
    u = v if isinstance(v, str) else getattr(v, "unit", None)
    return u if isinstance(u, str) else None


def _parse_mi(text: str, label: str, read_ma: MaReader, known_sensors: Collection[str] | None,
              path: str, name: str) -> Mission:
    sensors: dict[str, SensorSetting] = {}
    behs: list[_Beh] = []
    notes: list[str] = []
    files: list[str] = [label]
    pending_ma: list[tuple[_Beh, int, int]] = []  # (behaviour, N, line)
    for lineno, raw in enumerate(split_lines(text), start=1):
        s = _strip(raw)
        if not s:
            continue
        key, sep, body = s.partition(":")
        key = key.strip().lower()
        body = body.strip()
        if sep and key == "sensor":
            sname, unit, value = _assignment(label, lineno, body, "sensor")
            sname = _resolve_sensor(known_sensors, sname, label, lineno)
            want = _sensor_unit(known_sensors, sname)
            if want is not None and not units_compatible(unit, want):
                raise _err(label, lineno, f"sensor {sname}: expected unit ({want}), found ({unit})")
            if sname in sensors:
                prev = sensors[sname]
                notes.append(f"{label}:{lineno}: sensor {sname} set again "
                             f"(was {prev.value:g} at line {prev.line}); the last setting applies")
            sensors[sname] = SensorSetting(sname, unit, value, label, lineno)
        elif sep and key == "behavior":
            parts = body.split()
            if len(parts) != 1:
                raise _err(label, lineno, f"expected 'behavior: NAME', found {s!r}")
            bname = parts[0].lower()
            if bname not in BEHAVIORS:
                raise _err(label, lineno, f"expected {_one_of(bname, BEHAVIORS, 'behavior')}, "
                                          f"found unknown behavior {parts[0]!r}")
            behs.append(_Beh(bname, label, lineno, files=[label]))
        elif sep and key == "b_arg":
            if not behs:
                raise _err(label, lineno, f"expected 'behavior: NAME' before the first b_arg, found {s!r}")
            b = behs[-1]
            aname, unit, value = _assignment(label, lineno, body, "b_arg")
            aname = aname.lower()
            _check_arg(b.name, aname, unit, value, label, lineno)
            if aname in b.args:
                raise _err(label, lineno, f"b_arg {aname} of {b.name}: expected each b_arg once per "
                                          f"behavior, found it again (first at line {b.args[aname].line})")
            b.args[aname] = ArgValue(value, unit, label, lineno)
            if aname == "args_from_file" and value >= 0:
                if value > 99:
                    raise _err(label, lineno, f"args_from_file of {b.name}: expected -1 or 0..99 "
                                              f"(8.3 file names), found {value:g}")
                pending_ma.append((b, int(value), lineno))
        elif _BLOCK_RE.match(s):
            raise _err(label, lineno, f"expected sensor:, behavior: or b_arg: lines in a .mi file "
                                      f"(blocks belong in a .ma file), found {s!r}")
        else:
            raise _err(label, lineno, f"expected 'sensor:', 'behavior:' or 'b_arg:', found {s!r}")

    if not behs and not sensors:  # an empty file would otherwise "fly" nothing until max hours
        # (a mission of sensor: lines only, like Teledyne's ctdon.mi, is legal: it sets them and completes)
        last = len(split_lines(text))
        raise _err(label, max(last, 1), "expected at least one 'behavior: NAME' or 'sensor:' line, found none "
                                        f"({'an empty file' if not text.strip() else 'only comments'})")
    for b, n, lineno in pending_ma:
        fname = ma_file_name(b.name, n)
        ma_label, ma_text = read_ma(fname, label, lineno, b.name)
        _parse_ma(ma_text, ma_label, b)
        b.files.append(ma_label)
        files.append(ma_label)

    out: list[BehaviorSpec] = []
    for i, b in enumerate(behs):
        args: dict[str, ArgValue] = {}
        for aname, spec in BEHAVIORS[b.name].items():
            if aname in b.ma_args:
                if aname in b.args:
                    notes.append(f"{b.ma_args[aname].where}: {b.name} {aname} = "
                                 f"{b.ma_args[aname].value:g} overrides {b.args[aname].value:g} "
                                 f"at {b.args[aname].where}")
                args[aname] = b.ma_args[aname]
            elif aname in b.args:
                args[aname] = b.args[aname]
            else:
                args[aname] = ArgValue(spec.default, spec.unit, None, 0, given=False)
        # b_args real missions give that simstack does not fly: kept (reported), .ma over .mi as above
        for aname, v in {**b.args, **b.ma_args}.items():
            if aname not in args:
                args[aname] = v
        _check_blocks(b, args)
        out.append(BehaviorSpec(b.name, i, args, dict(b.blocks), b.file, b.line, tuple(b.files)))
    return Mission(path, name, sensors, out, tuple(dict.fromkeys(files)), tuple(notes))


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


# ----------------------------------------------------------------------------
# Entry points
# ----------------------------------------------------------------------------


def _read_text(p: Path) -> str:
    data = p.read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")  # old DOS-era files: every byte is a character


def _mafile_dirs(mi_dir: Path) -> list[Path]:
    """``mafiles`` folders beside ``missions/`` then inside it, in any case (``Mafiles``, ``MAFILES``)."""
    out = []
    for base in (mi_dir.parent, mi_dir):
        exact = base / "mafiles"
        out.append(exact)
        try:
            out += sorted(d for d in base.iterdir() if d.name.lower() == "mafiles" and d.name != "mafiles"
                          and d.is_dir())
        except OSError:
            pass
    return out


def _named(d: Path, fname: str) -> list[Path]:
    """``fname`` in folder ``d``: as written, upper case (8.3 from a dockserver), any other case."""
    out = [d / fname, d / fname.upper()]
    try:
        out += sorted(p for p in d.iterdir() if p.name.lower() == fname and p not in out)
    except OSError:
        pass
    return out


def load_mission(path: str | Path, known_sensors: Collection[str] | None = None) -> Mission:
    """Parse the .mi at ``path`` and the .ma files it loads.

    ``known_sensors``: if given, every ``sensor:`` name must be in it; if it
    is a mapping name -> unit (or -> an object with ``.unit``, such as
    ``simstack.control.sensors.SENSORS``), the unit must match too.

    .ma files are looked up in ``<mi dir>/../mafiles/`` (the glider's layout),
    then ``<mi dir>/mafiles/``; the name is lower case as written by the
    glider, or upper case as a dockserver may store it.
    """
    p = Path(path)
    label = str(p)
    try:
        text = _read_text(p)
    except OSError as e:
        raise MissionFileError(f"{label}: cannot read the mission file: {e.strerror or e}") from None
    mi_dir = p.absolute().parent  # absolute: Path('x.mi').parent.parent would be '.' again

    def read_ma(fname: str, mi_label: str, lineno: int, beh: str) -> tuple[str, str]:
        tried = []
        for d in _mafile_dirs(mi_dir):
            for cand in _named(d, fname):
                tried.append(str(cand))
                if cand.is_file():
                    try:
                        return str(cand), _read_text(cand)
                    except OSError as e:
                        raise _err(mi_label, lineno, f"args_from_file of {beh}: cannot read "
                                                     f"{cand}: {e.strerror or e}") from None
        where = mi_dir.parent / "mafiles" / fname
        raise _err(mi_label, lineno, f"args_from_file of {beh}: expected the file {where} "
                                     f"(or {fname.upper()}, or in {mi_dir / 'mafiles'}), found no such file")

    return _parse_mi(text, label, read_ma, known_sensors, label, p.stem)


#: Largest mission :func:`parse_mission_text` accepts (comet's whole tree is ~9 kB).
MAX_TEXT_CHARS = 2_000_000


def parse_mission_text(text: str, mafiles: Mapping[str, str], name: str = "mission",
                       known_sensors: Collection[str] | None = None,
                       max_chars: int = MAX_TEXT_CHARS) -> Mission:
    """Parse a mission given as text: ``mafiles`` maps .ma file names to their text.

    No file is opened. Names in ``mafiles`` compare case-insensitively and may
    carry a ``mafiles/`` prefix; errors are labelled ``NAME.mi`` and
    ``mafiles/<file>.ma``. Text beyond ``max_chars`` in all is refused (the
    service takes missions from the network).
    """
    total = len(text) + sum(len(v) for v in mafiles.values())
    if total > max_chars:
        raise MissionFileError(f"{name}: expected a mission of at most {max_chars} characters "
                               f"(.mi and .ma together), found {total}")
    table: dict[str, str] = {}
    for k, v in mafiles.items():
        key = str(k).replace("\\", "/").lower()
        if key.startswith("mafiles/"):
            key = key[len("mafiles/"):]
        if "/" in key:
            raise MissionFileError(f"mafiles: expected plain .ma file names, found {k!r}")
        table[key] = v
    label = name if name.lower().endswith(".mi") else f"{name}.mi"

    def read_ma(fname: str, mi_label: str, lineno: int, beh: str) -> tuple[str, str]:
        if fname not in table:
            raise _err(mi_label, lineno, f"args_from_file of {beh}: expected a file {fname} among the "
                                         f"mafiles sent ({', '.join(sorted(table)) or 'none'}), found none")
        return f"mafiles/{fname}", table[fname]

    return _parse_mi(text, label, read_ma, known_sensors, label, Path(label).stem)
