"""The constants block ``P`` of a driver, made once at its start from :data:`drivers.kernel.layout.P_TABLE`.

Why here: the driver reads its constants as numbers (``drv._rho_g``), the compiled functions as
``P[RHO_G]``; the rows of the table that name an attribute are taken from it, the rest (the field,
the glide table) from the parts that hold them; the motors, the pitch oscillator and the battery
write their own blocks.
"""

from __future__ import annotations

import math
import weakref
from typing import Any

import numpy as np

from drivers.kernel import layout as L
from simstack.ocean import UniformCurrent

__all__ = ["constants", "table_columns", "table_constants"]

_TABLES: "weakref.WeakKeyDictionary[Any, tuple[np.ndarray, np.ndarray]]" = weakref.WeakKeyDictionary()


def table_columns(table: Any) -> tuple[np.ndarray, np.ndarray]:
    """(alpha, factor) of a glide table as arrays, made once per table (tables are shared, immutable)."""
    cols = _TABLES.get(table)
    if cols is None:
        cols = _TABLES[table] = (np.array(table.alpha, dtype=np.float64), np.array(table.factor, dtype=np.float64))
    return cols


def constants(drv: Any, P: np.ndarray) -> np.ndarray:
    """P of a :class:`drivers.simdrvr.SimDriver` (its ``_init_constants`` and parts made; the motors, the
    pitch oscillator and the battery wrote their own blocks)."""
    for i, f in enumerate(L.P_TABLE):
        if f.attr:
            v = getattr(drv, f.attr)
            P[i] = (1.0 if v else 0.0) if f.kind == "b" else v
    field = drv._field
    uniform = type(field) is UniformCurrent
    P[L.FIELD_KIND] = 0.0 if uniform else 1.0
    P[L.FIELD_U], P[L.FIELD_V] = (field.u, field.v) if uniform else (math.nan, math.nan)
    v = drv.vehicle
    P[L.COMMAND_LATENCY] = drv.actuators.command_latency_s
    P[L.GPS_MAX_DEPTH], P[L.GPS_ACQUIRE_S] = v.gps_max_depth_m, drv.env.gps_acquire_s
    P[L.ALT_MIN_DEPTH], P[L.ALT_RANGE], P[L.VACUUM] = v.altimeter_min_depth_m, v.altimeter_range_m, v.vacuum_inhg
    table_constants(P, drv.table)
    return P


def table_constants(P: np.ndarray, table: Any) -> None:
    """The glide table's scalars into P (its columns are TA / TF, :func:`table_columns`)."""
    P[L.MIN_PITCH], P[L.TAB_PITCH0], P[L.TAB_INV_STEP] = table.min_pitch_rad, table.pitch[0], table.inv_step
    P[L.TAB_N], P[L.TAB_GAMMA0] = table.n, table.gamma[0]
