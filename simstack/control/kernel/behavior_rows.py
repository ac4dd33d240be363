"""The flight software's behaviour arrays, built once when the mission is loaded: ``BK``, ``BS``, ``BD``.

Why a module of its own: :class:`simstack.control.flight.FlightSoftware` builds them, and the compiled
cycle flies them as they are (:mod:`simstack.control.kernel.pack_behaviors`): each behaviour's numbers
are views of its row (:meth:`simstack.control.behaviors.Behavior.own_row`).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from simstack.control.behaviors import (Abend, ClimbTo, DiveTo, DriftAtDepth, GotoList, GotoWpt, HeadingList,
                                        NopCmds, PrepareToDive, SetHeading, Surface, Yo)
from simstack.control.kernel import behaviors_layout as B

__all__ = ["behavior_rows", "kind_of"]

_KINDS: dict[type, int] = {Abend: B.KIND_ABEND, Surface: B.KIND_SURFACE, GotoList: B.KIND_GOTO_LIST, Yo: B.KIND_YO,
                           PrepareToDive: B.KIND_PREPARE_TO_DIVE, GotoWpt: B.KIND_GOTO_WPT,
                           SetHeading: B.KIND_SET_HEADING, HeadingList: B.KIND_HEADING_LIST,
                           DriftAtDepth: B.KIND_DRIFT_AT_DEPTH, NopCmds: B.KIND_NOP_CMDS, DiveTo: B.KIND_DIVE_TO,
                           ClimbTo: B.KIND_CLIMB_TO}


def kind_of(b: Any) -> int:
    """The kernel's kind id of behaviour ``b`` (its exact class: a subclass may fly differently), -1 unknown."""
    return _KINDS.get(type(b), B.KIND_UNKNOWN)


def behavior_rows(cycle_list: Sequence[Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(BK int64 [n], BS float64 [n, NB], BD float64 [n, rows, BD_COLS]) of ``cycle_list``: row ``j`` of
    ``BS`` becomes behaviour ``j``'s state (the numbers it has so far copied in), ``BD[j]`` its list, so
    the compiled cycle flies the rows as they are."""
    BK = np.array([kind_of(b) for b in cycle_list], dtype=np.int64)
    BS = np.zeros((len(cycle_list), B.NB))
    BD = np.zeros((len(cycle_list), max([1] + [len(b.data_rows()) for b in cycle_list]), B.BD_COLS))
    for j, b in enumerate(cycle_list):
        b.own_row(BS, j, BD)
    return BK, BS, BD
