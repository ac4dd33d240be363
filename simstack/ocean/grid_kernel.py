"""Linear interpolation of a gridded current in x, y, z, t: one compiled kernel.

Why flat arrays: the planner's edge cost (``simstack.planner.fastcost``)
evaluates a field as ``_current(codes, params, x, y, z, t)`` with an int64
table and a float64 table. A grid packed the same way (sizes and offsets in
``codes``, axes, u, v and the water mask in ``params``) runs inside that very
kernel without copying or Python calls per point; ``GriddedCurrent.velocity``
uses the same function through a vectorised loop, so there is one
implementation of the interpolation.

Layout of ``codes`` (int64): ``[nx, ny, nz, nt, off_x, off_y, off_z, off_t,
off_u, off_v, off_water]``; ``params`` holds the ascending axes x (m), y (m),
z (m, positive down), t (s), then u and v as (nt, nz, ny, nx) C-order and the
(ny, nx) water mask as 1.0/0.0.

Rules (``status``): 0 inside; 1 outside x/y; 2 deeper than the deepest level;
3 outside the time span; 4 on land (all four horizontal corners of the cell
are land / no data). Above the top level the top level's value holds; a
single level is depth-independent, a single time steady. Land nodes carry a
zero current (the coast), so a cell with some water corners mixes towards
zero -- the usual land treatment (Parcels, OpenDrift).
"""

from __future__ import annotations

import math

import numpy as np

from simstack.jit import njit

OK, OUTSIDE_XY, OUTSIDE_Z, OUTSIDE_T, ON_LAND = 0, 1, 2, 3, 4
STATUS_TEXT = {OUTSIDE_XY: "outside the grid", OUTSIDE_Z: "deeper than the deepest level",
               OUTSIDE_T: "outside the time span", ON_LAND: "on land (or outside the data's coverage)"}


@njit
def _bracket(params, off, n, v):
    """(i, w, ok): v lies in [a[i], a[i+1]] with weight w on a[i+1] (binary search on the ascending axis)."""
    if n == 1:
        return 0, 0.0, True
    lo = params[off]
    hi = params[off + n - 1]
    if not (v >= lo and v <= hi):
        return 0, 0.0, False
    a = 0
    b = n - 1
    while b - a > 1:
        m = (a + b) // 2
        if params[off + m] <= v:
            a = m
        else:
            b = m
    x0 = params[off + a]
    return a, (v - x0) / (params[off + a + 1] - x0), True


@njit
def grid_uv(codes, params, x, y, z, t):
    """(u, v, status) of the packed grid at one point; u = v = nan unless status == 0."""
    nx = codes[0]
    ny = codes[1]
    nz = codes[2]
    nt = codes[3]
    nan = math.nan
    i, wx, okx = _bracket(params, codes[4], nx, x)
    j, wy, oky = _bracket(params, codes[5], ny, y)
    if not (okx and oky):
        return nan, nan, 1
    # depth: above the top level hold the top value, below the deepest refuse
    k = 0
    wz = 0.0
    if nz > 1:
        oz = codes[6]
        if z <= params[oz]:
            k = 0
            wz = 0.0
        else:
            k, wz, okz = _bracket(params, oz, nz, z)
            if not okz:
                return nan, nan, 2
    n = 0
    wt = 0.0
    if nt > 1:
        n, wt, okt = _bracket(params, codes[7], nt, t)
        if not okt:
            return nan, nan, 3
    ow = codes[10]
    i1 = i + 1 if nx > 1 else i
    j1 = j + 1 if ny > 1 else j
    w00 = params[ow + j * nx + i]
    w10 = params[ow + j * nx + i1]
    w01 = params[ow + j1 * nx + i]
    w11 = params[ow + j1 * nx + i1]
    if w00 + w10 + w01 + w11 == 0.0:
        return nan, nan, 4
    ou = codes[8]
    ov = codes[9]
    u = 0.0
    v = 0.0
    plane = ny * nx
    for dn in range(2):
        ft = (1.0 - wt) if dn == 0 else wt
        if ft == 0.0:
            continue
        nn = n + dn
        for dk in range(2):
            fz = (1.0 - wz) if dk == 0 else wz
            if fz == 0.0:
                continue
            kk = k + dk
            base = (nn * nz + kk) * plane
            f = ft * fz
            a00 = base + j * nx + i
            a10 = base + j * nx + i1
            a01 = base + j1 * nx + i
            a11 = base + j1 * nx + i1
            c00 = (1.0 - wx) * (1.0 - wy)
            c10 = wx * (1.0 - wy)
            c01 = (1.0 - wx) * wy
            c11 = wx * wy
            u += f * (c00 * params[ou + a00] + c10 * params[ou + a10] + c01 * params[ou + a01]
                      + c11 * params[ou + a11])
            v += f * (c00 * params[ov + a00] + c10 * params[ov + a10] + c01 * params[ov + a01]
                      + c11 * params[ov + a11])
    return u, v, 0


@njit
def grid_uv_many(codes, params, x, y, z, t, u, v, status):
    """``grid_uv`` over flat arrays (outputs filled in place); returns the number of bad points."""
    bad = 0
    for p in range(x.shape[0]):
        a, b, s = grid_uv(codes, params, x[p], y[p], z[p], t[p])
        u[p] = a
        v[p] = b
        status[p] = s
        if s != 0:
            bad += 1
    return bad


@njit
def grid_current(codes, params, x, y, z, t):
    """(u, v) for the planner's kernel: nan where the point is not in the field (the edge is then impassable)."""
    u, v, s = grid_uv(codes, params, x, y, z, t)
    return u, v


def pack(x_m, y_m, z_m, t_s, u, v, water) -> tuple[np.ndarray, np.ndarray]:
    """(codes, params) of a grid: axes ascending, u/v (nt, nz, ny, nx), water (ny, nx) bool."""
    parts = [np.asarray(a, dtype=np.float64).ravel() for a in (x_m, y_m, z_m, t_s, u, v, water)]
    offs = np.cumsum([0] + [len(p) for p in parts[:-1]])
    codes = np.array([len(parts[0]), len(parts[1]), len(parts[2]), len(parts[3]), *offs], dtype=np.int64)
    return codes, np.ascontiguousarray(np.concatenate(parts))


@njit
def grid_bottom(codes, params, bottom, x, y):
    """Water depth (m) at (x, y): 0 if the nearest node is land or the point is outside the grid, else the
    bottom depths of the cell's water corners, bilinear weights renormalised over them. ``bottom`` (ny, nx)
    flat, 0 on land. The driver calls this every sub-step (seafloor, altimeter)."""
    nx = codes[0]
    ny = codes[1]
    i, wx, okx = _bracket(params, codes[4], nx, x)
    j, wy, oky = _bracket(params, codes[5], ny, y)
    if not (okx and oky):
        return 0.0
    ow = codes[10]
    i1 = i + 1 if nx > 1 else i
    j1 = j + 1 if ny > 1 else j
    ni = i1 if wx > 0.5 else i
    nj = j1 if wy > 0.5 else j
    if params[ow + nj * nx + ni] == 0.0:
        return 0.0
    num = 0.0
    den = 0.0
    for dj in range(2):
        jj = j1 if dj == 1 else j
        fy = wy if dj == 1 else 1.0 - wy
        for di in range(2):
            ii = i1 if di == 1 else i
            fx = wx if di == 1 else 1.0 - wx
            if params[ow + jj * nx + ii] != 0.0:
                w = fx * fy
                num += w * bottom[jj * nx + ii]
                den += w
    if den == 0.0:
        return 0.0
    return num / den
