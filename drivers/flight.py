"""Steady-state glide model of a Slocum glider (Merckelbach et al. 2019).

Source: L. Merckelbach, A. Berger, G. Krahmann, M. Dengler, J. R. Carpenter,
"A dynamic flight model for Slocum gliders and implications for turbulence
microstructure measurements", J. Atmos. Oceanic Technol. 36 (2019); the
steady-state variant is the one of the PyPI package ``gliderflight``
(``SteadyStateGliderModel``), re-implemented here in plain floats for speed.

Forces (SI units: N, m, s, kg, Pa, rad)::

    F_B = g rho (V_g (1 - epsilon p + alpha_T (T - T_0)) + V_bp)  buoyancy
    F_g = m_g g                                                   weight
    q   = 1/2 rho S U^2                                           dynamic pressure * area
    L   = q (a_w + a_h) alpha                                     lift
    D   = q (C_d0 + C_d1 alpha^2)                                 drag (parasitic + induced)

with the glide angle gamma = pitch + alpha (both negative on a dive: the path
is steeper than the body axis, which is why a dead reckoning that takes the
body pitch for the path angle mis-estimates the horizontal speed). The force
balance along and across the path gives

    alpha = (C_d0 + C_d1 alpha^2) / ((a_w + a_h) tan(pitch + alpha))      (i)
    U^2   = 2 (F_B - F_g) sin(pitch + alpha) / (rho S (C_d0 + C_d1 alpha^2))  (ii)

(i) depends on the pitch only, so it is solved once for a table of pitches
(:class:`GlideTable`) and interpolated: no nonlinear solve in the hot path.
(ii) is then explicit. Where (i) has no solution below the stall angle (the
pitch is flatter than ``min_pitch_rad``, ~9 deg, or points against the
buoyancy) the glider stalls: its velocity goes linearly in the pitch from
the flattest steady glide (at min_pitch_rad) to sinking or rising broadside,
w = sqrt(2 |F_B - F_g| / (rho C_dv S_v)) with no horizontal speed, reached at
zero pitch and kept beyond: continuous, so that sub-steps converge.

Parameter estimates as in gliderflight: a_w = 2 pi AR / (2 + sqrt(AR^2 (1 +
tan^2 Omega) + 4)) (wing lift slope), C_d1 = a_w^2 / (pi e AR) + C_d1,hull.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# the dynamic model's accelerations (one definition, compiled; re-exported for the studies)
from drivers.kernel.dynamic_k import dynamic_accel, inverse_mass_matrix, lift_drag_coefficients  # noqa: F401

G = 9.81  #: gravity, m/s^2 (as in gliderflight)


def wing_lift_slope(aspect_ratio: float, sweep_rad: float) -> float:
    """a_w (1/rad) of a swept wing (the gliderflight parameterisation)."""
    return 2 * math.pi * aspect_ratio / (
        2 + math.sqrt(aspect_ratio**2 * (1 + math.tan(sweep_rad) ** 2) + 4)
    )


def induced_drag_coefficient(aw: float, oswald: float, aspect_ratio: float, cd1_hull: float) -> float:
    """C_d1 (1/rad^2) = a_w^2 / (pi e AR) + C_d1,hull."""
    return aw**2 / (math.pi * oswald * aspect_ratio) + cd1_hull


@dataclass(frozen=True)
class GlideSolution:
    """The steady glide at one (net buoyancy, pitch)."""

    speed_mps: float  #: U, speed through water along the path
    glide_angle_rad: float  #: gamma, path angle, + nose up / climbing
    aoa_rad: float  #: alpha, angle of attack
    w_mps: float  #: vertical speed, + DOWN (depth rate)
    u_horizontal_mps: float  #: horizontal speed through water
    stalled: bool


class GlideTable:
    """Angle of attack alpha(|pitch|) from eq. (i), tabulated on a uniform pitch grid.

    ``min_pitch_rad`` is the flattest pitch for which (i) has a solution
    with alpha below the stall angle ``stall_aoa_rad`` (the lift law is
    linear only for small alpha; found by bisection); below it the glider stalls. The table is solved
    once with a bracketing Newton-free bisection (robust, ~60 iterations per
    node, a few ms for the whole table).
    """

    def __init__(self, cd0: float, cd1: float, lift_slope: float, n: int = 721,
                 max_pitch_rad: float = math.radians(80.0),
                 stall_aoa_rad: float = math.radians(15.0)) -> None:
        if cd0 <= 0 or cd1 < 0 or lift_slope <= 0:
            raise ValueError(f"need Cd0 > 0, Cd1 >= 0, a_w + a_h > 0; got {cd0}, {cd1}, {lift_slope}")
        if not 0 < stall_aoa_rad < math.pi / 4:
            raise ValueError(f"stall angle of attack must be in (0, 45 deg), got {stall_aoa_rad} rad")
        self.cd0, self.cd1, self.a = float(cd0), float(cd1), float(lift_slope)
        self.stall_aoa_rad = float(stall_aoa_rad)
        self.min_pitch_rad = self._min_pitch()
        lo = self.min_pitch_rad
        self.max_pitch_rad = float(max_pitch_rad)
        self.n = n
        self.step = (self.max_pitch_rad - lo) / (n - 1)
        self.inv_step = 1.0 / self.step
        self.pitch = [lo + i * self.step for i in range(n)]
        self.alpha = [self.solve_alpha(p) for p in self.pitch]
        # factor f = sin(|pitch| + alpha) / (Cd0 + Cd1 alpha^2): U^2 = 2 |B| f / (rho S)
        self.factor = [math.sin(p + a) / (cd0 + cd1 * a * a) for p, a in zip(self.pitch, self.alpha)]
        self.gamma = [p + a for p, a in zip(self.pitch, self.alpha)]

    def residual(self, alpha: float, pitch: float) -> float:
        """alpha tan(pitch + alpha) (a_w + a_h) - (Cd0 + Cd1 alpha^2) (zero at the solution)."""
        return alpha * math.tan(pitch + alpha) * self.a - (self.cd0 + self.cd1 * alpha * alpha)

    def _root(self, pitch: float) -> float | None:
        """Smallest positive alpha solving (i) at ``pitch`` > 0 (None if none below the stall angle)."""
        hi_lim = min(math.pi / 2 - pitch - 1e-9, self.stall_aoa_rad)
        # scan for the first sign change (the residual starts negative at alpha = 0)
        prev_a = 0.0
        k = 400
        for i in range(1, k + 1):
            a = hi_lim * i / k
            r = self.residual(a, pitch)
            if r >= 0.0:
                lo, hi = prev_a, a
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    if self.residual(mid, pitch) < 0.0:
                        lo = mid
                    else:
                        hi = mid
                return 0.5 * (lo + hi)
            prev_a = a
        return None

    def _min_pitch(self) -> float:
        """Flattest pitch with a steady glide (bisection on existence)."""
        lo, hi = 0.0, math.radians(45.0)
        if self._root(hi) is None:
            raise ValueError("no steady glide even at 45 deg pitch: check Cd0, Cd1, lift slope")
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            if self._root(mid) is None:
                lo = mid
            else:
                hi = mid
        return hi

    def solve_alpha(self, pitch_abs: float) -> float:
        """alpha (rad, > 0) at |pitch| (rad) by root finding (slow path; the table uses it)."""
        r = self._root(pitch_abs)
        if r is None:
            raise ValueError(f"no steady glide at pitch {math.degrees(pitch_abs):.3f} deg")
        return r

    def lookup(self, pitch_abs: float) -> tuple[float, float]:
        """(alpha, factor) at |pitch| by linear interpolation; caller checks min_pitch_rad."""
        s = (pitch_abs - self.pitch[0]) * self.inv_step
        if s >= self.n - 1:
            return self.alpha[-1], self.factor[-1]
        i = int(s)
        f = s - i
        a0 = self.alpha[i]
        f0 = self.factor[i]
        return a0 + f * (self.alpha[i + 1] - a0), f0 + f * (self.factor[i + 1] - f0)


def glide_tuple(table: GlideTable, net_buoyancy_n: float, pitch_rad: float, rho: float,
                area_m2: float, broadside_cd_area_m2: float) -> tuple[float, float, float, float, float, bool]:
    """(U, gamma, alpha, w, u_horizontal, stalled): :func:`steady_glide` as a plain tuple, by
    :func:`drivers.kernel.glide_k.glide_tuple` (the driver's own definition)."""
    from drivers.kernel import glide_k
    from drivers.kernel import layout as L
    from drivers.kernel.constants import table_columns, table_constants

    P = np.zeros(L.P_SIZE)
    table_constants(P, table)
    P[L.RHO], P[L.S], P[L.SV] = rho, area_m2, broadside_cd_area_m2
    TA, TF = table_columns(table)
    U, gamma, alpha, w, uh, stalled = glide_k.glide_tuple(P, TA, TF, net_buoyancy_n, pitch_rad)
    return U, gamma, alpha, w, uh, stalled != 0.0


def steady_glide(table: GlideTable, net_buoyancy_n: float, pitch_rad: float, rho: float,
                 area_m2: float, broadside_cd_area_m2: float) -> GlideSolution:
    """The steady glide for net buoyancy F_B - F_g (N, + up) and pitch (rad, + nose up).

    Eq. (ii) when the pitch is steep enough and has the sign of the buoyancy;
    otherwise the broadside stall w = -sign(B) sqrt(2 |B| / (rho C_dv S_v)).
    """
    return GlideSolution(*glide_tuple(table, net_buoyancy_n, pitch_rad, rho, area_m2, broadside_cd_area_m2))

