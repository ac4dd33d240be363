"""Pack a :class:`~simstack.control.flight.FlightSoftware` into the compiled cycle's arrays, and back.

Why: the compiled cycle flies the flight software's own array ``F`` (:mod:`simstack.control.kernel.fs_layout`),
of which its dead reckoning, heading autopilot and pitch servo are views already; ``pack_fs`` copies
the flight software's own fields into it (the copying generated from the layout's table) and its
behaviours into ``BK`` / ``BS`` / ``BD`` (:mod:`simstack.control.kernel.pack_behaviors`); ``unpack_fs``
copies them back, so the Python flight software can fly the next cycle (an event) as if it had
flown them all.
Owners (of a control, of the autopilot) are positions in ``fs.cycle_list``, -1 for None and -2
for the flight software's own holder; booleans are 0.0 / 1.0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from simstack.control import flight as _flight
from simstack.control.autopilot import HeadingAutopilot, PitchServo
from simstack.control.dead_reckoning import DeadReckoning
from simstack.control.kernel import fs_layout as L
from simstack.control.kernel.state_table import BOOL, FLOAT, INT, OTHER, OWNER, AttrCopy
from simstack.control.kernel.pack_behaviors import (owner_code, owner_from_code, pack_behaviors, supported_behaviors,
                                                    unpack_behaviors)

__all__ = ["FSArrays", "supported_fs", "pack_fs", "unpack_fs", "new_event_buffer"]

#: (F index, attribute) of the flight software's plain numbers and booleans, its owners, and the parts' fields
#: (views of F): all from the table of fs_layout
FS_ATTRS: tuple[tuple[int, str], ...] = tuple((f.index, f.attr) for f in L.FS.of("fs", (FLOAT, INT, BOOL, OTHER)))
OWNER_ATTRS: tuple[tuple[int, str], ...] = tuple((f.index, f.attr) for f in L.FS.of("fs", (OWNER,)))
DR_ATTRS: tuple[tuple[int, str], ...] = tuple((f.index, f.attr) for f in L.FS.of("dr"))
AP_ATTRS: tuple[tuple[int, str], ...] = tuple((f.index, f.attr) for f in L.FS.of("ap"))
SV_ATTRS: tuple[tuple[int, str], ...] = tuple((f.index, f.attr) for f in L.FS.of("servo"))
_FS = AttrCopy(L.FS.of("fs"))
#: the parts whose state is F itself: (attribute of the flight software, its first and last F index + 1)
_PARTS = (("dr", L.DR_X, L.DR_AOA + 1), ("ap", L.AP_KP, L.AP_INT_CLIMB + 1), ("servo", L.SV_GAIN, L.SV_SETTLED + 1))


def new_event_buffer() -> np.ndarray:
    """An empty event buffer ``EV`` (float64 [EV_CAP, EV_COLS]; ``F[EV_LEN]`` counts its rows in use)."""
    return np.zeros((L.EV_CAP, L.EV_COLS))


@dataclass
class FSArrays:
    """The compiled cycle's flight-software arrays: ``F`` (float64 [F_SIZE]), the behaviours'
    ``BK`` (int64 kind per entry of ``fs.cycle_list``), ``BS`` (float64 state rows), ``BD`` (float64 data),
    and the event buffer ``EV`` (the events the kernel flew, ``F[EV_LEN]`` of them: drain them with
    :func:`simstack.control.kernel.events_k.kernel_events` before :func:`unpack_fs`)."""

    F: np.ndarray
    BK: np.ndarray
    BS: np.ndarray
    BD: np.ndarray
    EV: np.ndarray = field(default_factory=new_event_buffer)


def _owners(fs: Any) -> list[Any]:
    return [getattr(fs, a) for _, a in OWNER_ATTRS] + [fs.ap.owner]


def supported_fs(fs: Any) -> str | None:
    """None when the compiled cycle can fly ``fs``, else why not (one line).

    The kernel mirrors :class:`FlightSoftware` itself with its own dead reckoning, autopilot and
    servo; a subclass or replaced part may fly differently, so it is refused.
    """
    if type(fs) is not _flight.FlightSoftware:
        return f"the flight software is a {type(fs).__name__}, not a FlightSoftware"
    for part, cls in (("dr", DeadReckoning), ("ap", HeadingAutopilot), ("servo", PitchServo)):
        if type(getattr(fs, part)) is not cls:
            return f"fs.{part} is a {type(getattr(fs, part)).__name__}, not a {cls.__name__}"
    holder_or_listed = [_flight._Holder, None, *fs.cycle_list]
    for o in _owners(fs):
        if not any(o is c for c in holder_or_listed):
            return f"a control owner ({o!r}) is neither a behaviour of the cycle list nor the flight software"
    w = fs.want_fin_value
    if w is not None and w != w:
        return "want_fin_value is nan (the kernel's nan stands for None)"
    return supported_behaviors(fs)  # a behaviour class without a kernel kind is held: it wakes Python


def pack_fs(fs: Any) -> FSArrays:
    """``fs`` (a :class:`FlightSoftware` that :func:`supported_fs` accepts) as the kernel's arrays: its
    own ``F`` (the state of its dead reckoning, autopilot and servo already), with the flight software's
    own fields copied in; the behaviours' arrays are new. A part built apart (``fs.ap = HeadingAutopilot(...)``)
    has its state moved into ``fs.F`` and becomes a view of it."""
    F = fs.F
    for part, lo, hi in _PARTS:
        p = getattr(fs, part)
        if p.F is not F:
            F[lo:hi] = p.F[lo:hi]
            p.F = F
    _FS.pack(fs, F)
    cl = fs.cycle_list
    for i, a in OWNER_ATTRS:
        F[i] = owner_code(cl, getattr(fs, a))
    F[L.WANT_FIN_VALUE] = math.nan if fs.want_fin_value is None else fs.want_fin_value
    F[L.PITCH_MODE] = fs.pitch_mode
    F[L.SERVO_KEY_MODE], F[L.SERVO_KEY_VALUE] = fs._servo_key
    F[L.AP_OWNER] = owner_code(cl, fs.ap.owner)
    F[L.EV_LEN] = 0.0  # the events so far are in fs.events
    BK, BS, BD = pack_behaviors(fs)
    return FSArrays(F, BK, BS, BD, new_event_buffer())


def unpack_fs(arrays: FSArrays, fs: Any) -> None:
    """Everything of ``arrays`` back into ``fs``, its parts and its behaviours (the inverse of pack_fs);
    every attribute keeps the type the Python code gives it. Events still in the buffer would be lost:
    refused (drain them first with :func:`simstack.control.kernel.events_k.kernel_events`)."""
    F = arrays.F
    if F[L.EV_LEN] != 0.0:
        raise RuntimeError(f"unpack_fs: {int(F[L.EV_LEN])} kernel events not drained into fs.events "
                           "(call simstack.control.kernel.events_k.kernel_events first)")
    _FS.unpack(F, fs)
    fs.pitch_mode = type(fs.pitch_mode)(F[L.PITCH_MODE].item())
    cl = fs.cycle_list
    for i, a in OWNER_ATTRS:
        setattr(fs, a, owner_from_code(cl, F[i]))
    w = F[L.WANT_FIN_VALUE].item()
    fs.want_fin_value = None if w != w else w
    fs._servo_key = (type(fs._servo_key[0])(F[L.SERVO_KEY_MODE].item()), F[L.SERVO_KEY_VALUE].item())
    fs.ap.owner = owner_from_code(cl, F[L.AP_OWNER])
    unpack_behaviors(arrays.BK, arrays.BS, arrays.BD, fs)
