"""The planner's hot path: one edge's TRAVELTIME with the current evaluated inline.

A*TVE evaluates thousands of edges, each a few dozen current evaluations.
Going through ``CurrentField.velocity`` costs microseconds of numpy overhead
per point; here the known fields (uniform, the meandering jet in any scale,
the wind surface layer, and sums of them) are compiled into a small table of
parts and evaluated with scalar ``math`` inside the same loop as the step-size
control. The scheme is exactly ``traveltime.element_travel_time`` (same
evaluation points, same accept/reject logic, same passes per dive for either
depth profile, same counts; tests check it).

If numba is installed the kernel is compiled to machine code (about 50×
faster; compiled once and cached in ``__pycache__``); otherwise -- or with
the environment variable ``SIMSTACK_NO_NUMBA=1`` -- the same Python function
runs as is. The caller adds
the returned point count to the field's ``calls`` so the current-model count
stays what a scalar implementation would report.
"""

from __future__ import annotations

import math
import types
from dataclasses import dataclass

import numpy as np

from simstack.jit import njit, numba_enabled
from simstack.ocean.base import CurrentField, SumField, UniformCurrent
from simstack.ocean.jet import DimensionalJet, MeanderingJet, WindSurfaceLayer
from simstack.planner.traveltime import DEFAULT_DEPTH_PROFILE, SPEED_TOL, TIME_PASSES, n_passes

#: The kernels run compiled (numba there and not switched off with SIMSTACK_NO_NUMBA=1).
HAVE_NUMBA = numba_enabled()

PART_UNIFORM, PART_JET, PART_WIND = 0, 1, 2

#: False (the analytic fields): only the last depth-profile pass decides passability (a failed pass hands
#: L / V on). True for gridded fields (``grid_kernels``): a failed pass makes the edge impassable. Why:
#: on real data (HYCOM off Cape Hatteras, a 0.56 m/s cross-current below 70 m) the distance-linear
#: pass fails, the L / V guess then makes the dive too slow to reach that depth and the edge looked
#: passable although the glider, diving at its real rate, cannot hold the track there (solve_ivp of the
#: time-linear dive, tests/test_gridded_plan.py). A compile-time constant: the analytic kernels are unchanged.
EVERY_PASS_DECIDES = False

@dataclass(frozen=True)
class CompiledField:
    """A field as a table: ``codes`` (parts,) and ``params`` (parts, 8) -- or, for ``kind`` "grid",
    the packed grid of :mod:`simstack.ocean.grid_kernel`."""

    codes: np.ndarray
    params: np.ndarray
    kind: str = "analytic"


def _jet_row(jet: MeanderingJet, L: float, T: float) -> list[float]:
    return [L, T, jet.B0, jet.eps, jet.omega, jet.theta, jet.k, jet.c]


def compile_field(field: CurrentField) -> CompiledField | None:
    """The table form of a known field, or None (then use the generic path)."""
    grid = getattr(field, "codes", None), getattr(field, "params", None)
    if getattr(field, "grid_kernel", False) and grid[0] is not None:
        return CompiledField(grid[0], grid[1], "grid")
    parts = field.parts if isinstance(field, SumField) else (field,)
    codes, rows = [], []
    for p in parts:
        if type(p) is UniformCurrent:
            codes.append(PART_UNIFORM)
            rows.append([p.u, p.v, 0, 0, 0, 0, 0, 0])
        elif type(p) is MeanderingJet:
            codes.append(PART_JET)
            rows.append(_jet_row(p, 1.0, 1.0))
        elif type(p) is DimensionalJet and type(p.jet) is MeanderingJet:
            codes.append(PART_JET)
            rows.append(_jet_row(p.jet, p.length_scale_m, p.time_scale_s))
        elif type(p) is WindSurfaceLayer:
            codes.append(PART_WIND)
            rows.append([p.W0_mps, p.d, p.omega, p.z_max_m, p.time_scale_s, 0, 0, 0])
        else:
            return None
    return CompiledField(np.array(codes, dtype=np.int64), np.array(rows, dtype=np.float64))


@njit
def _current(codes, params, x, y, z, t):
    """(u, v) of the compiled field; the same arithmetic as simstack.ocean."""
    u = 0.0
    v = 0.0
    for i in range(codes.shape[0]):
        c = codes[i]
        if c == 0:
            u += params[i, 0]
            v += params[i, 1]
        elif c == 1:
            L = params[i, 0]
            xd = x / L
            yd = y / L
            td = t / params[i, 1]
            k = params[i, 6]
            B = params[i, 2] + params[i, 3] * math.cos(params[i, 4] * td + params[i, 5])
            th = k * (xd - params[i, 7] * td)
            s = math.sin(th)
            co = math.cos(th)
            kBs = k * B * s
            D2 = 1.0 + kBs * kBs
            D = math.sqrt(D2)
            eta = (yd - B * co) / D
            ch = math.cosh(eta)
            sech2 = 1.0 / (ch * ch)
            kB = k * B
            u += sech2 / D
            v += -sech2 * B * k * s * (1.0 + kB * kB - k * k * B * yd * co) / (D2 * D)
        else:
            W = params[i, 0] * math.cos(params[i, 1] * params[i, 2] * t / params[i, 4])
            w = 1.0 - z / params[i, 3]
            if w < 0.0:
                w = 0.0
            u += W * w
    return u, v


@njit
def _speed(cu, cv, ex, ey, V):
    cp = ex * cu + ey * cv
    disc = cp * cp + V * V - (cu * cu + cv * cv)
    if disc < 0.0:
        return -math.inf
    v = cp + math.sqrt(disc)
    return 0.0 if v <= SPEED_TOL * V else v  # rounding residue (see traveltime.SPEED_TOL); a NaN stays NaN


@njit
def _edge_time(codes, params, x0, y0, x1, y1, t0, V, zc, zd, n, h0, h_min, h_max, eps, tau, npass):
    """(travel time s or inf, current points evaluated) of one element in n dives, npass passes each.

    Pass 1 runs the depth linearly in distance, pass p > 1 linearly in time
    over pass p - 1's dive duration (``traveltime._segment``)."""
    dx = x1 - x0
    dy = y1 - y0
    elen = math.sqrt(dx * dx + dy * dy)
    ex = dx / elen
    ey = dy / elen
    seg_len = elen / n
    dz = zd - zc
    tl = 0.0
    calls = 0
    for k in range(n):
        f0 = k / n
        tau0 = tl
        cu0, cv0 = _current(codes, params, x0 + f0 * dx, y0 + f0 * dy, zc, t0 + tau0)
        calls += 1
        v_start0 = _speed(cu0, cv0, ex, ey, V)
        if not v_start0 > 0.0:
            return math.inf, calls
        t_dive = 0.0
        for p in range(npass):
            cu = cu0
            cv = cv0
            v_start = v_start0
            tl = tau0
            s = 0.0
            h = h0
            failed = False
            while True:
                last = h >= 1.0 - s
                if last:
                    hs = 1.0 - s
                    s_end = 1.0
                else:
                    hs = h
                    s_end = s + hs
                ds = hs * seg_len
                f = (k + s_end) / n
                tr = tl + ds / v_start
                if p == 0:
                    z = zc + dz * s_end
                else:
                    z = zc + dz * min(1.0, (tr - tau0) / t_dive)
                eu, ev = _current(codes, params, x0 + f * dx, y0 + f * dy, z, t0 + tr)
                calls += 1
                v_end = _speed(eu, ev, ex, ey, V)
                mu = 0.5 * (cu + eu)
                mv = 0.5 * (cv + ev)
                v_impr = _speed(mu, mv, ex, ey, V)
                if not (v_end > 0.0 and v_impr > 0.0):
                    failed = True
                    break
                du = eu - cu
                dv = ev - cv
                err = max(abs(v_start - v_impr), 0.5 * math.sqrt(du * du + dv * dv))
                if err == 0.0:
                    h = h_max
                else:
                    h = max(h_min, min(h_max, tau * hs * math.sqrt(eps / err)))
                if err < eps or h == h_min:
                    tl = tl + ds / v_impr
                    if last:
                        break
                    s = s_end
                    cu = eu
                    cv = ev
                    v_start = v_end
            if failed:
                if p == npass - 1 or EVERY_PASS_DECIDES:
                    return math.inf, calls
                t_dive = seg_len / V
            else:
                t_dive = tl - tau0
    return tl, calls


@njit
def _edge_time_cfg(codes, params, cfg, x0, y0, x1, y1, t0):
    """``_edge_time`` with the fixed arguments packed into ``cfg`` = [V, zc, zd, n, h0, h_min,
    h_max, eps, tau, npass]: fewer arguments, so a call from Python costs less dispatch."""
    return _edge_time(codes, params, x0, y0, x1, y1, t0, cfg[0], cfg[1], cfg[2], int(cfg[3]),
                      cfg[4], cfg[5], cfg[6], cfg[7], cfg[8], int(cfg[9]))


@njit
def _edges_from(codes, params, x0, y0, xs, ys, t0, V, zc, zd, n, h0, h_min, h_max, eps, tau, npass, out):
    """Travel times of edges from (x0, y0) to each (xs[i], ys[i]) into ``out``; total points."""
    calls = 0
    for i in range(xs.shape[0]):
        tt, c = _edge_time(codes, params, x0, y0, xs[i], ys[i], t0, V, zc, zd, n, h0, h_min, h_max, eps, tau,
                           npass)
        out[i] = tt
        calls += c
    return calls


def _python(f):
    """The plain-Python function behind a numba dispatcher (the kernel uncompiled)."""
    return getattr(f, "py_func", f)


def _rebind(f, name: str, **swap):
    """Kernel ``f``'s very source compiled with some globals swapped (e.g. ``_current`` -> the grid's).

    Why: the gridded field runs the same step-size control, accept/reject
    logic and counts as the analytic one -- one source, not a copy. The new
    function gets its own name, so numba caches it apart from the original."""
    py = _python(f)
    g = dict(py.__globals__)
    g.update(swap)
    nf = types.FunctionType(py.__code__, g, name, py.__defaults__, py.__closure__)
    nf.__qualname__ = name
    return njit(nf)


_GRID_KERNELS = None


def grid_kernels():
    """(edge_time, edge_time_cfg, edges_from) evaluating a packed grid (compiled on first use)."""
    global _GRID_KERNELS
    if _GRID_KERNELS is None:
        from simstack.ocean.grid_kernel import grid_current

        et = _rebind(_edge_time, "_grid_edge_time", _current=grid_current, EVERY_PASS_DECIDES=True)
        et_cfg = _rebind(_edge_time_cfg, "_grid_edge_time_cfg", _edge_time=et)
        many = _rebind(_edges_from, "_grid_edges_from", _edge_time=et)
        _GRID_KERNELS = (et, et_cfg, many)
    return _GRID_KERNELS


class EdgeCost:
    """TRAVELTIME of planner edges for one field, vehicle and dive band.

    ``__call__(x0, y0, x1, y1, t0) -> float`` (s, inf if impassable) for one
    edge; ``many(x0, y0, xs, ys, t0) -> array`` for several edges from one
    vertex. Counts cost-function calls here and current points on the field.
    ``compiled=False`` runs the kernels' Python source (for tests; the inline
    current stays compiled if numba is there). ``depth_profile`` ``"time"`` or
    ``"distance"`` (``simstack.planner.traveltime``).
    """

    def __init__(self, field: CurrentField, v_mps: float, climb_to_m: float, dive_to_m: float,
                 n_segments: int, accuracy: dict, compiled: bool = True,
                 depth_profile: str = DEFAULT_DEPTH_PROFILE, time_passes: int = TIME_PASSES) -> None:
        cf = compile_field(field)
        if cf is None:
            raise TypeError(f"no inline kernel for field {field!r}")
        self.field = field
        self.cf = cf
        self.depth_profile = depth_profile
        npass = n_passes(field, float(climb_to_m), float(dive_to_m), depth_profile, time_passes)
        self.args = (float(v_mps), float(climb_to_m), float(dive_to_m), int(n_segments),
                     float(accuracy["h0"]), float(accuracy["h_min"]), float(accuracy["h_max"]),
                     float(accuracy["eps"]), float(accuracy["tau"]), npass)
        self.cfg = np.array(self.args, dtype=np.float64)
        one, one_cfg, many = grid_kernels() if cf.kind == "grid" else (_edge_time, _edge_time_cfg, _edges_from)
        self._one = one if compiled else _python(one)
        self._one_cfg = one_cfg if compiled else _python(one_cfg)
        self._many = many if compiled else _python(many)
        self.cost_function_calls = 0
        self._warm_up()

    def _warm_up(self) -> None:
        """Compile (or load from numba's cache) both kernels now, outside any timing; not counted."""
        one = np.ones(1)
        self._many(self.cf.codes, self.cf.params, 0.0, 0.0, one, one, 0.0, *self.args, np.empty(1))
        self._one(self.cf.codes, self.cf.params, 0.0, 0.0, 1.0, 1.0, 0.0, *self.args)
        self._one_cfg(self.cf.codes, self.cf.params, self.cfg, 0.0, 0.0, 1.0, 1.0, 0.0)

    def raw(self):
        """(kernel, codes, params, cfg) for a hot loop that calls
        ``kernel(codes, params, cfg, x0, y0, x1, y1, t0) -> (time, points)`` itself; the
        caller must then add the points to ``field.calls`` and the edges to
        ``cost_function_calls`` (``add_counts``)."""
        return self._one_cfg, self.cf.codes, self.cf.params, self.cfg

    def add_counts(self, edges: int, points: int) -> None:
        self.cost_function_calls += int(edges)
        self.field.calls += int(points)

    def __call__(self, x0: float, y0: float, x1: float, y1: float, t0: float) -> float:
        tt, calls = self._one_cfg(self.cf.codes, self.cf.params, self.cfg, float(x0), float(y0), float(x1),
                                  float(y1), float(t0))
        self.field.calls += int(calls)
        self.cost_function_calls += 1
        return float(tt)

    def leg(self, x0: float, y0: float, x1: float, y1: float, t0: float, n_segments: int) -> float:
        """One element with its own number of dives (smoothing's long legs)."""
        args = (self.args[0], self.args[1], self.args[2], int(n_segments)) + self.args[4:]
        tt, calls = self._one(self.cf.codes, self.cf.params, float(x0), float(y0), float(x1), float(y1),
                              float(t0), *args)
        self.field.calls += int(calls)
        self.cost_function_calls += 1
        return float(tt)

    def many(self, x0: float, y0: float, xs: np.ndarray, ys: np.ndarray, t0: float) -> np.ndarray:
        xs = np.ascontiguousarray(xs, dtype=np.float64)
        ys = np.ascontiguousarray(ys, dtype=np.float64)
        out = np.empty(xs.shape[0])
        calls = self._many(self.cf.codes, self.cf.params, float(x0), float(y0), xs, ys, float(t0), *self.args, out)
        self.field.calls += int(calls)
        self.cost_function_calls += xs.shape[0]
        return out
