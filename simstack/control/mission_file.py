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
from pathlib import Path
from typing import Callable, Collection, Mapping

from simstack.control.behavior_args import BEHAVIORS, ma_file_name, units_compatible
# the data model, the line grammar and the .ma parser live in their own modules; re-exported here
# (autoexec imports _assignment, _err, _resolve_sensor and _strip from this module)
from simstack.control.mission_lines import (_BLOCK_RE, _assignment, _check_arg, _check_value,  # noqa: F401
                                            _err, _number, _one_of, _strip)
from simstack.control.mission_ma import _Beh, _check_blocks, _check_row, _ddmm_ok, _parse_ma  # noqa: F401
from simstack.control.mission_model import ArgValue, BehaviorSpec, Mission, MissionFileError, SensorSetting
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


# ----------------------------------------------------------------------------
# Parsing
# ----------------------------------------------------------------------------

#: ``read_ma(file_name, mi_label, mi_line, behavior) -> (label, text)``; raises MissionFileError if absent.
MaReader = Callable[[str, str, int, str], tuple[str, str]]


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
    """Parse a .mi (``label``) and, through ``read_ma``, the .ma files it loads, into a :class:`Mission`.

    In three steps, as the glider reads a mission: the .mi's lines, then each ``args_from_file``'s
    .ma over its behaviour, then every behaviour's arguments resolved against the schema.
    """
    notes: list[str] = []
    sensors, behs, pending_ma = _read_mi_lines(text, label, known_sensors, notes)
    files: list[str] = [label]
    for b, n, lineno in pending_ma:
        fname = ma_file_name(b.name, n)
        ma_label, ma_text = read_ma(fname, label, lineno, b.name)
        _parse_ma(ma_text, ma_label, b)
        b.files.append(ma_label)
        files.append(ma_label)
    out = [_behavior_spec(i, b, notes) for i, b in enumerate(behs)]
    return Mission(path, name, sensors, out, tuple(dict.fromkeys(files)), tuple(notes))


def _read_mi_lines(text: str, label: str, known_sensors: Collection[str] | None, notes: list[str]
                   ) -> tuple[dict[str, SensorSetting], list[_Beh], list[tuple[_Beh, int, int]]]:
    """The .mi's ``sensor:``, ``behavior:`` and ``b_arg:`` lines -> (sensors, behaviours, pending .ma loads).

    A pending load is (behaviour, N of ``args_from_file``, line). Notes (a sensor set twice) go to ``notes``.
    """
    sensors: dict[str, SensorSetting] = {}
    behs: list[_Beh] = []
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
    return sensors, behs, pending_ma


def _behavior_spec(i: int, b: _Beh, notes: list[str]) -> BehaviorSpec:
    """Behaviour ``b`` (``i``-th in the mission) with every schema argument: .ma over .mi over default.

    An .mi argument the .ma overrides is noted in ``notes``; the data blocks are checked against their counts.
    """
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
    return BehaviorSpec(b.name, i, args, dict(b.blocks), b.file, b.line, tuple(b.files), dict(b.first_row_lines))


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
