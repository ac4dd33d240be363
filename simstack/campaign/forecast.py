"""Forecast sources: what the planner sees, kept apart from the truth the driver flies in.

Why two fields: the paper plans and flies in the same jet, so its glider only
meets the guidance error. At sea the forecast is never the ocean; a campaign
simulation must let the planner see one field and the glider meet another.

A :class:`ForecastSource` answers one question -- "which forecast does the
pilot have at field time ``now_s``?" -- with a :class:`Forecast` (the field,
its issue time and the field-time span it covers). Two sources:

* :class:`TruthWithError`: the truth with a seeded forecast-error model
  (:class:`ForecastErrorField`: a time shift, a spatial offset, a speed factor
  and a smooth, divergence-free random eddy field), issued once before departure;
* :class:`IssuedForecasts`: a sequence of forecasts, each with an issue time
  and a ``CurrentField`` *factory* (anything that builds a field: the
  analytic jet with other parameters, or a gridded file reader); the newest
  issued at or before ``now`` is used.

Coverage: a forecast (or the truth) built from files covers only its time
span. ``Forecast.check_covers`` raises :class:`ForecastCoverageError` before
anything is flown when a plan needs field times outside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

import numpy as np

from simstack.errors import UserError
from simstack.ocean.base import CurrentField

DAY_S = 86_400.0

#: builds a fresh field (its own ``calls`` counter); for files: opens the file
FieldFactory = Callable[[], CurrentField]


class ForecastCoverageError(UserError):
    """A forecast (or truth) that does not cover the field times a campaign needs."""


def field_time_range(field: CurrentField) -> tuple[float, float]:
    """The field-time span (s) a field covers: its ``time_range_s`` if it has one, else all time.

    Analytic fields (the jet) cover all time; a gridded field read from files
    is expected to say its span as ``time_range_s = (t_first, t_last)``.
    """
    tr = getattr(field, "time_range_s", None)
    if tr is None:
        tr = getattr(field, "time_span_s", None)  # simstack.ocean.GriddedCurrent
    if tr is None:
        return -math.inf, math.inf
    a, b = float(tr[0]), float(tr[1])
    return a, b


@dataclass
class Forecast:
    """One forecast: the field the planner sees, when it was issued, what it covers (field time, s)."""

    field: CurrentField
    issued_s: float
    label: str
    valid_from_s: float = -math.inf
    valid_to_s: float = math.inf

    def check_covers(self, t0_s: float, t1_s: float, what: str) -> None:
        """Raise :class:`ForecastCoverageError` unless [t0_s, t1_s] lies in the covered span."""
        f_lo, f_hi = field_time_range(self.field)
        lo, hi = max(self.valid_from_s, f_lo), min(self.valid_to_s, f_hi)
        if t0_s < lo or t1_s > hi:
            raise ForecastCoverageError(
                f"forecast {self.label} (issued day {self.issued_s / DAY_S:.3f}) covers field days "
                f"{lo / DAY_S:.3f} to {hi / DAY_S:.3f}, but {what} needs days {t0_s / DAY_S:.3f} to "
                f"{t1_s / DAY_S:.3f}")


class ForecastSource(Protocol):
    """Which forecast the pilot has at field time ``now_s`` (s)."""

    def at(self, now_s: float) -> Forecast: ...

    def describe(self) -> str: ...


# ---------------------------------------------------------------------------
# the forecast-error model
# ---------------------------------------------------------------------------

class EddyNoise(CurrentField):
    """A smooth, steady, divergence-free random current: the curl of a sum of random Fourier modes.

    Stream function psi = sum_j a_j sin(k_j . x + p_j), u = -dpsi/dy, v = dpsi/dx,
    with wavelengths near ``scale_m`` (0.7-1.5 x), random directions and phases
    from ``seed``; the amplitudes are set so the RMS speed is ``rms_mps``.
    Why divergence-free: ocean mesoscale errors are eddies, not sources.
    """

    def __init__(self, rms_mps: float, scale_m: float, seed: int, n_modes: int = 12) -> None:
        super().__init__()
        if not (math.isfinite(rms_mps) and rms_mps >= 0):
            raise ValueError(f"noise rms must be >= 0 m/s, got {rms_mps!r}")
        if not (math.isfinite(scale_m) and scale_m > 0):
            raise ValueError(f"noise scale must be a positive length in m, got {scale_m!r}")
        rng = np.random.default_rng(int(seed))
        lam = scale_m * rng.uniform(0.7, 1.5, n_modes)
        ang = rng.uniform(0.0, 2 * math.pi, n_modes)
        kmag = 2 * math.pi / lam
        self.kx, self.ky = kmag * np.cos(ang), kmag * np.sin(ang)
        self.phase = rng.uniform(0.0, 2 * math.pi, n_modes)
        # speed amplitude of mode j is a_j |k_j|; each mode's RMS speed is that / sqrt(2)
        w = rng.uniform(0.5, 1.0, n_modes)
        speed_amp = w * rms_mps * math.sqrt(2.0 / float(np.sum(w ** 2)))
        self.a = speed_amp / kmag
        self.rms_mps, self.scale_m, self.seed = float(rms_mps), float(scale_m), int(seed)

    def _velocity(self, x, y, z, t):
        arg = x[..., None] * self.kx + y[..., None] * self.ky + self.phase
        c = np.cos(arg)
        u = -np.sum(self.a * self.ky * c, axis=-1)
        v = np.sum(self.a * self.kx * c, axis=-1)
        return u, v

    def max_speed(self) -> float:
        return float(np.sum(np.abs(self.a) * np.hypot(self.kx, self.ky)))

    def __repr__(self) -> str:
        return f"EddyNoise(rms={self.rms_mps} m/s, scale={self.scale_m} m, seed={self.seed})"


class ForecastErrorField(CurrentField):
    """The truth as a forecast gets it wrong: ``speed_factor * truth(x - dx, y - dy, z, t + time_shift) + noise``.

    ``time_shift_s`` > 0: the forecast runs ahead (the jet's meanders, which
    travel east, appear further downstream); ``offset_m`` displaces the whole
    pattern (a jet axis forecast 10 km too far north: ``(0, 10e3)``);
    ``speed_factor`` scales the speeds (0.8: the forecast's jet is 20 % weak).
    """

    def __init__(self, truth: CurrentField, *, time_shift_s: float = 0.0, offset_m: tuple[float, float] = (0.0, 0.0),
                 speed_factor: float = 1.0, noise: CurrentField | None = None) -> None:
        super().__init__()
        for name, v in (("time_shift_s", time_shift_s), ("speed_factor", speed_factor), *zip(("dx", "dy"), offset_m)):
            if not math.isfinite(v):
                raise ValueError(f"forecast error {name} must be finite, got {v!r}")
        if speed_factor < 0:
            raise ValueError(f"forecast error speed_factor must be >= 0, got {speed_factor!r}")
        self.truth, self.noise = truth, noise
        self.time_shift_s, self.speed_factor = float(time_shift_s), float(speed_factor)
        self.dx, self.dy = float(offset_m[0]), float(offset_m[1])
        self.time_range_s = tuple(t - self.time_shift_s for t in field_time_range(truth))

    def _velocity(self, x, y, z, t):
        u, v = self.truth._velocity(x - self.dx, y - self.dy, z, t + self.time_shift_s)
        u, v = u * self.speed_factor, v * self.speed_factor
        if self.noise is not None:
            nu, nv = self.noise._velocity(x, y, z, t)
            u, v = u + nu, v + nv
        return u, v

    def max_speed(self) -> float:
        return self.speed_factor * self.truth.max_speed() + (self.noise.max_speed() if self.noise else 0.0)

    def __repr__(self) -> str:
        return (f"ForecastErrorField({self.truth!r}, time_shift={self.time_shift_s} s, offset=({self.dx}, {self.dy}) m, "
                f"speed_factor={self.speed_factor}, noise={self.noise!r})")


@dataclass
class TruthWithError:
    """The truth with a seeded forecast-error model, issued once (at ``issued_s``) for the whole campaign."""

    truth_factory: FieldFactory
    time_shift_s: float = 0.0
    offset_m: tuple[float, float] = (0.0, 0.0)
    speed_factor: float = 1.0
    noise_mps: float = 0.0
    noise_scale_m: float = 40_000.0
    seed: int = 0
    issued_s: float = -math.inf

    def __post_init__(self) -> None:
        if self.perfect:  # the truth itself, not a wrapper: the planner keeps its compiled kernel, bit for bit
            self._forecast = Forecast(self.truth_factory(), self.issued_s, "truth")
            return
        noise = EddyNoise(self.noise_mps, self.noise_scale_m, self.seed) if self.noise_mps > 0 else None
        self._forecast = Forecast(
            ForecastErrorField(self.truth_factory(), time_shift_s=self.time_shift_s, offset_m=self.offset_m,
                               speed_factor=self.speed_factor, noise=noise),
            self.issued_s, "truth-with-error")

    @property
    def perfect(self) -> bool:
        return (self.time_shift_s == 0 and tuple(self.offset_m) == (0.0, 0.0) and self.speed_factor == 1.0
                and self.noise_mps == 0)

    def at(self, now_s: float) -> Forecast:
        if now_s < self.issued_s:
            raise ForecastCoverageError(f"no forecast issued before field day {now_s / DAY_S:.3f} "
                                        f"(it is issued day {self.issued_s / DAY_S:.3f})")
        return self._forecast

    def describe(self) -> str:
        if self.perfect:
            return "forecast = truth (perfect forecast)"
        return (f"truth with error: time shift {self.time_shift_s / 3600:g} h, offset "
                f"({self.offset_m[0] / 1000:g}, {self.offset_m[1] / 1000:g}) km, speed x{self.speed_factor:g}, "
                f"eddy noise {self.noise_mps:g} m/s RMS at {self.noise_scale_m / 1000:g} km (seed {self.seed})")


@dataclass
class Issue:
    """One issued forecast: issue time (field s), a field factory, its label, what it covers (field s)."""

    issued_s: float
    factory: FieldFactory
    label: str
    valid_from_s: float = -math.inf
    valid_to_s: float = math.inf


class IssuedForecasts:
    """A sequence of forecasts; at ``now`` the newest issued at or before it is used.

    Each issue's field is built (``factory()``) when first asked for and kept,
    so a file is read once however many re-plans use it.
    """

    def __init__(self, issues: Sequence[Issue]) -> None:
        if not issues:
            raise ValueError("IssuedForecasts needs at least one issue")
        self.issues = sorted(issues, key=lambda i: i.issued_s)
        self._built: dict[int, Forecast] = {}

    def at(self, now_s: float) -> Forecast:
        k = None
        for j, iss in enumerate(self.issues):
            if iss.issued_s <= now_s:
                k = j
        if k is None:
            first = self.issues[0]
            raise ForecastCoverageError(f"no forecast issued before field day {now_s / DAY_S:.3f} (the first, "
                                        f"{first.label}, is issued day {first.issued_s / DAY_S:.3f})")
        if k not in self._built:
            iss = self.issues[k]
            self._built[k] = Forecast(iss.factory(), iss.issued_s, iss.label, iss.valid_from_s, iss.valid_to_s)
        return self._built[k]

    def describe(self) -> str:
        shown = self.issues if len(self.issues) <= 4 else [self.issues[0], self.issues[-1]]
        text = ", ".join(f"{i.label} (issued field day {i.issued_s / DAY_S:.4g})" for i in shown)
        return f"{len(self.issues)} issued forecasts, the newest before now used: " + (
            text if len(self.issues) <= 4 else text.replace(", ", ", ..., ", 1))
