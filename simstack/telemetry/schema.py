"""What a run publishes and logs: key expressions, JSON schemas, fast encoders.

One definition serves Zenoh and MCAP alike: the bytes a subscriber receives on
``simstack/<glider>/state`` are the bytes stored in the MCAP ``state`` channel,
so a replay can republish them unchanged. ``docs/telemetry.md`` documents the
same tables for people; :func:`state_schema` generates the machine form.

Encoding every cycle must be cheap (the simulator flies ~15 000 cycles per wall
second), so a cycle is not encoded with ``json.dumps`` of a dict but with one
precomputed ``%``-template per state layout (:class:`StateEncoder`): the
numbers go in with ``repr`` (shortest round-trip form, valid JSON for finite
floats), non-finite numbers become ``null`` on a slower path.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from simstack.cycle_schema import CYCLE_FIELDS

#: Prefix of every key expression simstack publishes.
KEY_ROOT = "simstack"

#: Glider names become one key-expression chunk and one MCAP topic part.
_GLIDER_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_\-]{0,63}$")


def check_glider_name(name: str) -> str:
    """Return ``name`` if it is usable as a key chunk, else raise ValueError naming it."""
    if not isinstance(name, str) or not _GLIDER_NAME.match(name):
        raise ValueError(
            f"glider name {name!r}: use 1-64 letters, digits, '_' or '-' (starting with a letter or digit)"
        )
    return name


def glider_name(glider: str | None, mission: str | None) -> str:
    """The glider's name in keys and topics: ``glider`` if given (checked), else the mission file's stem
    made usable (a pilot's ``nsb3.mi`` flies as ``nsb3``), else ``glider``."""
    if glider:
        return check_glider_name(glider)
    stem = Path(str(mission or "glider")).stem or "glider"
    return check_glider_name(re.sub(r"[^A-Za-z0-9_\-]", "_", stem)[:64].lstrip("_-") or "glider")


def state_key(glider: str) -> str:
    """Every cycle's state (JSON, :func:`state_schema`)."""
    return f"{KEY_ROOT}/{glider}/state"


def event_key(glider: str) -> str:
    """Behaviour change, waypoint reached, surfacing, GPS fix, abort, mission end (JSON, :data:`EVENT_SCHEMA`)."""
    return f"{KEY_ROOT}/{glider}/event"


def fix_key(glider: str, which: str) -> str:
    """``which`` = ``true`` (simulation truth) or ``dr`` (the glider's dead reckoning): foxglove.LocationFix JSON."""
    if which not in ("true", "dr"):
        raise ValueError(f"fix track {which!r}: expected 'true' or 'dr'")
    return f"{KEY_ROOT}/{glider}/fix/{which}"


def alive_key(glider: str) -> str:
    """Liveliness token held while the glider's run is flying."""
    return f"{KEY_ROOT}/{glider}/alive"


def glider_keys(glider: str) -> tuple[str, str, str, str]:
    """The data key expressions of one glider, in the order channels are registered."""
    return (state_key(glider), event_key(glider), fix_key(glider, "true"), fix_key(glider, "dr"))


#: How numbers are written: 12 significant digits (positions to 0.1 mm even in
#: DDMM.mmm or 100 km of LMC, angles to 1e-11 rad) -- 2.5x cheaper than the
#: shortest round-trip ``repr``, which the per-cycle budget cannot afford;
#: times (``t_s``, ``m_present_time``) get 13 (1 ms of a 1970 epoch time).
NUMBER_FMT = "%.12g"
TIME_FMT = "%.13g"

#: Attachment on samples republished by ``simstack replay`` (live samples carry none);
#: the payload bytes are the logged ones, unchanged.
REPLAY_ATTACHMENT = b"simstack-replay=1"


@dataclass(frozen=True)
class Field:
    """One published state field: glider sensor name, JSON type, unit, meaning."""

    name: str
    json_type: str  # "number", "integer" or "string"
    unit: str
    doc: str


#: The state payload, in payload order after ``glider``, ``cycle``, ``t_s``: derived from the one
#: per-cycle schema (:data:`simstack.cycle_schema.CYCLE_FIELDS`, its published fields).
#: Names are the glider's own (``m_`` measured, ``c_`` commanded, ``x_`` derived)
#: and the simulation-only truth ``xs_`` which no flight code may read.
STATE_FIELDS: tuple[Field, ...] = tuple(Field(f.name, f.json_type, f.unit_doc, f.doc)
                                        for f in CYCLE_FIELDS if f.published)

FIELD_NAMES: tuple[str, ...] = tuple(f.name for f in STATE_FIELDS)
NUMERIC_FIELDS: tuple[str, ...] = tuple(f.name for f in STATE_FIELDS if f.json_type != "string")
STRING_FIELDS: tuple[str, ...] = tuple(f.name for f in STATE_FIELDS if f.json_type == "string")

#: Event kinds the runner reports (``on_event``); others are published as they come.
EVENT_KINDS = ("behavior", "waypoint", "surfacing", "gps_fix", "dive", "inflection", "abort", "mission_end")


def state_schema() -> dict[str, Any]:
    """JSON schema (draft 2020-12) of a ``state`` payload; units in each description."""
    props: dict[str, Any] = {
        "glider": {"type": "string", "description": "glider (run) name, as in the key expression"},
        "cycle": {"type": "integer", "description": "cycle number from 0; a gap means samples were dropped"},
        "t_s": {"type": "number", "description": "simulation time, s since mission start"},
    }
    for f in STATE_FIELDS:
        kind = [f.json_type, "null"]
        unit = f" [{f.unit}]" if f.unit else ""
        props[f.name] = {"type": kind, "description": f"{f.doc}{unit}; null when the run does not provide it"}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "simstack.State",
        "description": "One flight-software cycle of a simulated Slocum glider: measured, commanded and true state.",
        "type": "object",
        "properties": props,
        "required": ["glider", "cycle", "t_s", *FIELD_NAMES],
        "additionalProperties": False,
    }


EVENT_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "simstack.Event",
    "description": "Something that happened during a run: behaviour change, waypoint reached, surfacing, ...",
    "type": "object",
    "properties": {
        "glider": {"type": "string"},
        "t_s": {"type": "number", "description": "simulation time, s since mission start"},
        "m_present_time": {"type": ["number", "null"], "description": "simulation clock, s since 1970 UTC"},
        "kind": {"type": "string", "description": "one of " + ", ".join(EVENT_KINDS)},
        "detail": {"type": "object", "description": "kind-specific fields (behaviour name, waypoint index, reason, ...)"},
    },
    "required": ["glider", "t_s", "m_present_time", "kind", "detail"],
}

#: foxglove.LocationFix (JSON encoding) as the Foxglove map panel expects it:
#: the fields and types of the published foxglove schema, required ones first.
LOCATION_FIX_SCHEMA: dict[str, Any] = {
    "title": "foxglove.LocationFix",
    "description": "A position fix (here: the glider's true or dead-reckoned position)",
    "type": "object",
    "properties": {
        "timestamp": {
            "type": "object",
            "title": "time",
            "properties": {
                "sec": {"type": "integer", "minimum": 0},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
            },
        },
        "frame_id": {"type": "string"},
        "latitude": {"type": "number", "description": "degrees"},
        "longitude": {"type": "number", "description": "degrees"},
        "altitude": {"type": "number", "description": "m (here: minus the depth)"},
        "position_covariance": {"type": "array", "items": {"type": "number"}, "minItems": 9, "maxItems": 9},
        "position_covariance_type": {"type": "integer", "description": "0 unknown, 1 approximated, 2 diagonal known, 3 known"},
        "color": {
            "type": "object",
            "properties": {k: {"type": "number"} for k in "rgba"},
            "description": "colour of the track on the map",
        },
    },
    "required": [
        "timestamp", "frame_id", "latitude", "longitude", "altitude",
        "position_covariance", "position_covariance_type",
    ],
}

_FIX_COLOR = {"true": '{"r":0.85,"g":0.1,"b":0.1,"a":1}', "dr": '{"r":0.1,"g":0.3,"b":0.9,"a":1}'}


def _json_str(s: Any) -> str:
    return json.dumps(s if isinstance(s, str) else ("" if s is None else str(s)))


def _num(x: float) -> str:
    return repr(float(x)) if math.isfinite(x) else "null"


class StateEncoder:
    """Turns one cycle's values into the ``state`` payload bytes.

    ``numeric`` names the numeric fields in the order the rows carry them
    (fields the run does not provide are absent and written as ``null``).
    The string fields (``x_behavior``) change rarely, so they are baked into
    the template whenever they change (:meth:`set_strings`): a cycle then
    costs one ``%`` format of ``(cycle, t_s, *row)``.

    The sidecar encodes whole batches with :meth:`encode_batch` (the same
    bytes): a number costs ~0.2 us to format, and about half of a glider's
    fields (ballast, battery position, waypoint, GPS, currents...) hold their
    value from one cycle to the next, so a batch formats each run of equal
    values once, column by column.
    """

    def __init__(self, glider: str, numeric: Sequence[str], strings: Sequence[str] = ()):
        self.glider = check_glider_name(glider)
        self.numeric = tuple(numeric)
        self.strings = tuple(strings)
        kinds = {f.name: f.json_type for f in STATE_FIELDS}
        unknown = [n for n in (*self.numeric, *self.strings) if n not in kinds]
        wrong = [n for n in self.numeric if kinds.get(n) == "string"] + [
            n for n in self.strings if kinds.get(n) not in (None, "string")
        ]
        if unknown or wrong:
            raise ValueError(f"not numeric/string state fields as declared: {unknown + wrong}")
        order = {n: i for i, n in enumerate(FIELD_NAMES)}
        present = sorted(self.numeric, key=order.__getitem__)
        #: position in the row of each numeric field in payload order
        self._perm = [self.numeric.index(n) for n in present]
        self._identity = self._perm == list(range(len(self._perm)))
        self._is_int = [kinds[n] == "integer" for n in present]
        self._fmts = [TIME_FMT if n == "m_present_time" else NUMBER_FMT for n in present]
        self._cache: dict[tuple[str, ...], tuple[str, str]] = {}
        # (fast text, slow text, string-field name or None): the slow text has %s
        # wherever the fast one formats a number, for rows with non-finite values
        self._parts: list[tuple[str, str, str | None]] = []
        text = f'{{"glider":{json.dumps(glider)},"cycle":%d,"t_s":{TIME_FMT}'
        slow = f'{{"glider":{json.dumps(glider)},"cycle":%s,"t_s":%s'
        for f in STATE_FIELDS:
            if f.name in self.numeric:
                fmt = "%d" if f.json_type == "integer" else (TIME_FMT if f.name == "m_present_time" else NUMBER_FMT)
                text += f',"{f.name}":{fmt}'
                slow += f',"{f.name}":%s'
            elif f.name in self.strings:
                self._parts.append((text + f',"{f.name}":', slow + f',"{f.name}":', f.name))
                text = slow = ""
            else:
                text += f',"{f.name}":null'
                slow += f',"{f.name}":null'
        self._parts.append((text + "}", slow + "}", None))
        # encode_batch's columns in payload order: (key text, format, row index) for a
        # number, (key text, None, string index) for a string field; the text of the
        # fields the run lacks ("null") goes with the key text of the next column
        self._cols: list[tuple[str, str | None, int]] = []
        lit = ""
        for f in STATE_FIELDS:
            if f.name in self.numeric:
                fmt = "%d" if f.json_type == "integer" else (TIME_FMT if f.name == "m_present_time" else NUMBER_FMT)
                self._cols.append((lit + f',"{f.name}":', fmt, self.numeric.index(f.name)))
                lit = ""
            elif f.name in self.strings:
                self._cols.append((lit + f',"{f.name}":', None, self.strings.index(f.name)))
                lit = ""
            else:
                lit += f',"{f.name}":null'
        self._tail = lit + "}"
        self._head = f'{{"glider":{json.dumps(glider)},"cycle":'
        self.set_strings([""] * len(self.strings))

    def set_strings(self, values: Sequence[Any]) -> None:
        """Bake the current string-field values (same order as ``strings``) into the template."""
        key = tuple("" if v is None else str(v) for v in values)
        self._strings_now = key
        hit = self._cache.get(key)
        if hit is None:
            lits = [json.dumps(v).replace("%", "%%") for v in key]
            fast = slow = ""
            i = 0
            for t_fast, t_slow, name in self._parts:
                lit = lits[i] if name else ""
                i += 1 if name else 0
                fast += t_fast + lit
                slow += t_slow + lit
            hit = self._cache[key] = (fast, slow)
        self._template, self._slow_template = hit

    def encode(self, cycle: int, t_s: float, row: Sequence[float], finite: bool | None = None) -> bytes:
        """``row``: the numeric values in ``numeric`` order. ``finite``: the caller already
        knows whether every value (and ``t_s``) is finite; None = check here."""
        if finite is None:
            finite = math.isfinite(t_s) and all(map(math.isfinite, row))
        if not finite:
            return self.encode_slow(cycle, t_s, row)
        args = row if self._identity else [row[i] for i in self._perm]
        return (self._template % (cycle, t_s, *args)).encode()

    def encode_batch(self, first_cycle: int, t_s: Any, rows: Any,
                     string_changes: Sequence[tuple[int, Sequence[Any]]] = ()) -> list[bytes]:
        """The payloads of cycles ``first_cycle, first_cycle + 1, ...``: the bytes of
        :meth:`encode` row by row (``null`` for non-finite numbers).

        ``t_s``: (n,) float array; ``rows``: (n, len(numeric)) float array in
        ``numeric`` order; ``string_changes``: (row, string values) where the
        string fields change (before the first, the values last set hold; the
        last ones stay set afterwards, as :meth:`set_strings` would).

        How: a number costs ~0.2 us to format, and about half of a glider's
        fields (ballast, battery position, waypoint, GPS, currents...) hold
        their value through a batch; those are formatted once, into a template
        for the batch, which then formats only the fields that change."""
        import numpy as np

        t = np.asarray(t_s, dtype=np.float64)
        vals = np.asarray(rows, dtype=np.float64)
        n = int(t.shape[0])
        if vals.shape != (n, len(self.numeric)):
            raise ValueError(f"rows: expected shape ({n}, {len(self.numeric)}), got {vals.shape}")
        # segments of equal string values (changes are rare: a behaviour switch)
        starts, values = [0], [self._strings_now]
        for r, v in string_changes:
            key = tuple("" if x is None else str(x) for x in v)
            if r <= 0:
                values[0] = key
            elif r < n and key != values[-1]:
                starts.append(int(r))
                values.append(key)
        out: list[bytes] = []
        for a, b, key in zip(starts, starts[1:] + [n], values):
            if key != self._strings_now:
                self.set_strings(key)
            if b > a:
                out.extend(self._encode_segment(first_cycle + a, t[a:b], vals[a:b]))
        return out

    def _encode_segment(self, first_cycle: int, t: Any, vals: Any) -> list[bytes]:
        """:meth:`encode_batch` for rows that share their string values (already set)."""
        import numpy as np

        n = int(t.shape[0])
        k = len(self.numeric)
        if n > 1 and k:
            const = (vals[1:] == vals[:-1]).all(axis=0).tolist()  # NaN never equals: not constant
        else:
            const = [True] * k
        head = self._head + "%d,\"t_s\":" + TIME_FMT
        parts = [head]
        varying: list[int] = []
        lits = iter([json.dumps(v).replace("%", "%%") for v in self._strings_now])
        for key_text, fmt, i in self._cols:
            if fmt is None:
                parts.append(key_text + next(lits))
            elif const[i]:
                x = float(vals[0, i])
                parts.append(key_text + ((fmt % x).replace("%", "%%") if math.isfinite(x) else "null"))
            else:
                parts.append(key_text + fmt)
                varying.append(i)
        parts.append(self._tail)
        template = "".join(parts)
        m = np.empty((n, 2 + len(varying)))
        m[:, 0] = np.arange(first_cycle, first_cycle + n)
        m[:, 1] = t
        if varying:
            m[:, 2:] = vals[:, varying]
        finite = np.isfinite(m)
        if bool(finite.all()):
            return [(template % tuple(r)).encode() for r in m.tolist()]
        ok = finite.all(axis=1).tolist()
        rows = vals.tolist()
        tl = t.tolist()
        return [(template % tuple(r)).encode() if f else self.encode_slow(first_cycle + j, tl[j], rows[j])
                for j, (r, f) in enumerate(zip(m.tolist(), ok))]

    def encode_slow(self, cycle: int, t_s: float, row: Sequence[float]) -> bytes:
        """Same bytes as :meth:`encode` for finite rows; non-finite numbers -> null."""
        vals = []
        for i, is_int, fmt in zip(self._perm, self._is_int, self._fmts):
            x = float(row[i])
            vals.append(("%d" % x if is_int else fmt % x) if math.isfinite(x) else "null")
        return (self._slow_template % ("%d" % cycle, TIME_FMT % t_s if math.isfinite(t_s) else "null", *vals)).encode()


def encode_event(glider: str, t_s: float, present_time: float | None, kind: str, detail: Mapping[str, Any]) -> bytes:
    """The ``event`` payload; non-finite numbers in ``detail`` become null, unknown objects strings."""
    msg = {
        "glider": glider,
        "t_s": _finite_or_none(t_s),
        "m_present_time": _finite_or_none(present_time),
        "kind": str(kind),
        "detail": _jsonable(detail),
    }
    return json.dumps(msg, separators=(",", ":"), allow_nan=False).encode()


def _finite_or_none(x: Any) -> float | None:
    if x is None:
        return None
    try:
        f = float(x)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _jsonable(v: Any) -> Any:
    """A JSON-safe copy: dicts/lists kept, numpy scalars and arrays converted, NaN -> None."""
    if isinstance(v, Mapping):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return v
    if isinstance(v, int):
        return v
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    tolist = getattr(v, "tolist", None)  # numpy scalars and arrays
    if callable(tolist):
        return _jsonable(tolist())
    return str(v)


def jsonable(v: Any) -> Any:
    """Public form of the JSON-safe conversion (run metadata, summaries)."""
    return _jsonable(v)


class FixEncoder:
    """foxglove.LocationFix payloads for the true and the DR track of one glider."""

    def __init__(self, glider: str, which: str):
        fix_key(glider, which)  # validates ``which``
        self._template = (
            '{"timestamp":{"sec":%d,"nsec":%d},"frame_id":' + json.dumps(f"{glider}/{which}")
            + ',"latitude":%.12g,"longitude":%.12g,"altitude":%.12g,'
            + '"position_covariance":[0,0,0,0,0,0,0,0,0],"position_covariance_type":0,"color":'
            + _FIX_COLOR[which] + "}"
        )

    def encode(self, log_ns: int, lat_deg: float, lon_deg: float, altitude_m: float) -> bytes:
        sec, nsec = divmod(int(log_ns), 1_000_000_000)
        return (self._template % (sec, nsec, lat_deg, lon_deg, altitude_m)).encode()
