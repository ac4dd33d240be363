"""The behaviours of a flight software as the arrays BK, BS, BD.

Why: :func:`simstack.control.kernel.behaviors_k.behaviors_step` flies the behaviours over arrays. The
flight software owns ``BK`` (kinds), ``BS`` (one row per entry of ``fs.cycle_list``, the columns of
:mod:`simstack.control.kernel.behaviors_layout`) and ``BD`` (the lists: goto_list's waypoints,
heading_list's rows), built once by
:func:`simstack.control.kernel.behavior_rows.behavior_rows`; each
behaviour's numbers are views of its row, so nothing is copied either way. :func:`pack_behaviors`
checks that every behaviour holds its rows and hands the arrays over.
:func:`owner_code` / :func:`owner_from_code` map a control's owner to the position code the arrays
use (-1 None, -2 the flight software's own holder).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel.behavior_rows import behavior_rows, kind_of
from simstack.control.kernel import fs_layout as FL

__all__ = ["behavior_rows", "pack_behaviors", "unpack_behaviors", "kind_of", "supported_behaviors", "owner_code", "owner_from_code"]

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
    every cycle it is not done, so it flies correctly, only slower. Refused: a behaviour that does
    not hold its row of ``fs.BS`` or whose lists are not numbers.
    """
    try:
        pack_behaviors(fs)
    except (TypeError, ValueError, AttributeError) as e:
        return f"a behaviour cannot be packed for the compiled cycle: {e}"
    return None


def pack_behaviors(fs: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(BK, BS, BD) of ``fs.cycle_list``: the flight software's own arrays (the behaviours' state and
    lists: not copies)."""
    for j, b in enumerate(fs.cycle_list):
        if b._BS is not fs.BS or b._BD is not fs.BD or b._j != j:
            raise ValueError(f"behaviour {j} ({b.name}) does not hold row {j} of the flight software's BS and BD")
    return fs.BK, fs.BS, fs.BD


def unpack_behaviors(BK: np.ndarray, BS: np.ndarray, BD: np.ndarray, fs: Any) -> None:
    """Nothing to copy: ``BS`` is the behaviours' own state. Refused if these are not ``fs``'s arrays."""
    if BS is not fs.BS or BK is not fs.BK or BD is not fs.BD:
        raise ValueError("unpack_behaviors: the arrays are not this flight software's (pack_behaviors(fs) gives fs.BS)")
