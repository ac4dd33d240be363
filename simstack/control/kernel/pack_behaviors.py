"""The behaviours of a flight software into the arrays BK, BS, BD and back.

Why: :func:`simstack.control.kernel.behaviors_k.behaviors_step` flies the behaviours over arrays; the
Python objects of ``fs.cycle_list`` stay the reference and hold the state between compiled runs.
:func:`pack_behaviors` copies every number a behaviour carries between cycles into its row of ``BS``
(the columns of :mod:`simstack.control.kernel.behaviors_layout`) and its lists into ``BD``;
:func:`unpack_behaviors` writes the numbers back (the lists the kernel only reads). ``pack -> unpack ->
pack`` gives the same arrays. :func:`owner_code` / :func:`owner_from_code` map a control's owner to
the position code the arrays use (-1 None, -2 the flight software's own holder).
"""

from __future__ import annotations

from operator import attrgetter
from typing import Any, Callable, Sequence

import numpy as np

from simstack.control.behaviors import (Abend, ClimbTo, DiveTo, DriftAtDepth, GotoList, GotoWpt, HeadingList,
                                        NopCmds, PrepareToDive, SetHeading, Surface, Yo)
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel.state_table import BOOL, FLOAT, INT
from simstack.control.kernel import fs_layout as FL

__all__ = ["pack_behaviors", "unpack_behaviors", "kind_of", "supported_behaviors", "owner_code", "owner_from_code"]

_KINDS: dict[type, int] = {Abend: B.KIND_ABEND, Surface: B.KIND_SURFACE, GotoList: B.KIND_GOTO_LIST, Yo: B.KIND_YO,
                           PrepareToDive: B.KIND_PREPARE_TO_DIVE, GotoWpt: B.KIND_GOTO_WPT,
                           SetHeading: B.KIND_SET_HEADING, HeadingList: B.KIND_HEADING_LIST,
                           DriftAtDepth: B.KIND_DRIFT_AT_DEPTH, NopCmds: B.KIND_NOP_CMDS, DiveTo: B.KIND_DIVE_TO,
                           ClimbTo: B.KIND_CLIMB_TO}

_Field = tuple[str, int, Callable[[float], Any]]
_CONV: dict[str, Callable[[float], Any]] = {FLOAT: float, INT: int, BOOL: bool}


def _plain(table: B.Table, obj: str) -> tuple[_Field, ...]:
    """The plain-number attributes of ``obj`` in ``table`` (those of kind OTHER are packed by hand)."""
    return tuple((f.attr, f.index, _CONV[f.kind]) for f in table.fields if f.obj == obj and f.kind in _CONV)


_COMMON = _plain(B.COMMON, "behavior")
#: the current leg's attributes, once a leg was started (yo, dive_to, climb_to)
_LEG_STATE: tuple[_Field, ...] = tuple((a, c, float) for a, c in (("t_leg", B.LG_T_LEG), ("z_ref", B.LG_Z_REF),
                                                                  ("t_ref", B.LG_T_REF))) + \
    tuple((f.attr, B.LG_CUR + f.index, _CONV[f.kind]) for f in B.LEG.fields)
_FIELDS: dict[int, tuple[_Field, ...]] = {k: _plain(t, t.fields[0].obj if k != B.KIND_YO else "yo")
                                          for k, t in B.KIND_TABLES.items()}
_FIELDS[B.KIND_DIVE_TO] = _FIELDS[B.KIND_CLIMB_TO] = ()
_LEG_KINDS = (B.KIND_YO, B.KIND_DIVE_TO, B.KIND_CLIMB_TO)


class _Spec:
    """A kind's plain-number attributes, read with one C-level getter into one fancy-indexed row
    assignment, and written back from one ``tolist`` (the compiled engine packs at every hand-back,
    ~1.6 % of nsb3's cycles: per-attribute numpy item access cost most of the pack)."""

    def __init__(self, fields: tuple[_Field, ...]) -> None:
        self.cols_list = [c for _, c, _ in fields]
        self.get = attrgetter(*[a for a, _, _ in fields])
        self.put = tuple((a, c, conv) for a, c, conv in fields)


_SPECS: dict[int, _Spec] = {k: _Spec(_COMMON + f) for k, f in _FIELDS.items()}
_SPECS[B.KIND_UNKNOWN] = _Spec(_COMMON)
_UTC_ARGS = ((B.UTC_MIN, "when_utc_min"), (B.UTC_HOUR, "when_utc_hour"), (B.UTC_DAY, "when_utc_day"),
             (B.UTC_MONTH, "when_utc_month"))


def kind_of(b: Any) -> int:
    """The kernel's kind id of behaviour ``b`` (its exact class: a subclass may fly differently), -1 unknown."""
    return _KINDS.get(type(b), B.KIND_UNKNOWN)


def owner_code(cycle_list: Sequence[Any], owner: Any) -> float:
    """A control's owner as the arrays hold it: its position in ``cycle_list``, -1 None, -2 any other
    (the flight software's own holder)."""
    if owner is None:
        return FL.NO_OWNER
    for j, b in enumerate(cycle_list):
        if b is owner:
            return float(j)
    return FL.HOLDER


def owner_from_code(cycle_list: Sequence[Any], code: float) -> Any:
    """The owner object of a position code (the inverse of :func:`owner_code`)."""
    if code == FL.NO_OWNER:
        return None
    if code == FL.HOLDER:
        from simstack.control.flight import _Holder  # the flight software's own requests (first fix, abort)
        return _Holder
    return cycle_list[int(code)]


def supported_behaviors(fs: Any) -> str | None:
    """None: :func:`pack_behaviors` can hold every behaviour of ``fs.cycle_list``; else why not.

    A class without a kernel kind is held (kind -1): the kernel wakes the Python flight software in
    every cycle it is not done, so it flies correctly, only slower. Refused: a behaviour whose
    numbers are not numbers (a subclass or a hand-made object the pack would misread).
    """
    try:
        pack_behaviors(fs)
    except (TypeError, ValueError, AttributeError) as e:
        return f"a behaviour cannot be packed for the compiled cycle: {e}"
    return None


def _rows(b: Any, kind: int) -> list[tuple[float, ...]]:
    """The list a behaviour keeps in BD: goto_list's waypoints (x, y, lon, lat), heading_list's rows."""
    if kind == B.KIND_GOTO_LIST:
        xy = b.xy or [(0.0, 0.0)] * len(b.wpt_ddmm)
        return [(x, y, lon, lat) for (x, y), (lon, lat) in zip(xy, b.wpt_ddmm)]
    if kind == B.KIND_HEADING_LIST:
        return list(zip(b.times, b.headings))
    return []


def pack_behaviors(fs: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(BK int64 [n], BS float64 [n, NB], BD float64 [n, rows, BD_COLS]) of ``fs.cycle_list``.

    Each BS row is filled as a Python list and converted once (numpy item access per column cost
    most of the pack, which the compiled engine does at every hand-back)."""
    beh = fs.cycle_list
    n = len(beh)
    kinds = [kind_of(b) for b in beh]
    rows = [_rows(b, k) for b, k in zip(beh, kinds)]
    BK = np.array(kinds, dtype=np.int64)
    BS_rows = []
    for b, k, lst in zip(beh, kinds, rows):
        spec = _SPECS[k] if k in _SPECS else _SPECS[B.KIND_UNKNOWN]
        row = [0.0] * B.NB
        for col, v in zip(spec.cols_list, spec.get(b)):
            row[col] = float(v)
        row[B.N_ROWS] = float(len(lst))
        args = b.args
        for col, arg in _UTC_ARGS:  # Behavior._utc_ready reads them from the arguments each time
            row[col] = float(int(args.get(arg, -1)))
        if k in _LEG_KINDS:
            _pack_legs(b, row)
        elif k == B.KIND_GOTO_LIST:
            row[B.GL_LEG_FROM_X], row[B.GL_LEG_FROM_Y] = b.leg_from
            row[B.GL_N_XY] = float(len(b.xy))
        elif k == B.KIND_GOTO_WPT:
            _pack_goto_wpt(b, row)
        BS_rows.append(row)
    BS = np.array(BS_rows, dtype=np.float64).reshape(n, B.NB)
    BD = np.zeros((n, max([1] + [len(r) for r in rows]), B.BD_COLS))
    for j, lst in enumerate(rows):
        if lst:
            BD[j, :len(lst), :len(lst[0])] = lst
    return BK, BS, BD


def _pack_legs(b: Any, row: list[float]) -> None:
    """yo / dive_to / climb_to: both legs' arguments and, once a leg was started, the current leg."""
    for base, leg in ((B.LG_DIVE, b.dive), (B.LG_CLIMB, b.climb)):
        if len(leg) != B.LEG_N:
            raise ValueError(f"behaviour {b.name}: a leg of {len(leg)} numbers, expected {B.LEG_N}")
        for i, v in enumerate(leg):
            row[base + i] = float(v)
    if hasattr(b, "dir"):
        row[B.LG_HAS_DIR] = 1.0
        row[B.LG_DIR] = b.dir
    if hasattr(b, "target"):
        row[B.LG_HAS_LEG] = 1.0
        for attr, col, _ in _LEG_STATE:
            row[col] = float(getattr(b, attr))


def _pack_goto_wpt(b: Any, row: list[float]) -> None:
    """goto_wpt: the waypoint (None until the first activation) and where the leg started."""
    if b.xy is not None:
        row[B.GW_HAS_XY] = 1.0
        row[B.GW_WX], row[B.GW_WY] = b.xy
    if hasattr(b, "start_xy"):
        row[B.GW_HAS_START] = 1.0
        row[B.GW_START_X], row[B.GW_START_Y] = b.start_xy


def unpack_behaviors(BK: np.ndarray, BS: np.ndarray, BD: np.ndarray, fs: Any) -> None:
    """The state of BS back into the behaviours of ``fs.cycle_list`` (BD: read-only for the kernel)."""
    beh = fs.cycle_list
    if len(beh) != len(BK):
        raise ValueError(f"unpack_behaviors: {len(BK)} packed behaviours, the flight software has {len(beh)}")
    for j, b in enumerate(beh):
        k = int(BK[j])
        if k != kind_of(b):
            raise ValueError(f"unpack_behaviors: behaviour {j} ({b.name}) was packed as kind {k}")
        row = BS[j].tolist()
        for attr, col, conv in (_SPECS[k] if k in _SPECS else _SPECS[B.KIND_UNKNOWN]).put:
            setattr(b, attr, conv(row[col]))
        if k in _LEG_KINDS:
            if row[B.LG_HAS_DIR]:
                b.dir = int(row[B.LG_DIR])
            if row[B.LG_HAS_LEG]:
                for attr, col, conv in _LEG_STATE:
                    setattr(b, attr, conv(row[col]))
        elif k == B.KIND_GOTO_LIST:
            b.leg_from = (float(row[B.GL_LEG_FROM_X]), float(row[B.GL_LEG_FROM_Y]))
        elif k == B.KIND_GOTO_WPT and row[B.GW_HAS_START]:
            b.start_xy = (float(row[B.GW_START_X]), float(row[B.GW_START_Y]))
