"""Values on one lat/lon grid carried linearly onto another: a curvilinear grid onto a regular one,
a staggered V grid onto U's nodes. Linear on a triangulation of the source nodes; NaN (land, no
data) propagates from any corner, so land stays land and the seabed stays where it is.
"""

from __future__ import annotations

import numpy as np

from simstack.ocean import validate
from simstack.ocean.cf import CurrentsError


def grid_barycentric(points: np.ndarray, simplices: np.ndarray, lon1: np.ndarray, lat1: np.ndarray):
    """(flat node index, (n, 3) triangle corners, (n, 3) weights) of every node of the grid lon1 x lat1
    (ascending axes) inside a triangle -- each triangle's bounding box of nodes tested, all at once.

    Why not scipy's ``find_simplex``: its barycentric transforms took 7 s for the 6 000 triangles of a
    51 x 64 HYCOM grid (float32 axes make slivers), on every read of a curvilinear file."""
    P = points[simplices]  # (m, 3, 2)
    dx, dy = float(np.min(np.diff(lon1))), float(np.min(np.diff(lat1)))
    ex, ey = 1e-9 * dx, 1e-9 * dy
    i0 = np.searchsorted(lon1, P[..., 0].min(axis=1) - ex, "left")
    i1 = np.searchsorted(lon1, P[..., 0].max(axis=1) + ex, "right") - 1
    j0 = np.searchsorted(lat1, P[..., 1].min(axis=1) - ey, "left")
    j1 = np.searchsorted(lat1, P[..., 1].max(axis=1) + ey, "right") - 1
    ni, nj = np.maximum(i1 - i0 + 1, 0), np.maximum(j1 - j0 + 1, 0)
    cnt = ni * nj
    t = np.repeat(np.arange(len(P)), cnt)
    k = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    ii, jj = i0[t] + k % ni[t], j0[t] + k // ni[t]
    px, py = lon1[ii], lat1[jj]
    (ax, ay), (bx, by), (cx, cy) = (P[t, q].T for q in range(3))
    det = (by - cy) * (ax - cx) + (cx - bx) * (ay - cy)
    ok = np.abs(det) > 1e-12 * abs(dx * dy)  # slivers of no area hold no node of their own
    d = np.where(ok, det, 1.0)
    w0 = ((by - cy) * (px - cx) + (cx - bx) * (py - cy)) / d
    w1 = ((cy - ay) * (px - cx) + (ax - cx) * (py - cy)) / d
    w = np.stack([w0, w1, 1.0 - w0 - w1], axis=1)
    ok &= (w >= -1e-9).all(axis=1)
    flat = jj * len(lon1) + ii
    nodes, first = np.unique(flat[ok], return_index=True)  # a node on a shared side: one triangle's
    sel = np.flatnonzero(ok)[first]
    return nodes, simplices[t[sel]], np.clip(w[sel], 0.0, 1.0)


def weighted(vals: np.ndarray, nodes, corners, w, n: int) -> np.ndarray:
    """(rows, n): each row of ``vals`` (rows, source nodes) at the target nodes, NaN where none."""
    out = np.full((len(vals), n), np.nan)
    for c in range(0, len(vals), 64):  # 64 rows at a time: bounded memory on long time series
        vc = vals[c:c + 64]
        out[c:c + 64, nodes] = sum(vc[:, corners[:, q]] * w[:, q] for q in range(3))
    return out


def resample_curvilinear(lon2, lat2, u, v, valid, extra=()):
    """A 2-D lon/lat grid onto a regular lat/lon grid at its median spacing (linear on a triangulation).

    ``valid`` (nz, ny, nx): where each level has data; a regular node is valid at a level only if all
    three nodes around it are (NaN below the seabed stays NaN: the bottom is kept). ``extra``: more
    (ny, nx) fields (a bathymetry) resampled alike, NaN where a node around is NaN. Returns
    (lon1, lat1, u, v, valid, extras); outside the grid's hull is NaN."""
    from scipy.spatial import Delaunay

    dlon = float(np.median(np.abs(np.diff(lon2, axis=1))))
    dlat = float(np.median(np.abs(np.diff(lat2, axis=0))))
    lon1 = np.arange(lon2.min(), lon2.max() + 1e-9, dlon)
    lat1 = np.arange(lat2.min(), lat2.max() + 1e-9, dlat)
    pts = np.column_stack([lon2.ravel(), lat2.ravel()])
    nodes, corners, w = grid_barycentric(pts, Delaunay(pts).simplices, lon1, lat1)
    nt, nz = u.shape[:2]
    vals = np.concatenate([np.nan_to_num(u).reshape(nt * nz, -1), np.nan_to_num(v).reshape(nt * nz, -1),
                           valid.reshape(nz, -1).astype(float)] + [np.reshape(e, (1, -1)) for e in extra], axis=0)
    out = weighted(vals, nodes, corners, w, len(lat1) * len(lon1)).reshape(len(vals), len(lat1), len(lon1))
    shape = (nt, nz, len(lat1), len(lon1))
    uu, vv = out[:nt * nz].reshape(shape), out[nt * nz:2 * nt * nz].reshape(shape)
    k = 2 * nt * nz
    valid1 = np.nan_to_num(out[k:k + nz], nan=0.0) > 1.0 - 1e-9  # (nz, ny1, nx1)
    extras = [out[k + nz + i] for i in range(len(extra))]
    return lon1, lat1, np.where(valid1[None], uu, np.nan), np.where(valid1[None], vv, np.nan), valid1, extras



def onto_grid(lon_a, lat_a, data, lon_b, lat_b, path_b, path_a) -> np.ndarray:
    """``data`` (nt, nz, ny_a, nx_a) on grid a, linear on its triangulated nodes, at grid b's nodes; NaN
    where a node around is NaN (land stays land) or outside grid a."""
    from scipy.interpolate import LinearNDInterpolator

    def nodes(lon, lat):
        lon2, lat2 = (lon, lat) if lon.ndim == 2 else np.meshgrid(lon, lat)
        return np.column_stack([lon2.ravel(), lat2.ravel()]), lon2.shape

    pa, _ = nodes(lon_a, lat_a)
    pb, shape_b = nodes(lon_b, lat_b)
    span = [max(pa[:, k].min(), pb[:, k].min()) - min(pa[:, k].max(), pb[:, k].max()) for k in (0, 1)]
    if max(span) >= 0.0:
        raise CurrentsError(f"{path_a}: its grid does not overlap {path_b}'s (U and V of different areas?)")
    nt, nz = data.shape[:2]
    flat = data.reshape(nt * nz, -1)  # NaN propagates from any corner
    lon_b1, lat_b1 = (lon_b, lat_b) if lon_b.ndim == 1 else (lon_b[0], lat_b[:, 0])
    if lon_b.ndim == 1 or validate.separable(lon_b, lat_b):  # U's nodes on axes: each triangle's nodes at once
        from scipy.spatial import Delaunay

        order_x, order_y = np.argsort(lon_b1), np.argsort(lat_b1)
        nodes, corners, w = grid_barycentric(pa, Delaunay(pa).simplices, lon_b1[order_x], lat_b1[order_y])
        out = weighted(flat, nodes, corners, w, len(lat_b1) * len(lon_b1)).reshape(nt * nz, len(lat_b1), -1)
        back = np.empty_like(out)
        back[:, order_y[:, None], order_x[None, :]] = out
        return back.reshape(nt, nz, *shape_b)
    out = LinearNDInterpolator(pa, flat.T)(pb)
    return np.moveaxis(out, -1, 0).reshape(nt, nz, *shape_b)

