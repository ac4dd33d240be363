"""The truth a member flies in: the forecast current, perturbed by the member's seed.

The plan and the DR list are built on the forecast (the scenario's current);
each member flies in a "truth" that differs from it the way a forecast is
wrong: the jet's phase theta (eq 14) shifted, its meander amplitude B0
scaled, and a random eddy field added (:class:`EddyNoise`). With a
perturbation of zero the truth is the forecast and every member of a
forecast-only ensemble lands where the single run does.

Every parameter may be an array over members (shape ``(M,)``; the noise
coefficients ``(M, K)``): the fields then evaluate all members at once at
positions of shape ``(M,)`` (the vectorised Simple Simulator,
:mod:`simstack.ensemble.simple_batch`).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from simstack.errors import UserError
from simstack.ocean.base import CurrentField, SumField
from simstack.planner.scenario import make_current

from .spec import ForecastPerturbation

DAY_S = 86_400.0


class EddyNoise(CurrentField):
    """A random, divergence-free, depth-independent current: K travelling stream-function modes.

    psi = sum_k a_k cos(kx_k x + ky_k y - w_k t + p_k);  u = -dpsi/dy, v = dpsi/dx
    (x, y in m, t in s of field time, u, v in m/s). Divergence-free, so it
    moves water around like eddies rather than piling it up. Coefficient
    arrays have shape (..., K); the leading shape broadcasts against the
    points (one member: (K,); M members: (M, K) with points of shape (M,)).
    """

    def __init__(self, kx: np.ndarray, ky: np.ndarray, w: np.ndarray, phase: np.ndarray, a: np.ndarray) -> None:
        super().__init__()
        self.kx, self.ky, self.w, self.phase, self.a = (np.asarray(v, dtype=float) for v in (kx, ky, w, phase, a))

    @classmethod
    def draw(cls, seed: int, rms_mps: float, modes: int, wavelength_m: float, period_s: float) -> "EddyNoise":
        """K modes of wavelength ``wavelength_m`` in random directions, periods within 0.5-1.5 x ``period_s``.

        Each mode's velocity amplitude a |k| is rms_mps * sqrt(2 / K), so the
        field's rms speed is ``rms_mps`` (K independent sinusoids).
        """
        rng = np.random.default_rng(seed)
        k = 2.0 * math.pi / wavelength_m
        ang = rng.uniform(0.0, 2.0 * math.pi, modes)
        w = 2.0 * math.pi / (period_s * rng.uniform(0.5, 1.5, modes)) * rng.choice([-1.0, 1.0], modes)
        phase = rng.uniform(0.0, 2.0 * math.pi, modes)
        a = np.full(modes, rms_mps * math.sqrt(2.0 / modes) / k)
        return cls(k * np.cos(ang), k * np.sin(ang), w, phase, a)

    @classmethod
    def stack(cls, fields: Sequence["EddyNoise"]) -> "EddyNoise":
        """M single-member fields -> one field over members (coefficients (M, K))."""
        return cls(*(np.stack([getattr(f, n) for f in fields]) for n in ("kx", "ky", "w", "phase", "a")))

    def _velocity(self, x, y, z, t):
        arg = self.kx * x[..., None] + self.ky * y[..., None] - self.w * t[..., None] + self.phase
        s = np.sin(arg)
        return (self.a * self.ky * s).sum(axis=-1), (-self.a * self.kx * s).sum(axis=-1)

    def max_speed(self) -> float:
        return float(np.max(np.sum(np.abs(self.a) * np.hypot(self.kx, self.ky), axis=-1)))

    def __repr__(self) -> str:
        return f"EddyNoise({self.a.shape[-1]} modes)"


def perturbed_current(current: dict[str, Any], forecast: ForecastPerturbation, member: dict[str, Any]) -> CurrentField:
    """The truth for one member: the scenario's ``[current]`` with the member's phase, amplitude and noise."""
    return _truth(current, forecast, np.float64(member["phase_offset_rad"]), np.float64(member["amplitude_factor"]),
                  [int(member["perturbation_seed"])], batch=False)


def perturbed_current_batch(current: dict[str, Any], forecast: ForecastPerturbation,
                            members: Sequence[dict[str, Any]]) -> CurrentField:
    """All members' truths as one field over members: evaluate it at points of shape (M,)."""
    phase = np.array([m["phase_offset_rad"] for m in members], dtype=float)
    amp = np.array([m["amplitude_factor"] for m in members], dtype=float)
    return _truth(current, forecast, phase, amp, [int(m["perturbation_seed"]) for m in members], batch=True)


def _truth(current: dict[str, Any], forecast: ForecastPerturbation, phase, amp, seeds: list[int],
           batch: bool) -> CurrentField:
    spec = dict(current)
    jet_like = spec["model"] in ("paper_3d_jet", "meandering_jet")
    if not jet_like and (forecast.phase_sd_rad or forecast.amplitude_sd):
        raise UserError(f"a {spec['model']} current has no jet phase or amplitude to perturb: "
                        "set [forecast] phase_sd_rad and amplitude_sd to 0 (noise_mps works on any current)")
    if jet_like and (forecast.phase_sd_rad or forecast.amplitude_sd or batch):
        from simstack.ocean.jet import PAPER_JET

        spec["theta"] = spec.get("theta", PAPER_JET["theta"]) + phase
        spec["B0"] = spec.get("B0", PAPER_JET["B0"]) * amp
    field = make_current(spec)
    if forecast.noise_mps:
        if spec["model"] == "meandering_jet":
            raise UserError("eddy noise is in m/s: use it with a dimensional current (paper_3d_jet, uniform)")
        parts = [EddyNoise.draw(s, forecast.noise_mps, forecast.noise_modes, 1000.0 * forecast.noise_wavelength_km,
                                DAY_S * forecast.noise_period_d) for s in seeds]
        noise = EddyNoise.stack(parts) if batch else parts[0]
        field = SumField(field, noise)
    return field
