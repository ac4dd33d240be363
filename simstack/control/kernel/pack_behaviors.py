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
from simstack.control.kernel import fs_layout as FL

__all__ = ["pack_behaviors", "unpack_behaviors", "kind_of", "supported_behaviors", "owner_code", "owner_from_code"]

_KINDS: dict[type, int] = {Abend: B.KIND_ABEND, Surface: B.KIND_SURFACE, GotoList: B.KIND_GOTO_LIST, Yo: B.KIND_YO,
                           PrepareToDive: B.KIND_PREPARE_TO_DIVE, GotoWpt: B.KIND_GOTO_WPT,
                           SetHeading: B.KIND_SET_HEADING, HeadingList: B.KIND_HEADING_LIST,
                           DriftAtDepth: B.KIND_DRIFT_AT_DEPTH, NopCmds: B.KIND_NOP_CMDS, DiveTo: B.KIND_DIVE_TO,
                           ClimbTo: B.KIND_CLIMB_TO}

_Field = tuple[str, int, Callable[[float], Any]]
_COMMON: tuple[_Field, ...] = (
    ("state", B.STATE, int), ("index", B.INDEX, int), ("start_when", B.START_WHEN, int),
    ("when_secs", B.WHEN_SECS, float), ("when_wpt_dist", B.WHEN_WPT_DIST, float),
    ("t_started", B.T_STARTED, float), ("t_ended", B.T_ENDED, float), ("t_prior_start", B.T_PRIOR_START, float),
    ("activations", B.ACTIVATIONS, int), ("_utc_matched", B.UTC_MATCHED, bool))
_LEG_STATE: tuple[_Field, ...] = (
    ("t_leg", B.LG_T_LEG, float), ("z_ref", B.LG_Z_REF, float), ("t_ref", B.LG_T_REF, float),
    ("target", B.LG_CUR + B.LEG_TARGET, float), ("target_alt", B.LG_CUR + B.LEG_TARGET_ALT, float),
    ("use_bpump", B.LG_CUR + B.LEG_USE_BPUMP, int), ("bpump", B.LG_CUR + B.LEG_BPUMP, float),
    ("use_pitch", B.LG_CUR + B.LEG_USE_PITCH, int), ("pitch", B.LG_CUR + B.LEG_PITCH, float),
    ("hover", B.LG_CUR + B.LEG_HOVER, float))
_YO_ONLY: tuple[_Field, ...] = (
    ("n_half", B.LG_N_HALF, int), ("end_action", B.LG_END_ACTION, int), ("start_diving", B.LG_START_DIVING, bool),
    ("half_done", B.LG_HALF_DONE, int))
#: per kind, the attributes that are plain numbers (the legs, waypoints and lists are handled apart)
_FIELDS: dict[int, tuple[_Field, ...]] = {
    B.KIND_ABEND: tuple((a, B.AB_OVERTIME + k, float) for k, a in enumerate((
        "overtime", "overdepth", "overdepth_dt", "samedepth", "samedepth_dt", "max_wpt", "stalled", "stalled_dt",
        "t_next_depth", "t_next_same", "z_ref", "t_ref", "t_next_stall", "t_moving", "undervolts",
        "undervolts_dt", "charge_min", "charge_dt", "t_next_volts", "t_next_charge"))),
    B.KIND_SURFACE: (("end_action", B.SU_END_ACTION, int), ("gps_wait", B.SU_GPS_WAIT, float),
                     ("key_wait", B.SU_KEY_WAIT, float), ("use_bpump", B.SU_USE_BPUMP, int),
                     ("bpump", B.SU_BPUMP, float), ("use_pitch", B.SU_USE_PITCH, int), ("pitch", B.SU_PITCH, float),
                     ("end_wpt_dist", B.SU_END_WPT_DIST, float), ("phase", B.SU_PHASE, int),
                     ("t_surface", B.SU_T_SURFACE, float), ("t_fix", B.SU_T_FIX, float)),
    B.KIND_GOTO_LIST: (("i", B.GL_I, int), ("last_achieved", B.GL_LAST_ACHIEVED, int), ("legs", B.GL_LEGS, int),
                       ("passing", B.GL_PASSING, bool), ("radius", B.GL_RADIUS, float),
                       ("num_legs", B.GL_NUM_LEGS, int), ("initial", B.GL_INITIAL, int),
                       ("end_action", B.GL_END_ACTION, int)),
    B.KIND_YO: _YO_ONLY,
    B.KIND_PREPARE_TO_DIVE: (("wait_time", B.PD_WAIT_TIME, float),),
    B.KIND_GOTO_WPT: (("units", B.GW_UNITS, int), ("wx_arg", B.GW_WX_ARG, float), ("wy_arg", B.GW_WY_ARG, float),
                      ("stop_when", B.GW_STOP_WHEN, int), ("radius", B.GW_RADIUS, float),
                      ("end_action", B.GW_END_ACTION, int), ("d0", B.GW_D0, float)),
    B.KIND_SET_HEADING: (("use", B.SH_USE, int), ("value", B.SH_VALUE, float), ("stop_when", B.SH_STOP_WHEN, int),
                         ("end_action", B.SH_END_ACTION, int)),
    B.KIND_HEADING_LIST: (("time_base", B.HL_TIME_BASE, int), ("end_secs", B.HL_END_SECS, float),
                          ("k", B.HL_K, int)),
    B.KIND_DRIFT_AT_DEPTH: (("target", B.DD_TARGET, float), ("band", B.DD_BAND, float),
                            ("hover_for", B.DD_HOVER_FOR, float), ("end_action", B.DD_END_ACTION, int),
                            ("use_pitch", B.DD_USE_PITCH, int), ("pitch", B.DD_PITCH, float),
                            ("neutral", B.DD_NEUTRAL, float), ("z_prev", B.DD_Z_PREV, float),
                            ("t_in", B.DD_T_IN, float)),
    B.KIND_NOP_CMDS: (("heading", B.NC_HEADING, bool), ("pitch", B.NC_PITCH, bool), ("bpump", B.NC_BPUMP, bool),
                      ("secs", B.NC_SECS, float)),
    B.KIND_DIVE_TO: (), B.KIND_CLIMB_TO: (),
}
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
