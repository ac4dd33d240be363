"""A block of state declared once: each field's name, unit and meaning; its index is its place.

Why: the flight software's state lives in flat float64 arrays (numba compiles functions over
arrays, not objects). A layout module declares each field once with :meth:`Table.add`, which
returns the field's index as a plain int (a module-level constant: numba folds it); from the same
table come the Python views (:func:`bind`: ``dr.x`` reads ``F[DR_X]``), so the arrays are the state
and the objects read and write them.
"""

from __future__ import annotations

from dataclasses import dataclass
from operator import methodcaller
from typing import Any, Iterable

import numpy as np

__all__ = ["FLOAT", "INT", "BOOL", "OWNER", "OTHER", "Field", "Table", "bind", "attach", "Viewed"]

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

    def add(self, obj: str, attr: str, unit: str, meaning: str, kind: str = FLOAT, width: int = 1) -> int:
        """The next field (``width`` slots: a block of columns); its index."""
        i = self.next
        self.fields.append(Field(i, obj, attr, unit, meaning, kind))
        self.next += width
        return i

    def of(self, obj: str, kinds: Iterable[str] = (FLOAT, INT, BOOL)) -> tuple[Field, ...]:
        """The fields object ``obj`` holds, of the given kinds."""
        ks = tuple(kinds)
        return tuple(f for f in self.fields if f.obj == obj and f.kind in ks)


def _setter(i: int) -> Any:
    def put(obj: Any, v: float) -> None:
        obj.F[i] = v
    return put


def _float_view(i: int) -> property:
    """``F[i]`` as a float; read through the object's bound ``F.item`` with no Python frame (the views are
    read ~50 times a cycle by the Python engine)."""
    return property(methodcaller("_Fitem", i), _setter(i))


def _int_view(i: int) -> property:
    return property(lambda obj: int(obj._Fitem(i)), _setter(i))


def _bool_view(i: int) -> property:
    return property(lambda obj: obj._Fitem(i) != 0.0, _setter(i))


_VIEWS = {FLOAT: _float_view, INT: _int_view, BOOL: _bool_view}


def attach(obj: Any, F: np.ndarray) -> None:
    """Make ``obj``'s views read and write ``F`` (its ``F`` and the bound ``F.item`` they read through)."""
    obj.F = F
    obj._Fitem = F.item


class Viewed:
    """A class whose attributes are views of its ``F``: a copy (``copy.deepcopy``, pickle) reads its
    own copy of ``F`` (a bound ``F.item`` is copied as is, so it is bound again)."""

    __slots__ = ()

    def __setstate__(self, state: Any) -> None:
        d, slots = state if isinstance(state, tuple) else (state, None)
        for part in (d, slots):
            for k, v in (part or {}).items():
                object.__setattr__(self, k, v)
        attach(self, self.F)


def bind(cls: type, table: Table, obj: str) -> type:
    """Give ``cls`` a property per field of ``obj`` in ``table``, over its instances' array ``F``."""
    for f in table.of(obj):
        setattr(cls, f.attr, _VIEWS[f.kind](f.index))
    return cls
