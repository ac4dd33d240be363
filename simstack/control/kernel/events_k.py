"""The events the compiled cycle flew itself, back as the tuples the Python flight software reports.

Why: a yo inflection is an event (``BehaviorInterface.inflection`` appends ``(t, "inflection",
{"behavior", "depth_m", "to"})`` to ``fs.events``), ~270 a day on nsb3 -- most of the cycles the
kernel used to hand back to Python. The kernel now flies them and writes each event as a row of the
event buffer ``EV`` (:mod:`simstack.control.kernel.fs_layout` ``EV_*``); :func:`kernel_events` turns
the rows into exactly the tuples Python would have appended, in order, so the runner hands them to
the flight's events and the observers as if Python had flown those cycles.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from simstack.control.kernel import fs_layout as L

__all__ = ["kernel_events"]

_TO = {float(L.EV_TO_DIVE): "dive", float(L.EV_TO_CLIMB): "climb", float(L.EV_TO_END): "end"}


def kernel_events(EV: np.ndarray, F: np.ndarray, fs: Any) -> list[tuple[float, str, dict[str, Any]]]:
    """The ``F[EV_LEN]`` events of the buffer ``EV`` as Python's ``fs.events`` tuples (``t`` a float s
    into the mission, the kind, the detail dict with Python's keys, key order and value types: the
    behaviour's name from ``fs.cycle_list``); the buffer is emptied (``F[EV_LEN]`` = 0)."""
    n = int(F[L.EV_LEN])
    out: list[tuple[float, str, dict[str, Any]]] = []
    if n == 0:
        return out
    cl = fs.cycle_list
    for t, kind, j, depth, to in EV[:n].tolist():  # Python floats, as fs.t and fs.m_depth are
        if kind != L.EV_INFLECTION:
            raise ValueError(f"kernel_events: row {len(out)} of the event buffer has the unknown kind {kind}")
        out.append((t, "inflection", {"behavior": cl[int(j)].name, "depth_m": depth, "to": _TO[to]}))
    F[L.EV_LEN] = 0.0
    return out
