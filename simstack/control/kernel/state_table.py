"""A block of state declared once: each field's name, unit and meaning; its index is its place.

Why: the flight software's state lives in flat float64 arrays (numba compiles functions over
arrays, not objects). A layout module declares each field once with :meth:`Table.add`, which
returns the field's index as a plain int (a module-level constant: numba folds it); from the same
table come the Python views (:func:`bind`: ``dr.x`` reads ``F[DR_X]``) and the copying of the
attributes that still live on Python objects (:class:`AttrCopy`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

__all__ = ["FLOAT", "INT", "BOOL", "OWNER", "OTHER", "Field", "Table", "bind", "AttrCopy"]

FLOAT = "float"  #: a float attribute
INT = "int"  #: an int attribute (held as a float)
BOOL = "bool"  #: a bool attribute (0.0 / 1.0)
OWNER = "owner"  #: a control's owner (a behaviour, the flight software's holder, None): a position code
OTHER = "other"  #: packed by hand (nan for None, a tuple's part ...)


@dataclass(frozen=True)
class Field:
    """One slot of a state array: ``obj`` holds it as attribute ``attr`` (``obj`` "" : the array's alone)."""

    index: int
    obj: str
    attr: str
    unit: str
    meaning: str
    kind: str


class Table:
    """The fields of one state array in index order; :meth:`add` returns the next index."""

    def __init__(self, start: int = 0) -> None:
        self.fields: list[Field] = []
        self.next = start

    def add(self, obj: str, attr: str, unit: str, meaning: str, kind: str = FLOAT) -> int:
        i = self.next
        self.fields.append(Field(i, obj, attr, unit, meaning, kind))
        self.next += 1
        return i

    def of(self, obj: str, kinds: Iterable[str] = (FLOAT, INT, BOOL)) -> tuple[Field, ...]:
        """The fields object ``obj`` holds, of the given kinds."""
        ks = tuple(kinds)
        return tuple(f for f in self.fields if f.obj == obj and f.kind in ks)


class _Float:
    """A float attribute that is ``F[i]`` of the object's state array ``F``."""

    __slots__ = ("i",)

    def __init__(self, i: int) -> None:
        self.i = i

    def __get__(self, obj: Any, cls: Any = None) -> Any:
        return self if obj is None else obj.F.item(self.i)

    def __set__(self, obj: Any, v: float) -> None:
        obj.F[self.i] = v


class _Int(_Float):
    __slots__ = ()

    def __get__(self, obj: Any, cls: Any = None) -> Any:
        return self if obj is None else int(obj.F.item(self.i))


class _Bool(_Float):
    __slots__ = ()

    def __get__(self, obj: Any, cls: Any = None) -> Any:
        return self if obj is None else obj.F.item(self.i) != 0.0


_VIEWS = {FLOAT: _Float, INT: _Int, BOOL: _Bool}


def bind(cls: type, table: Table, obj: str) -> type:
    """Give ``cls`` a property per field of ``obj`` in ``table``, over its instances' array ``F``."""
    for f in table.of(obj):
        setattr(cls, f.attr, _VIEWS[f.kind](f.index))
    return cls


def _groups(fields: tuple[Field, ...]) -> tuple[tuple[np.ndarray, tuple[str, ...], Any], ...]:
    return tuple((np.array([f.index for f in fields if f.kind == k], dtype=np.int64),
                  tuple(f.attr for f in fields if f.kind == k), conv)
                 for k, conv in ((FLOAT, None), (INT, int), (BOOL, bool)))


class AttrCopy:
    """The plain-number attributes of one object copied to their slots and back (one numpy
    assignment each way, per type: a compiled run packs at every hand-back)."""

    def __init__(self, fields: tuple[Field, ...]) -> None:
        self.index = np.array([f.index for f in fields], dtype=np.int64)
        self.names = tuple(f.attr for f in fields)
        self.groups = _groups(fields)

    def pack(self, obj: Any, F: np.ndarray) -> None:
        d = obj.__dict__
        F[self.index] = [d[a] for a in self.names]

    def unpack(self, F: np.ndarray, obj: Any) -> None:
        d = obj.__dict__
        for index, names, conv in self.groups:
            values = F[index].tolist()
            if conv is not None:
                values = map(conv, values)
            d.update(zip(names, values))

