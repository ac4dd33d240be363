"""Quick yo figures: the vehicle fit's median depth rate and pitch, turning points, and the speeds
between deepest points as the paper measured them -- the same for a real log and a simulated record.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["yo_medians", "turning_points", "paper_speeds"]


def yo_medians(t_s, depth_m, pitch_rad, lo_m: float = 5.0, hi_m: float = 38.0,
               min_rate_mps: float = 0.05) -> dict[str, float]:
    """Median depth rate (m/s, + down) and pitch (deg) on dives and climbs between lo_m and hi_m."""
    t, z, p = (np.asarray(a, dtype=float) for a in (t_s, depth_m, pitch_rad))
    w = np.gradient(z, t)
    mid = (z > lo_m) & (z < hi_m)
    dive = mid & (w > min_rate_mps)
    climb = mid & (w < -min_rate_mps)
    if not dive.any() or not climb.any():
        raise ValueError(f"profile has no dives or no climbs between {lo_m} and {hi_m} m")
    return {
        "dive_rate_mps": float(np.median(w[dive])),
        "climb_rate_mps": float(np.median(w[climb])),
        "dive_pitch_deg": float(np.degrees(np.median(p[dive]))),
        "climb_pitch_deg": float(np.degrees(np.median(p[climb]))),
    }


def turning_points(depth_m, split_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the deepest (below split_m) and shallowest (above split_m) points of each yo."""
    z = np.asarray(depth_m, dtype=float)
    i = np.arange(1, len(z) - 1)
    deep = i[(z[i] >= z[i - 1]) & (z[i] > z[i + 1]) & (z[i] > split_m)]
    shallow = i[(z[i] <= z[i - 1]) & (z[i] < z[i + 1]) & (z[i] < split_m)]
    return deep, shallow


def paper_speeds(t_s, depth_m, pitch_rad, x_m, y_m, split_m: float, dr_aoa_rad: float = 0.0,
                 min_pitch_rad: float = math.radians(5.0)) -> dict[str, float]:
    """Speeds between the first and last deepest points, as the paper measured them.

    ``true_mps``: straight-line true horizontal distance / time (zero current:
    through-water speed). ``dr_mps``: dead-reckoned horizontal speed
    |depth rate| / tan(|pitch| + dr_aoa_rad) from the SENSED depth and pitch
    (zero where |pitch| < min_pitch_rad, as a DR does near inflections),
    averaged over the same time.
    """
    t, z, p, x, y = (np.asarray(a, dtype=float) for a in (t_s, depth_m, pitch_rad, x_m, y_m))
    deep, shallow = turning_points(z, split_m)
    if len(deep) < 3:
        raise ValueError("need at least three deepest points to measure a speed")
    a, b = deep[1], deep[-1]
    dt = np.diff(t)
    w = np.diff(z) / dt
    pm = np.abs(0.5 * (p[1:] + p[:-1]))
    ok = pm > min_pitch_rad
    dr = np.where(ok, np.abs(w) / np.tan(np.where(ok, pm + dr_aoa_rad, 1.0)), 0.0)
    span = t[b] - t[a]
    return {
        "true_mps": float(math.hypot(x[b] - x[a], y[b] - y[a]) / span),
        "dr_mps": float(np.sum((dr * dt)[a:b]) / span),
        "deep_turn_m": float(np.median(z[deep[1:]])),
        "shallow_turn_m": float(np.median(z[shallow[1:]])) if len(shallow) > 1 else float("nan"),
    }
