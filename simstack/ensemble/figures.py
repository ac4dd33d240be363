"""The ensemble's two pictures, from its Dataset (matplotlib, Agg: no display needed).

* :func:`plot_arrival_map` -- the arrival-probability map: where the members
  really were when their dead reckoning reached the last DR waypoint, as the
  fraction of members per cell, with the goal and the arrival circle;
* :func:`plot_spread` -- the spread: true end positions with the 2-sigma
  ellipse, the distribution of the distance to the goal, and of the DR error
  (the dead-reckoned ends lie tens of km away -- the DR knows no current --
  so they get their own panel rather than squeezing the true ones to a dot).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _km(v) -> np.ndarray:
    return np.asarray(v, dtype=float) / 1000.0


def plot_arrival_map(ds, path: str | Path) -> Path:
    """PNG of ``arrival_probability`` about the goal; returns the path."""
    path = Path(path)
    gx, gy, r = ds.attrs["goal_x_m"], ds.attrs["goal_y_m"], ds.attrs["arrival_radius_m"]
    p = np.asarray(ds["arrival_probability"].values, dtype=float)
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    x, y = _km(ds["x"].values), _km(ds["y"].values)
    mesh = ax.pcolormesh(x, y, np.where(p > 0, p, np.nan), shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="fraction of members arriving in the cell")
    ax.add_patch(plt.Circle((gx / 1000, gy / 1000), r / 1000, fill=False, color="red", lw=1.5,
                            label=f"arrival radius {r / 1000:g} km"))
    ax.plot(gx / 1000, gy / 1000, "r*", ms=14, label="goal")
    pa = ds.attrs.get("summary_arrival_probability")
    ax.set_title(f"{ds.attrs.get('title', 'ensemble')}: P(arrive within {r / 1000:g} km) = "
                 + (f"{pa:.2f}" if pa is not None else "n/a"), fontsize=10)
    ax.set_xlabel("x east (km)")
    ax.set_ylabel("y north (km)")
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_spread(ds, path: str | Path) -> Path:
    """PNG: true end positions with the 2-sigma ellipse; histograms of the goal error and the DR error."""
    path = Path(path)
    ok = np.asarray(ds["completed"].values, dtype=bool)
    ex, ey = _km(ds["end_x_m"].values)[ok], _km(ds["end_y_m"].values)[ok]
    gx, gy = ds.attrs["goal_x_m"] / 1000, ds.attrs["goal_y_m"] / 1000
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(15, 4.8))
    a1.plot(ex, ey, "o", ms=4, alpha=0.7, label="true end (surfacing)")
    a1.plot(gx, gy, "r*", ms=14, label="goal")
    if len(ex) >= 3:
        c = np.cov(np.vstack([ex, ey]))
        w, v = np.linalg.eigh(c)
        th = np.linspace(0, 2 * math.pi, 100)
        ell = (v @ (2.0 * np.sqrt(np.maximum(w, 0))[:, None] * np.vstack([np.cos(th), np.sin(th)])))
        a1.plot(ex.mean() + ell[0], ey.mean() + ell[1], "k--", lw=1, label="2-sigma ellipse (true)")
    spread = ds.attrs.get("summary_end_spread_m")
    a1.set_title(f"end positions: {int(ok.sum())} of {len(ok)} members"
                 + (f", spread {spread / 1000:.2f} km rms" if spread is not None else ""), fontsize=10)
    a1.set_xlabel("x east (km)")
    a1.set_ylabel("y north (km)")
    a1.set_aspect("equal", adjustable="datalim")
    a1.legend(fontsize=8)
    ge = _km(ds["goal_error_m"].values)[ok]
    a2.hist(ge[np.isfinite(ge)], bins=max(5, min(30, len(ge) // 2)), color="tab:blue", alpha=0.8)
    a2.axvline(ds.attrs["arrival_radius_m"] / 1000, color="red", lw=1.5, label="arrival radius")
    a2.set_xlabel("distance from the goal at the surfacing (km)")
    a2.set_ylabel("members")
    a2.legend(fontsize=8)
    de = _km(ds["dr_error_m"].values)[ok]
    a3.hist(de[np.isfinite(de)], bins=max(5, min(30, len(de) // 2)), color="tab:orange", alpha=0.8)
    a3.set_xlabel("DR error at the surfacing: dead-reckoned to true position (km)")
    a3.set_ylabel("members")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
