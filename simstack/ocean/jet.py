"""The meandering jet of the paper (eqs 13-15) and its 3-D dimensional form.

The jet is a kinematic model of the Gulf Stream (Bower 1991; del Castillo
Negrete & Morrison 1993) used by the paper to test the planner and guidance:

    phi(x, y, t) = 1 - tanh( (y - B(t) cos(k(x - c t))) / sqrt(1 + k^2 B(t)^2 sin^2(k(x - c t))) )
    B(t) = B0 + eps cos(omega t + theta)
    u = -d phi / d y,   v = d phi / d x

The derivatives are analytic. Writing th = k(x - c t), D = sqrt(1 + k^2 B^2 sin^2 th)
and eta = (y - B cos th) / D:

    u = sech^2(eta) / D
    v = -sech^2(eta) * B k sin th * (1 + k^2 B^2 - k^2 B y cos th) / D^3

(the ``- k^2 B y cos th`` term is the one some public implementations drop;
it matters far from y = 0).

Section VI.C makes it dimensional: x' = x / 40 km, y' = y / 40 km,
t' = t / 3 days, and -- as pinned down in DESIGN.md -- the velocity of
eqs 13-15 is taken directly in m/s (not rescaled by 40 km / 3 d). A wind
driven surface layer (eqs 16-18) adds u_surface = W(t) max(1 - z / z_max, 0)
with W(t) = W0 cos(d omega t').
"""

from __future__ import annotations

import math

import numpy as np

from simstack.ocean.base import CurrentField, SumField

#: The paper's jet parameters (section VI.A).
PAPER_JET = dict(B0=1.2, eps=0.3, omega=0.4, theta=math.pi / 2, k=0.84, c=0.12)

#: Section VI.C scales: 40 km in x and y, 3 days in t.
LENGTH_SCALE_M = 40_000.0
TIME_SCALE_S = 3 * 86_400.0


class MeanderingJet(CurrentField):
    """The dimensionless meandering jet, eqs 13-15 (inputs and outputs dimensionless).

    ``z`` is accepted and ignored: the jet is depth independent.
    """

    def __init__(
        self,
        B0: float = PAPER_JET["B0"],
        eps: float = PAPER_JET["eps"],
        omega: float = PAPER_JET["omega"],
        theta: float = PAPER_JET["theta"],
        k: float = PAPER_JET["k"],
        c: float = PAPER_JET["c"],
    ) -> None:
        super().__init__()
        self.B0, self.eps, self.omega, self.theta, self.k, self.c = B0, eps, omega, theta, k, c

    def amplitude(self, t):
        """Meander amplitude B(t), eq 14."""
        return self.B0 + self.eps * np.cos(self.omega * t + self.theta)

    def stream_function(self, x, y, t):
        """phi(x, y, t), eq 13 (for tests and plots; not counted as a call)."""
        x, y, t = (np.asarray(a, dtype=float) for a in (x, y, t))
        B = self.amplitude(t)
        th = self.k * (x - self.c * t)
        D = np.sqrt(1.0 + (self.k * B * np.sin(th)) ** 2)
        return 1.0 - np.tanh((y - B * np.cos(th)) / D)

    def _velocity(self, x, y, z, t):
        return self._uv(x, y, t)

    def _uv(self, x, y, t):
        k = self.k
        B = self.amplitude(t)
        th = k * (x - self.c * t)
        s = np.sin(th)
        co = np.cos(th)
        D2 = 1.0 + (k * B * s) ** 2
        D = np.sqrt(D2)
        eta = (y - B * co) / D
        sech2 = 1.0 / np.cosh(eta) ** 2
        u = sech2 / D
        v = -sech2 * B * k * s * (1.0 + (k * B) ** 2 - k * k * B * y * co) / (D2 * D)
        return u, v

    def max_speed(self) -> float:
        """A global bound of |(u, v)| over all x, y, t (dimensionless).

        The planner's admissible heuristic rests on this number, so it must
        never be below the true maximum. The speed depends on (x, y, t) only
        through the amplitude B (within B0 +- eps), the phase th and eta; with
        p = k B sin th, q = k^2 B cos th and D^2 = 1 + p^2 the components
        above reduce to (see :func:`jet_speed`)

            |(u, v)|^2 = sech^4(eta) [ (1 - p^2 q eta / D^3)^2 + (p q eta / D^3)^2 ],

        which is 1 on the axis (eta = 0), even under (th, eta) -> (-th, eta)
        and (pi - th, -eta), and dies as sech^4 for large |eta| (the bracket
        grows only like eta^2): the box B in [B0 - |eps|, B0 + |eps|],
        th in [0, pi/2], |eta| <= 20 holds the maximum of the whole plane --
        also for a steady jet (omega = 0) and far from the axis.

        A small bounded optimisation finds it: a coarse grid of the box
        (5 x 46 x 401 points), then a bounded pattern search from each of the
        best few grid points (a 9^3 grid that follows the peak and halves).
        The result, padded by 2 % for any peak the coarse grid might have
        under-sampled, is cached on the instance. (The earlier version took
        the maximum of a dense 26-million-point sample, padded by 2 %: 0.2 GB
        and ~1 s per jet; this one is a few tens of ms and ~1e-5 above it:
        the dense sample had missed the peak by that much.)
        """
        if not hasattr(self, "_max_speed"):
            self._max_speed = 1.02 * _max_jet_speed(self.k, self.B0 - abs(self.eps), self.B0 + abs(self.eps))
        return self._max_speed

    def __repr__(self) -> str:
        return (
            f"MeanderingJet(B0={self.B0}, eps={self.eps}, omega={self.omega}, "
            f"theta={self.theta:.4f}, k={self.k}, c={self.c})"
        )


def jet_speed(B, th, eta, k: float):
    """|(u, v)| of eqs 13-15 as a function of (B, th, eta) (dimensionless, broadcasting).

    From u = sech^2(eta) / D and v = -sech^2(eta) p (D - q eta) / D^2 (p = k B
    sin th, q = k^2 B cos th, D^2 = 1 + p^2; the y of v's last term written as
    eta D + B cos th): |(u, v)|^2 = sech^4(eta) [(1 - p^2 r)^2 + (p r)^2] with
    r = q eta / D^3. Tests hold it against the velocity of (x, y, t).
    """
    B, th, eta = (np.asarray(a, dtype=float) for a in (B, th, eta))
    p = k * B * np.sin(th)
    q = k * k * B * np.cos(th)
    D2 = 1.0 + p * p
    r = q * eta / (D2 * np.sqrt(D2))
    sech2 = 1.0 / np.cosh(eta) ** 2
    return sech2 * np.hypot(1.0 - p * p * r, p * r)


def _max_jet_speed(k: float, B_lo: float, B_hi: float, n_starts: int = 8, n_rounds: int = 60) -> float:
    """max of :func:`jet_speed` over B in [B_lo, B_hi], th in [0, pi/2], |eta| <= 20.

    A coarse grid, then from each of the ``n_starts`` best grid points a
    bounded pattern search: a 9^3 grid over +- ``half`` around the best point
    so far (clipped to the box), re-centred on that grid's best; ``half``
    halves only when the best is inside the grid (on its edge the grid moves
    instead, following a ridge). Every round keeps the best value seen, so the
    result is never below the coarse grid's maximum."""
    lo = np.array([B_lo, 0.0, -20.0])
    hi = np.array([B_hi, math.pi / 2, 20.0])
    axes = [np.linspace(a, b, n) for a, b, n in zip(lo, hi, (5, 46, 401))]
    grid = np.meshgrid(*axes, indexing="ij")
    s = jet_speed(*grid, k)
    best = float(s.max())
    cell = (hi - lo) / np.array([4, 45, 400])
    for flat in np.argsort(s, axis=None)[::-1][:n_starts]:
        x = np.array([g.flat[flat] for g in grid])
        half = cell.copy()
        for _ in range(n_rounds):
            pts = [np.clip(np.linspace(c - h, c + h, 9), a, b) for c, h, a, b in zip(x, half, lo, hi)]
            ss = jet_speed(*np.meshgrid(*pts, indexing="ij"), k)
            idx = np.unravel_index(int(np.argmax(ss)), ss.shape)
            x = np.array([p[i] for p, i in zip(pts, idx)])
            best = max(best, float(ss[idx]))
            on_edge = [i in (0, 8) and a < xi < b for i, xi, a, b in zip(idx, x, lo, hi)]
            half = np.where(on_edge, half, half / 2.0)
    return best


class DimensionalJet(CurrentField):
    """The jet of eqs 13-15 on dimensional axes (m, s), velocity directly in m/s.

    x' = x / length_scale_m, y' = y / length_scale_m, t' = t / time_scale_s.
    """

    def __init__(
        self,
        jet: MeanderingJet | None = None,
        length_scale_m: float = LENGTH_SCALE_M,
        time_scale_s: float = TIME_SCALE_S,
    ) -> None:
        super().__init__()
        self.jet = jet or MeanderingJet()
        self.length_scale_m = float(length_scale_m)
        self.time_scale_s = float(time_scale_s)

    def _velocity(self, x, y, z, t):
        L = self.length_scale_m
        return self.jet._uv(x / L, y / L, t / self.time_scale_s)

    def max_speed(self) -> float:
        return self.jet.max_speed()

    def __repr__(self) -> str:
        return f"DimensionalJet(L={self.length_scale_m} m, T={self.time_scale_s} s)"


class WindSurfaceLayer(CurrentField):
    """Wind-driven eastward surface current, eqs 16-17.

    u = W0 cos(d omega t / time_scale_s) * max(1 - z / z_max_m, 0), v = 0.
    Positive W is a tail wind for an eastbound glider, negative a head wind.
    """

    def __init__(
        self,
        W0_mps: float = 0.5,
        d: float = 2.0,
        omega: float = PAPER_JET["omega"],
        z_max_m: float = 15.0,
        time_scale_s: float = TIME_SCALE_S,
    ) -> None:
        super().__init__()
        if z_max_m <= 0:
            raise ValueError(f"z_max_m must be positive, got {z_max_m}")
        self.W0_mps, self.d, self.omega = float(W0_mps), float(d), float(omega)
        self.z_max_m, self.time_scale_s = float(z_max_m), float(time_scale_s)

    def _velocity(self, x, y, z, t):
        W = self.W0_mps * np.cos(self.d * self.omega * t / self.time_scale_s)
        u = W * np.maximum(1.0 - z / self.z_max_m, 0.0)
        return u, np.zeros(x.shape)

    def max_speed(self) -> float:
        # z < 0 (above the surface) is not physical; bound for z >= 0.
        return abs(self.W0_mps)

    def __repr__(self) -> str:
        return f"WindSurfaceLayer(W0={self.W0_mps} m/s, d={self.d}, z_max={self.z_max_m} m)"


def paper_3d_jet() -> SumField:
    """The current of section VI.C (eqs 16-18): dimensional jet + wind layer."""
    return SumField(DimensionalJet(), WindSurfaceLayer())
