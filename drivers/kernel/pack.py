"""A :class:`drivers.simdrvr.SimDriver` into the flat arrays of :mod:`drivers.kernel.layout` and back.

Why: the compiled cycle flies the driver's own arrays (``D``, ``P``, ``PLAN``, ``Q``: the driver's
state is those arrays, its attributes views of them); nothing is copied.

``supported(drv)`` says why the kernel cannot fly a driver (None: it can).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from drivers.kernel import layout as L
from drivers.simdrvr import SimDriver
from simstack.ocean import UniformCurrent

__all__ = ["DriverArrays", "supported", "pack", "unpack"]

@dataclass
class DriverArrays:
    """The driver as arrays: its own state ``D``, constants ``P``, glide table columns ``TA`` (alpha) /
    ``TF`` (factor), current plan ``PLAN`` and latency queue ``Q``; ``points0``: its field points
    counted when packed."""

    D: np.ndarray
    P: np.ndarray
    TA: np.ndarray
    TF: np.ndarray
    PLAN: np.ndarray
    Q: np.ndarray
    points0: int = 0


def supported(drv: Any) -> str | None:
    """Why the kernel cannot fly ``drv`` (one line), or None when it can.

    The kernel flies a :class:`SimDriver` without sensor noise over a constant water depth, in any
    current field (a field other than a UniformCurrent has each re-plan made by Python)."""
    if type(drv) is not SimDriver:
        return f"not a drivers.simdrvr.SimDriver but a {type(drv).__name__} (its methods may differ)"
    if drv._noisy:
        return "sensor noise (the kernel's sense() has none)"
    if drv._depth_varies:
        return "a seafloor that varies (a callable water depth: the kernel takes it constant)"
    return None


def pack(drv: SimDriver, into: DriverArrays | None = None) -> DriverArrays:
    """The driver as :class:`DriverArrays` (``supported(drv)`` must be None): its own arrays, which the
    compiled functions fly in place, and the queue as ``Q`` (``into``: an earlier pack's Q to reuse)."""
    why = supported(drv)
    if why is not None:
        raise ValueError(f"drivers.kernel.pack: the kernel cannot fly this driver: {why}")
    drv.PLAN[L.PLAN_REQ, 0] = L.REQ_NONE  # no re-plan asked of Python (the request rows are the kernel's)
    return DriverArrays(drv.D, drv.P, drv.TA, drv.TF, drv.PLAN, drv.Q, drv.current_points)


def unpack(arrays: DriverArrays, drv: SimDriver) -> None:
    """After the compiled engine flew the arrays: the field's count of the points the kernel planned
    itself (a UniformCurrent's, as its ``velocity`` would count them); arrays of another driver (a
    copy) into ``drv``'s own."""
    if arrays.D is not drv.D:
        drv.D[:] = arrays.D
        drv.PLAN[:] = arrays.PLAN
        drv.actuators.Q = arrays.Q.copy()
    points = drv.current_points
    if points != arrays.points0 and type(drv._field) is UniformCurrent:
        drv._field.calls += points - arrays.points0
    arrays.points0 = points
