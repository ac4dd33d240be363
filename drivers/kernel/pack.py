"""A :class:`drivers.simdrvr.SimDriver` into the flat arrays of :mod:`drivers.kernel.layout` and back.

Why: the compiled cycle flies the driver's own arrays (``D``, ``P``, ``PLAN``: the driver's state is
those arrays, its attributes views of them); only the latency queue, a Python list, is turned into
``Q`` and back.

``supported(drv)`` says why the kernel cannot fly a driver (None: it can).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from drivers.kernel import layout as L
from drivers.simdrvr import SimDriver
from simstack.ocean import UniformCurrent

__all__ = ["DriverArrays", "supported", "pack", "unpack"]

#: the latency queue's command columns and the names ``unpack`` gives them (ACTUATORS' order)
_Q_NAMES: tuple[tuple[int, str], ...] = ((L.Q_FIN, "c_fin"), (L.Q_BATTPOS, "c_battpos"), (L.Q_OIL, "c_de_oil_vol"),
                                         (L.Q_GPS, "c_gps_on"), (L.Q_AIR, "c_air_pump"))
_Q_COLUMN = {"c_fin": L.Q_FIN, "c_battpos": L.Q_BATTPOS, "c_de_oil_vol": L.Q_OIL, "c_ballast_pumped": L.Q_OIL,
             "c_gps_on": L.Q_GPS, "c_air_pump": L.Q_AIR}

@dataclass
class DriverArrays:
    """The driver as arrays: its own state ``D``, constants ``P``, glide table columns ``TA`` (alpha) /
    ``TF`` (factor) and current plan ``PLAN``; the latency queue ``Q`` (Q_CAP x 6) made from its
    list; ``points0``: its field points counted when packed."""

    D: np.ndarray
    P: np.ndarray
    TA: np.ndarray
    TF: np.ndarray
    PLAN: np.ndarray
    Q: np.ndarray
    points0: int = 0


def supported(drv: Any) -> str | None:
    """Why the kernel cannot fly ``drv`` (one line), or None when it can.

    The kernel flies a :class:`SimDriver` with the steady flight model, no sensor noise, a constant
    water depth and a latency queue of at most ``Q_CAP`` commands; any current field (a field other
    than a UniformCurrent has each re-plan made by Python: the kernel hands that cycle back)."""
    if type(drv) is not SimDriver:
        return f"not a drivers.simdrvr.SimDriver but a {type(drv).__name__} (its methods may differ)"
    if drv._dynamic or drv.dyn_active:
        return "the dynamic flight model (the kernel flies the steady glide only)"
    if drv._noisy:
        return "sensor noise (the kernel's sense() has none)"
    if drv._depth_varies:
        return "a seafloor that varies (a callable water depth: the kernel takes it constant)"
    if len(drv.actuators.queue) > L.Q_CAP:
        return f"{len(drv.actuators.queue)} commands in the latency queue (the kernel holds {L.Q_CAP})"
    return None


def _queue(drv: SimDriver, Q: np.ndarray | None = None) -> np.ndarray:
    """Q (new, or ``Q`` overwritten): the latency queue, one row per [due s, {command: value}] (nan: not
    in that entry)."""
    if Q is None:
        Q = np.full((L.Q_CAP, L.Q_COLS), math.nan)
    else:
        Q.fill(math.nan)
    for r, (due, cmds) in enumerate(drv.actuators.queue):
        Q[r, L.Q_DUE] = due
        for k, val in cmds.items():  # c_de_oil_vol and c_ballast_pumped: the later one acts, as in apply()
            Q[r, _Q_COLUMN[k]] = val
    drv.D[L.Q_LEN] = len(drv.actuators.queue)
    return Q


def pack(drv: SimDriver, into: DriverArrays | None = None) -> DriverArrays:
    """The driver as :class:`DriverArrays` (``supported(drv)`` must be None): its own arrays, which the
    compiled functions fly in place, and the queue as ``Q`` (``into``: an earlier pack's Q to reuse)."""
    why = supported(drv)
    if why is not None:
        raise ValueError(f"drivers.kernel.pack: the kernel cannot fly this driver: {why}")
    Q = _queue(drv, into.Q if into is not None else None)
    drv.PLAN[L.PLAN_REQ, 0] = L.REQ_NONE  # no re-plan asked of Python (the request rows are the kernel's)
    return DriverArrays(drv.D, drv.P, drv.TA, drv.TF, drv.PLAN, Q, drv.current_points)


def unpack(arrays: DriverArrays, drv: SimDriver) -> None:
    """What the arrays hold apart from the driver's own state back into ``drv``: the latency queue (as
    Python keeps it: [due s, {command: value}]), the field's count of the points the kernel planned
    itself; the arrays of a copy of the driver into ``drv``'s."""
    if arrays.D is not drv.D:
        drv.D[:] = arrays.D
        drv.PLAN[:] = arrays.PLAN
    points = drv.current_points
    if points != arrays.points0 and type(drv._field) is UniformCurrent:
        # the points of the plans the kernel made itself, as velocity() counts them (in any other field
        # the kernel's plans were answered by velocity() calls, which counted their own)
        drv._field.calls += points - arrays.points0
    arrays.points0 = points
    queue: list[list[Any]] = []
    for row in arrays.Q[:int(drv.D[L.Q_LEN])].tolist():
        queue.append([row[L.Q_DUE], {name: row[c] for c, name in _Q_NAMES if row[c] == row[c]}])
    drv.actuators.queue[:] = queue  # the same list object (the runner may hold it)

