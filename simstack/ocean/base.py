"""The current-field interface, the uniform field and the sum of fields."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


class EnvironmentLimit(Exception):
    """The world cannot go on for this vehicle: a point with no current data, or the glider on land.

    Why a class of its own: the Glider Simulator's runner ends the run with
    this reason (an event and the summary's ``end_reason``) instead of a
    traceback; the planner and the command line see a subclass of
    ``UserError`` (``simstack.ocean.gridded.OutsideField``)."""


class CurrentField(ABC):
    """A horizontal current that may vary with position, depth and time.

    Coordinates: x east (m), y north (m), z depth positive down (m), t in s
    since the field's epoch. Dimensionless fields (the paper's eqs 13-15) use
    the same interface with dimensionless numbers.

    ``calls`` counts evaluated points (a scalar call counts 1, an array call
    counts its broadcast size), which is what a scalar implementation like
    the paper's would count as "current model calls".
    """

    def __init__(self) -> None:
        self.calls = 0

    def velocity(
        self, x: ArrayLike, y: ArrayLike, z: ArrayLike, t: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Return the current (u east, v north) in m/s at the given points.

        Inputs broadcast against each other; outputs have the broadcast shape.
        """
        x, y, z, t = np.broadcast_arrays(
            np.asarray(x, dtype=float),
            np.asarray(y, dtype=float),
            np.asarray(z, dtype=float),
            np.asarray(t, dtype=float),
        )
        self.calls += x.size
        return self._velocity(x, y, z, t)

    @abstractmethod
    def _velocity(
        self, x: FloatArray, y: FloatArray, z: FloatArray, t: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Evaluate on already broadcast float arrays (no counting)."""

    def max_speed(self) -> float:
        """An upper bound of |current| over the whole domain (m/s).

        Used for admissible planner heuristics and for "current stronger than
        the vehicle" checks. ``inf`` if the field cannot bound itself.
        """
        return float("inf")

    def reset_calls(self) -> int:
        """Zero the call counter and return its previous value."""
        calls, self.calls = self.calls, 0
        return calls

    def __add__(self, other: "CurrentField") -> "SumField":
        return SumField(self, other)


class UniformCurrent(CurrentField):
    """The same current everywhere and always: the closed-form test case."""

    def __init__(self, u: float, v: float) -> None:
        super().__init__()
        if not (np.isfinite(u) and np.isfinite(v)):
            raise ValueError(f"uniform current must be finite, got u={u!r}, v={v!r}")
        self.u = float(u)
        self.v = float(v)

    def _velocity(self, x, y, z, t):
        return np.full(x.shape, self.u), np.full(x.shape, self.v)

    def max_speed(self) -> float:
        return float(np.hypot(self.u, self.v))

    def __repr__(self) -> str:
        return f"UniformCurrent(u={self.u}, v={self.v})"


class SumField(CurrentField):
    """The sum of several fields (e.g. the jet plus a wind-driven layer).

    Counts one call per point, like a single model would: the parts are
    evaluated without touching their own counters.
    """

    def __init__(self, *parts: CurrentField) -> None:
        super().__init__()
        if not parts:
            raise ValueError("SumField needs at least one field")
        flat: list[CurrentField] = []
        for p in parts:
            flat.extend(p.parts if isinstance(p, SumField) else [p])
        self.parts = tuple(flat)

    def _velocity(self, x, y, z, t):
        u = np.zeros(x.shape)
        v = np.zeros(x.shape)
        for p in self.parts:
            du, dv = p._velocity(x, y, z, t)
            u += du
            v += dv
        return u, v

    def max_speed(self) -> float:
        return float(sum(p.max_speed() for p in self.parts))

    def __repr__(self) -> str:
        return " + ".join(repr(p) for p in self.parts)
