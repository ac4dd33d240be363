"""The compiled cycle's flight-software arrays: the flight software's own ``F``, its behaviours' rows.

Why: the compiled cycle flies ``fs.F`` itself (:mod:`simstack.control.kernel.fs_layout`): the flight
software, its dead reckoning, heading autopilot and pitch servo are views of it, and its behaviours
are views of its ``BK`` / ``BS`` / ``BD`` (:mod:`simstack.control.kernel.pack_behaviors`): nothing is
copied either way, so the Python flight software flies the next cycle (an event) as if it had flown
them all.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from simstack.control import flight as _flight
from simstack.control.autopilot import HeadingAutopilot, PitchServo
from simstack.control.dead_reckoning import DeadReckoning
from simstack.control.kernel import fs_layout as L
from simstack.control.kernel.pack_behaviors import pack_behaviors, supported_behaviors, unpack_behaviors
from simstack.control.kernel.state_table import BOOL, FLOAT, INT, OTHER, OWNER, attach

__all__ = ["FSArrays", "supported_fs", "pack_fs", "unpack_fs", "new_event_buffer"]

#: (F index, attribute) of the flight software's plain numbers and booleans, its owners, and the parts' fields
#: (views of F): all from the table of fs_layout
FS_ATTRS: tuple[tuple[int, str], ...] = tuple((f.index, f.attr) for f in L.FS.of("fs", (FLOAT, INT, BOOL, OTHER)))
OWNER_ATTRS: tuple[tuple[int, str], ...] = tuple((f.index, f.attr) for f in L.FS.of("fs", (OWNER,)))
DR_ATTRS: tuple[tuple[int, str], ...] = tuple((f.index, f.attr) for f in L.FS.of("dr"))
AP_ATTRS: tuple[tuple[int, str], ...] = tuple((f.index, f.attr) for f in L.FS.of("ap"))
SV_ATTRS: tuple[tuple[int, str], ...] = tuple((f.index, f.attr) for f in L.FS.of("servo"))
#: the parts whose state is F itself: (attribute of the flight software, its first and last F index + 1)
_PARTS = (("dr", L.DR_X, L.DR_AOA + 1), ("ap", L.AP_KP, L.AP_OWNER + 1), ("servo", L.SV_GAIN, L.SV_SETTLED + 1))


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


def supported_fs(fs: Any) -> str | None:
    """None when the compiled cycle can fly ``fs``, else why not (one line).

    The kernel flies :class:`FlightSoftware` itself with its own dead reckoning, autopilot and
    servo; a subclass or replaced part may fly differently, so it is refused.
    """
    if type(fs) is not _flight.FlightSoftware:
        return f"the flight software is a {type(fs).__name__}, not a FlightSoftware"
    for part, cls in (("dr", DeadReckoning), ("ap", HeadingAutopilot), ("servo", PitchServo)):
        if type(getattr(fs, part)) is not cls:
            return f"fs.{part} is a {type(getattr(fs, part)).__name__}, not a {cls.__name__}"
    return supported_behaviors(fs)  # a behaviour class without a kernel kind is held: it wakes Python


def pack_fs(fs: Any) -> FSArrays:
    """``fs`` (a :class:`FlightSoftware` that :func:`supported_fs` accepts) as the kernel's arrays: its
    own state ``F`` (not a copy) and its behaviours' new ``BK`` / ``BS`` / ``BD``. A part built apart
    (``fs.ap = HeadingAutopilot(...)``) has its state moved into ``fs.F`` and becomes a view of it."""
    F = fs.F
    for part, lo, hi in _PARTS:
        p = getattr(fs, part)
        if p.F is not F:
            F[lo:hi] = p.F[lo:hi]
            attach(p, F)
    F[L.EV_LEN] = 0.0  # the events so far are in fs.events
    BK, BS, BD = pack_behaviors(fs)
    return FSArrays(F, BK, BS, BD, new_event_buffer())


def unpack_fs(arrays: FSArrays, fs: Any) -> None:
    """The behaviours' state back into ``fs.cycle_list`` (``F`` is ``fs.F``: nothing to copy). Events
    still in the buffer would be lost: refused (drain them first with
    :func:`simstack.control.kernel.events_k.kernel_events`)."""
    F = arrays.F
    if F[L.EV_LEN] != 0.0:
        raise RuntimeError(f"unpack_fs: {int(F[L.EV_LEN])} kernel events not drained into fs.events "
                           "(call simstack.control.kernel.events_k.kernel_events first)")
    if F is not fs.F:
        raise ValueError("unpack_fs: the arrays are not this flight software's (pack_fs(fs) gives fs.F)")
    unpack_behaviors(arrays.BK, arrays.BS, arrays.BD, fs)
