"""The per-cycle record and the observers' view of a cycle, both keyed by the one cycle schema.

Why apart from the runner: this is the data layout (:mod:`simstack.cycle_schema`)
-- how a cycle's row is assembled by name from its sources, kept in chunks and
turned into one array per field -- while the runner is the control flow.

Records: per-cycle numpy arrays, filled in chunks of :data:`CHUNK` rows so
the loop appends tuples and numpy converts them in bulk, then copied chunk by
chunk into one contiguous array per field; ``record=False`` keeps nothing per
cycle (memory stays flat for month-long runs: 30 days of nsb3 peak at ~33 MB
RSS), ``record=N`` keeps every Nth cycle (30 days, N = 15: ~66 MB),
``record=True`` all (30 days: ~370 MB).
"""

from __future__ import annotations

from itertools import chain
from operator import attrgetter, itemgetter
from typing import Any, Mapping

import numpy as np

from drivers.sensing import TRUTH_ROW_FIELDS
from simstack.cycle_schema import RECORD_FIELDS, source_attributes

CHUNK = 4096
#: Without records or observers the truth is read every TRUTH_EVERY cycles (and at events and the end):
#: both engines' rule.
TRUTH_EVERY = 8

_FIELD_INDEX: dict[str, int] = {n: i for i, n in enumerate(RECORD_FIELDS)}


class RunValues:
    """The values the runner computes each cycle (the schema's ``run.`` sources), by name."""

    __slots__ = source_attributes("run")

    def __init__(self) -> None:
        for k in self.__slots__:
            setattr(self, k, float("nan"))


class RowBuilder:
    """Assembles a cycle's row (a tuple in :data:`RECORD_FIELDS` order) by name from its sources.

    One C-level getter per source kind (``attrgetter`` / ``itemgetter`` over the names the schema
    gives): a field cannot land in another field's column, and the row costs a few calls.
    """

    def __init__(self) -> None:
        self.run = attrgetter(*source_attributes("run"))
        self.sensor = itemgetter(*source_attributes("sensor"))
        self.fs = attrgetter(*source_attributes("fs"))
        self.dr = attrgetter(*source_attributes("dr"))
        names = source_attributes("truth")
        self.truth = itemgetter(*(TRUTH_ROW_FIELDS.index(n) for n in names))
        #: where the truth row's x / y sit (re-projected when the flight software's frame differs)
        self.truth_xy = (TRUTH_ROW_FIELDS.index("xs_x_lmc"), TRUTH_ROW_FIELDS.index("xs_y_lmc"))
        self.truth_latlon = (TRUTH_ROW_FIELDS.index("xs_lat"), TRUTH_ROW_FIELDS.index("xs_lon"))

    def row(self, run: RunValues, sensed: Mapping[str, float], fs: Any, dr: Any,
            truth: tuple[float, ...]) -> tuple[float, ...]:
        return self.run(run) + self.sensor(sensed) + self.fs(fs) + self.dr(dr) + self.truth(truth)


class Recorder:
    """Rows of every ``every``-th cycle (0: none) and the behaviour names, in chunks."""

    def __init__(self, every: int) -> None:
        self.every = every
        self.rows: list[tuple[float, ...]] = []
        self.chunks: list[np.ndarray] = []
        self.beh_codes: list[int] = []
        self.beh_names: dict[str, int] = {}

    def add(self, row: tuple[float, ...], behavior: str) -> None:
        self.rows.append(row)
        code = self.beh_names.get(behavior)
        if code is None:
            code = self.beh_names[behavior] = len(self.beh_names)
        self.beh_codes.append(code)
        if len(self.rows) >= CHUNK:
            self.chunks.append(_chunk(self.rows))
            self.rows = []

    def add_rows(self, rows: np.ndarray, behaviors: list[str]) -> None:
        """Many rows at once (float64 [rows, fields], as :meth:`add` would have added them one by one:
        the compiled engine's); ``rows`` is copied. The rows added one by one before stay first."""
        if len(rows) == 0:
            return
        if self.rows:
            self.chunks.append(_chunk(self.rows))
            self.rows = []
        self.chunks.append(np.array(rows, dtype=np.float64))
        names = self.beh_names
        for b in behaviors:
            code = names.get(b)
            if code is None:
                code = names[b] = len(names)
            self.beh_codes.append(code)

    def arrays(self) -> dict[str, np.ndarray]:
        """One array per field (RECORD_FIELDS, numeric) plus ``x_behavior`` (strings)."""
        if self.rows:
            self.chunks.append(_chunk(self.rows))
            self.rows = []
        arrays = _columns(self.chunks)
        names = np.array(sorted(self.beh_names, key=self.beh_names.get) or [""], dtype=str)
        arrays["x_behavior"] = (names[np.asarray(self.beh_codes, dtype=int)] if self.beh_codes
                                else np.zeros(0, dtype=str))
        return arrays


def _chunk(rows: list[tuple[float, ...]]) -> np.ndarray:
    """Rows -> one (rows, fields) float64 array: numpy reads the floats as one flat stream, which is
    cheaper than ``np.array(rows)`` finding the nesting first (~0.8 against ~0.9 us a row of 52)."""
    return np.fromiter(chain.from_iterable(rows), dtype=np.float64,
                       count=len(rows) * len(RECORD_FIELDS)).reshape(len(rows), len(RECORD_FIELDS))


def _columns(chunks: list[np.ndarray]) -> dict[str, np.ndarray]:
    """Row chunks -> one contiguous array per field, freeing each chunk as it is copied.

    ``np.empty`` pages are only touched when written, so the peak stays near
    one copy of the record (not two, as a concatenate would need).
    """
    total = sum(len(c) for c in chunks)
    data = np.empty((len(RECORD_FIELDS), total))
    pos = 0
    while chunks:
        c = chunks.pop(0)
        data[:, pos:pos + len(c)] = c.T
        pos += len(c)
        del c
    return {k: data[i] for i, k in enumerate(RECORD_FIELDS)}


class CycleState(Mapping):
    """What observers get each cycle: a read-only ``{name: value}`` view of the record row.

    Why not a dict: the runner builds the row anyway (it is also the record),
    and a 50-key dict per cycle is most of what an observer that needs a few
    fields costs the flight. Single look-ups index the row; the first
    ``get``/``keys``/``items``/iteration builds the dict once for this cycle,
    so an observer reading every field pays what it paid before. An observer
    that wants raw speed can read ``row`` (the floats, in :data:`fields`
    order) and ``x_behavior`` directly. The view never changes once made: an
    observer may keep it.
    """

    __slots__ = ("row", "x_behavior", "_d")
    fields: tuple[str, ...] = RECORD_FIELDS

    def __init__(self, row: tuple[float, ...], x_behavior: str):
        self.row = row
        self.x_behavior = x_behavior
        self._d: dict[str, Any] | None = None

    def _dict(self) -> dict[str, Any]:
        d = self._d
        if d is None:
            d = self._d = dict(zip(RECORD_FIELDS, self.row))
            d["x_behavior"] = self.x_behavior
        return d

    def __getitem__(self, name: str) -> Any:
        i = _FIELD_INDEX.get(name)
        if i is not None:
            return self.row[i]
        if name == "x_behavior":
            return self.x_behavior
        raise KeyError(name)

    def __contains__(self, name: object) -> bool:
        return name in _FIELD_INDEX or name == "x_behavior"

    def __iter__(self):
        return iter(self._dict())

    def __len__(self) -> int:
        return len(RECORD_FIELDS) + 1

    @property
    def get(self):  # the dict's own (C) get: observers that call it per field stay as fast as with a dict
        return self._dict().get

    def keys(self):
        return self._dict().keys()

    def items(self):
        return self._dict().items()

    def values(self):
        return self._dict().values()

    def __eq__(self, other: object) -> bool:
        return self._dict() == (other._dict() if isinstance(other, CycleState) else other)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"CycleState({self._dict()!r})"
