"""The angle of attack a Slocum's firmware assumes in its dead reckoning (``u_angle_of_attack``).

Why: the glider dead-reckons ``m_speed = |dz/dt| / tan(|m_pitch| + |aoa|)``
(``simstack.control.dead_reckoning``). With ``aoa`` 0 the body axis is taken
for the flight path and the DR runs ahead of the truth (our paper glider:
0.420 against 0.381 m/s, +10 %). A real glider's firmware (with
``u_calc_angle_of_attack`` 1) works the angle out from the glide: comet's
own logs show ``u_angle_of_attack`` changing with pitch, median -0.042 rad
diving and +0.044 climbing, clipped at +-0.105 (6 deg).

What reproduces it: the steady-glide balance of lift and drag, the flight
path steeper than the body by ``aoa``: ``tan(|pitch| + aoa) = D / L``
with lift linear in ``aoa`` and a constant drag coefficient, i.e.

    tan(|pitch| + aoa) * aoa = k          (k = C_D / (dC_L/d aoa))

one number per glider. comet: k = 0.0229, fitted on
``comet-2019-222-02-154.dbd`` (median absolute error 0.0014 rad), checked on
``222-02-156`` and ``218-00-034`` which it never saw (0.0016, 0.0015 rad);
fitted per file, k comes out 0.0229, 0.0228, 0.0228. The paper's glider:
its Table gives a DR speed below the truth (0.342 vs 0.382 m/s), i.e. its
firmware assumed *more* angle than the glide has; :data:`PAPER_K` is the k
whose estimate at its 26 deg servo pitch makes ``simstack tactical`` report
DR 0.342 m/s from the unchanged physics (``u_angle_of_attack`` 0.0878 rad).

Behind a flag: :data:`FIRMWARE_AOA` off leaves every run as it was (the
golden records stay bit-identical); :func:`flight_settings` is what a
vehicle preset adds to its ``flight_settings`` when the flag is on.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["AOA_CLIP_RAD", "COMET_K", "PAPER_K", "FIRMWARE_AOA", "firmware_aoa", "fit_aoa_k", "flight_settings"]

#: The firmware's clip of its estimate (comet's logs: +-0.1047 rad = 6 deg).
AOA_CLIP_RAD = math.radians(6.0)

#: comet's k, fitted on comet-2019-222-02-154.dbd (tests/test_aoa.py refits it and checks other files).
COMET_K = 0.0229

#: The u_angle_of_attack (rad) with which our paper glider's `simstack tactical` gives DR 0.342 m/s
#: (the paper's Table; the true speed stays 0.3805 m/s), at its servo pitch of 26 deg.
PAPER_DR_AOA_RAD = 0.0878
PAPER_PITCH_RAD = math.radians(26.0)
PAPER_K = math.tan(PAPER_PITCH_RAD + PAPER_DR_AOA_RAD) * PAPER_DR_AOA_RAD

#: On: the presets dead-reckon with their firmware's angle of attack (off: u_angle_of_attack 0, as before).
FIRMWARE_AOA = True

_K = {"comet": COMET_K, "paper": PAPER_K, "paper_glider": PAPER_K}
#: Typical glide pitch of each preset (rad): comet's logs (median |m_pitch| 0.445), the paper's 26 deg.
_PITCH = {"comet": 0.445, "paper": PAPER_PITCH_RAD, "paper_glider": PAPER_PITCH_RAD}


def firmware_aoa(pitch_rad: Any, k: float = COMET_K, clip_rad: float = AOA_CLIP_RAD) -> Any:
    """The firmware's angle of attack (rad, the sign of the pitch: negative diving) for ``pitch_rad``.

    Solves ``tan(|pitch| + a) a = k`` for a >= 0 (Newton from 0.04 rad,
    converged to 1e-12 in a few steps), clipped at ``clip_rad``.
    """
    th = np.abs(np.asarray(pitch_rad, dtype=float))
    a = np.full_like(th, 0.04)
    for _ in range(50):
        c = np.cos(th + a)
        f = np.tan(th + a) * a - k
        a_new = np.clip(a - f / (np.tan(th + a) + a / (c * c)), 0.0, math.pi / 2 - th - 1e-9)
        if np.all(np.abs(a_new - a) < 1e-13):
            a = a_new
            break
        a = a_new
    out = np.sign(np.asarray(pitch_rad, dtype=float)) * np.minimum(a, clip_rad)
    return float(out) if out.ndim == 0 else out


def fit_aoa_k(pitch_rad: Any, aoa_rad: Any) -> float:
    """k of :func:`firmware_aoa` that best explains a logged ``u_angle_of_attack`` (least absolute error)."""
    from scipy.optimize import minimize_scalar

    p = np.asarray(pitch_rad, dtype=float)
    y = np.asarray(aoa_rad, dtype=float)
    ok = np.isfinite(p) & np.isfinite(y)
    if ok.sum() < 10:
        raise ValueError(f"fit_aoa_k: {int(ok.sum())} usable samples; need at least 10")
    def err(k: float) -> float:
        return float(np.mean(np.abs(firmware_aoa(p[ok], k) - y[ok])))

    grid = np.geomspace(1e-4, 0.3, 61)  # the error is not unimodal over decades (the clip): bracket first
    i = int(np.argmin([err(k) for k in grid]))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    res = minimize_scalar(err, bounds=(lo, hi), method="bounded", options={"xatol": 1e-7})
    return float(res.x)


def flight_settings(vehicle_name: str, enabled: bool | None = None) -> dict[str, float]:
    """What the preset ``vehicle_name`` adds to its ``flight_settings``: ``u_angle_of_attack`` as the
    firmware estimates it at the preset's typical pitch, or nothing while :data:`FIRMWARE_AOA` is off."""
    on = FIRMWARE_AOA if enabled is None else enabled
    if not on or vehicle_name not in _K:
        return {}
    return {"u_angle_of_attack": abs(firmware_aoa(_PITCH[vehicle_name], _K[vehicle_name]))}
