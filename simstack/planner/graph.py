"""The rectangular n-sector grid graph over the area of operation.

Vertices sit on a regular grid with spacing ``grid`` (m, or dimensionless)
covering ``[x_min, x_max] × [y_min, y_max]``. Every vertex links to the
offsets (dx, dy) (in grid steps) with max(|dx|, |dy|) <= n and
gcd(|dx|, |dy|) = 1 -- the "rectangular n-sector grid" of the paper: 8
directions for n = 1, 16 for n = 2, 32 for n = 3. Edges are directed (the
travel time depends on the direction in a current) and clipped at the area's
border. An offset with a common divisor is left out because it would run
straight over an intermediate vertex that already has the shorter edge.

Static obstacles remove vertices and edges: polygons (any edge that touches a
polygon, any vertex inside or on one), a point predicate ``blocked_at`` (land
in a current file: every vertex and samples along every edge at the field's
own resolution) and a boolean mask on the vertices
(blocked vertices; an edge is removed if any point sampled along it at a
quarter grid step lies nearer to a blocked vertex than half a grid step in
both axes, i.e. inside its grid cell).

Numbers for the Table XI area on a 5 km grid (129 × 65 = 8385 vertices):
1-sector 65 920 edges, 2-sector 130 688, 3-sector 257 936.

The graph is implicit: A* asks for the outgoing edges of one vertex at a
time; ``valid[o]`` (per offset o, an (nx, ny) boolean array) says which
vertices have the edge with offset o. That is 32 × 8385 booleans for Table
XI instead of 258 k explicit edges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np


def sector_offsets(n: int) -> np.ndarray:
    """The (dx, dy) grid offsets of the n-sector grid, sorted by angle, shape (k, 2)."""
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ValueError(f"sectors must be an integer >= 1, got {n!r}")
    offs = [
        (dx, dy)
        for dx in range(-n, n + 1)
        for dy in range(-n, n + 1)
        if (dx, dy) != (0, 0) and math.gcd(abs(dx), abs(dy)) == 1
    ]
    offs.sort(key=lambda o: math.atan2(o[1], o[0]))
    return np.array(offs, dtype=np.int64)


@dataclass
class Obstacles:
    """Static obstacles: polygons (lists of (x, y) corners) and/or a vertex mask.

    ``mask`` has the graph's vertex shape (nx, ny); True = blocked.
    """

    polygons: list[np.ndarray] = field(default_factory=list)
    mask: np.ndarray | None = None
    #: ``blocked_at(x, y) -> bool array`` (e.g. land in a current file: ``not field.is_water``) sampled
    #: at every vertex and along every edge at ``blocked_step`` (m) at most.
    blocked_at: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    blocked_step: float = math.inf
    #: (x, y) sorted lines (m) between which ``blocked_at`` is constant (a current file's nearest-node
    #: cells: the midlines between its nodes). Given, an edge is tested once inside every cell it
    #: crosses -- exactly, where sampling at ``blocked_step`` misses a corner it clips.
    cell_lines: tuple[np.ndarray, np.ndarray] | None = None

    def __post_init__(self) -> None:
        polys = []
        for i, p in enumerate(self.polygons):
            a = np.asarray(p, dtype=float)
            if a.ndim != 2 or a.shape[1] != 2 or len(a) < 3:
                raise ValueError(f"obstacle polygon {i} needs >= 3 corners (x, y), got shape {a.shape}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"obstacle polygon {i} has non-finite corners")
            polys.append(a)
        self.polygons = polys


def points_in_polygon(px: np.ndarray, py: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule: True where (px, py) lies inside ``poly`` (boundary: see on_boundary)."""
    inside = np.zeros(np.shape(px), dtype=bool)
    xs, ys = poly[:, 0], poly[:, 1]
    xj, yj = xs[-1], ys[-1]
    for xi, yi in zip(xs, ys):
        cond = (yi > py) != (yj > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xcross = (xj - xi) * (py - yi) / (yj - yi) + xi
        inside ^= cond & (px < xcross)
        xj, yj = xi, yi
    return inside


def segments_hit_polygon(ax, ay, bx, by, poly: np.ndarray) -> np.ndarray:
    """True where segment a->b intersects or touches the polygon (edges or interior)."""
    ax, ay, bx, by = (np.asarray(v, dtype=float) for v in (ax, ay, bx, by))
    hit = points_in_polygon(ax, ay, poly) | points_in_polygon(bx, by, poly)
    n = len(poly)
    for k in range(n):
        cx, cy = poly[k]
        dx_, dy_ = poly[(k + 1) % n]
        hit |= _segments_intersect(ax, ay, bx, by, cx, cy, dx_, dy_)
    return hit


def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def _on_seg(ax, ay, bx, by, cx, cy):
    """c on the closed segment a-b, given it is collinear."""
    return (np.minimum(ax, bx) <= cx) & (cx <= np.maximum(ax, bx)) & (np.minimum(ay, by) <= cy) & (cy <= np.maximum(ay, by))


def _segments_intersect(ax, ay, bx, by, cx, cy, dx, dy):
    o1 = _orient(ax, ay, bx, by, cx, cy)
    o2 = _orient(ax, ay, bx, by, dx, dy)
    o3 = _orient(cx, cy, dx, dy, ax, ay)
    o4 = _orient(cx, cy, dx, dy, bx, by)
    proper = (np.sign(o1) * np.sign(o2) < 0) & (np.sign(o3) * np.sign(o4) < 0)
    touch = (
        ((o1 == 0) & _on_seg(ax, ay, bx, by, cx, cy))
        | ((o2 == 0) & _on_seg(ax, ay, bx, by, dx, dy))
        | ((o3 == 0) & _on_seg(cx, cy, dx, dy, ax, ay))
        | ((o4 == 0) & _on_seg(cx, cy, dx, dy, bx, by))
    )
    return proper | touch


def grid_shape(x_range: tuple[float, float], y_range: tuple[float, float], grid: float) -> tuple[int, int]:
    """(nx, ny) vertices of the grid over an area: the one count that the graph allocates and that the
    scenario loader and ``plan --field`` check against ``limits.GRID_VERTICES`` before it does."""
    def count(a: float, b: float) -> int:
        steps = (float(b) - float(a)) / float(grid) * (1 + 1e-12)
        return int(math.floor(min(steps, 1e300))) + 1  # a denormal grid's inf steps: still far over any cap

    return count(*x_range), count(*y_range)


def vertices_within_cap(nx: int, ny: int) -> bool:
    """``nx * ny`` within ``limits.GRID_VERTICES`` -- exact for any count (a 1e-300 km grid's count is an int
    too large for a float, which ``Limit.ok`` would overflow on)."""
    from simstack.limits import GRID_VERTICES

    n = nx * ny
    return nx >= 1 and ny >= 1 and n <= GRID_VERTICES.hi and GRID_VERTICES.ok(n)


def vertex_count_text(nx: int, ny: int) -> str:
    """'nx x ny = n' for a message, short for an absurd count."""
    return f"{nx} x {ny} = {nx * ny}" if nx * ny < 10**12 else f"about 10^{len(str(nx * ny)) - 1}"


def _crossings(lines: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, k) parameters t in (0, 1) where segments a -> b (one coordinate) cross ``lines``; 1.0 pads."""
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    i0, i1 = np.searchsorted(lines, lo, "right"), np.searchsorted(lines, hi, "left")
    k = int(np.max(i1 - i0, initial=0))
    if k == 0:
        return np.ones((len(a), 0))
    idx = i0[:, None] + np.arange(k)[None, :]
    ok = idx < i1[:, None]
    d = np.where(b == a, 1.0, b - a)
    t = (lines[np.minimum(idx, len(lines) - 1)] - a[:, None]) / d[:, None]
    return np.where(ok, t, 1.0)


def _cell_hits(blocked_at, cell_lines, ax, ay, bx, by, chunk: int = 20000) -> np.ndarray:
    """True where a segment passes through a blocked cell: ``blocked_at`` at both ends and between every
    two successive crossings of the cell lines (a point inside each cell crossed)."""
    hit = np.zeros(len(ax), dtype=bool)
    for s in range(0, len(ax), chunk):
        sl = slice(s, s + chunk)
        t = np.concatenate([np.zeros((len(ax[sl]), 1)), _crossings(cell_lines[0], ax[sl], bx[sl]),
                            _crossings(cell_lines[1], ay[sl], by[sl]), np.ones((len(ax[sl]), 1))], axis=1)
        t.sort(axis=1)
        f = np.concatenate([t[:, :1], 0.5 * (t[:, :-1] + t[:, 1:]), t[:, -1:]], axis=1)
        px = ax[sl, None] + (bx - ax)[sl, None] * f
        py = ay[sl, None] + (by - ay)[sl, None] * f
        hit[sl] = np.asarray(blocked_at(px, py), dtype=bool).any(axis=1)
    return hit


class GridGraph:
    """The n-sector grid over an area, with obstacles; vertices indexed (i, j) or i * ny + j."""

    def __init__(
        self,
        x_range: tuple[float, float],
        y_range: tuple[float, float],
        grid: float,
        sectors: int = 3,
        obstacles: Obstacles | None = None,
    ) -> None:
        x_min, x_max = map(float, x_range)
        y_min, y_max = map(float, y_range)
        grid = float(grid)
        if not (math.isfinite(grid) and grid > 0):
            raise ValueError(f"grid size must be positive, got {grid!r}")
        if not (x_max > x_min and y_max > y_min):
            raise ValueError(f"area must have x_max > x_min and y_max > y_min, got x {x_range}, y {y_range}")
        nx, ny = grid_shape((x_min, x_max), (y_min, y_max), grid)
        if nx < 2 or ny < 2:
            raise ValueError(f"grid {grid} is coarser than the area ({nx} × {ny} vertices)")
        self.x_min, self.y_min, self.grid = x_min, y_min, grid
        self.nx, self.ny = nx, ny
        self.sectors = int(sectors)
        self.offsets = sector_offsets(self.sectors)
        self.offset_lengths = np.hypot(self.offsets[:, 0], self.offsets[:, 1]) * grid
        self.xs = x_min + grid * np.arange(nx)
        self.ys = y_min + grid * np.arange(ny)
        self.obstacles = obstacles or Obstacles()
        self.blocked = self._blocked_vertices()
        self.valid = self._valid_edges()
        # (offset, flat vertex) -> edge exists; a vertex's column lists its out edges
        self._flat = self.valid.reshape(len(self.offsets), -1)
        self._step = self.offsets[:, 0] * ny + self.offsets[:, 1]

    # --- size ------------------------------------------------------------
    @property
    def n_vertices(self) -> int:
        return int(self.nx * self.ny - self.blocked.sum())

    @property
    def n_edges(self) -> int:
        return int(self.valid.sum())

    # --- geometry --------------------------------------------------------
    def xy(self, v: int | np.ndarray) -> np.ndarray:
        """Coordinates of flat vertex index/indices v, shape (..., 2)."""
        v = np.asarray(v)
        i, j = np.divmod(v, self.ny)
        return np.stack([self.x_min + self.grid * i, self.y_min + self.grid * j], axis=-1)

    def nearest_vertex(self, x: float, y: float) -> int:
        i = int(round((x - self.x_min) / self.grid))
        j = int(round((y - self.y_min) / self.grid))
        if not (0 <= i < self.nx and 0 <= j < self.ny):
            raise ValueError(f"point ({x}, {y}) lies outside the area of operation")
        return i * self.ny + j

    def out_edges(self, v: int) -> tuple[np.ndarray, np.ndarray]:
        """(target flat indices, offset indices) of vertex v's outgoing edges."""
        o = np.flatnonzero(self._flat[:, v])
        return v + self._step[o], o

    def edge_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """All edges explicitly: (source, target, offset index) flat arrays."""
        o, v = np.nonzero(self._flat)
        return v, v + self._step[o], o

    def segment_blocked(self, a_xy, b_xy) -> bool:
        """True if the straight segment a -> b touches an obstacle (used by smoothing)."""
        a = np.asarray(a_xy, dtype=float)
        b = np.asarray(b_xy, dtype=float)
        for poly in self.obstacles.polygons:
            if bool(segments_hit_polygon(a[0], a[1], b[0], b[1], poly)):
                return True
        if self.obstacles.blocked_at is not None and bool(
                self._predicate_hits(a[None, 0], a[None, 1], b[None, 0], b[None, 1])[0]):
            return True
        if self.obstacles.mask is not None:
            return bool(self._mask_hits(a[None, 0], a[None, 1], b[None, 0], b[None, 1])[0])
        return False

    # --- construction ----------------------------------------------------
    def _blocked_vertices(self) -> np.ndarray:
        X, Y = np.meshgrid(self.xs, self.ys, indexing="ij")
        blocked = np.zeros((self.nx, self.ny), dtype=bool)
        if self.obstacles.mask is not None:
            m = np.asarray(self.obstacles.mask, dtype=bool)
            if m.shape != blocked.shape:
                raise ValueError(f"obstacle mask must have the vertex shape {blocked.shape}, got {m.shape}")
            blocked |= m
        if self.obstacles.blocked_at is not None:
            blocked |= np.asarray(self.obstacles.blocked_at(X, Y), dtype=bool)
        for poly in self.obstacles.polygons:
            blocked |= points_in_polygon(X, Y, poly)
            # vertices on the boundary count as blocked too
            n = len(poly)
            for k in range(n):
                cx, cy = poly[k]
                dx, dy = poly[(k + 1) % n]
                blocked |= (_orient(cx, cy, dx, dy, X, Y) == 0) & _on_seg(cx, cy, dx, dy, X, Y)
        return blocked

    def _valid_edges(self) -> np.ndarray:
        k = len(self.offsets)
        valid = np.zeros((k, self.nx, self.ny), dtype=bool)
        I, J = np.meshgrid(np.arange(self.nx), np.arange(self.ny), indexing="ij")
        for o, (di, dj) in enumerate(self.offsets):
            ti, tj = I + di, J + dj
            ok = (ti >= 0) & (ti < self.nx) & (tj >= 0) & (tj < self.ny)
            ok &= ~self.blocked
            tic, tjc = np.clip(ti, 0, self.nx - 1), np.clip(tj, 0, self.ny - 1)
            ok &= ~self.blocked[tic, tjc]
            if self.obstacles.polygons or self.obstacles.mask is not None or self.obstacles.blocked_at is not None:
                ii, jj = np.nonzero(ok)
                ax, ay = self.xs[ii], self.ys[jj]
                bx, by = self.xs[ii + di], self.ys[jj + dj]
                hit = np.zeros(len(ii), dtype=bool)
                for poly in self.obstacles.polygons:
                    hit |= segments_hit_polygon(ax, ay, bx, by, poly)
                if self.obstacles.mask is not None:
                    hit |= self._mask_hits(ax, ay, bx, by)
                if self.obstacles.blocked_at is not None:
                    hit |= self._predicate_hits(ax, ay, bx, by)
                ok[ii[hit], jj[hit]] = False
            valid[o] = ok
        return valid

    def _mask_hits(self, ax, ay, bx, by) -> np.ndarray:
        """Sample each segment every quarter grid step; hit if a sample falls in a blocked cell."""
        if self.obstacles.mask is None:
            return np.zeros(len(ax), dtype=bool)
        m = np.asarray(self.obstacles.mask, dtype=bool)
        L = np.hypot(bx - ax, by - ay)
        n = int(np.ceil(np.max(L) / (0.25 * self.grid))) + 1 if len(L) else 1
        f = np.linspace(0.0, 1.0, n + 1)
        px = ax[:, None] + (bx - ax)[:, None] * f
        py = ay[:, None] + (by - ay)[:, None] * f
        ci = np.clip(np.rint((px - self.x_min) / self.grid).astype(np.int64), 0, self.nx - 1)
        cj = np.clip(np.rint((py - self.y_min) / self.grid).astype(np.int64), 0, self.ny - 1)
        return m[ci, cj].any(axis=1)

    def _predicate_hits(self, ax, ay, bx, by) -> np.ndarray:
        """Sample each segment at most every ``blocked_step`` (and a quarter grid step) -- or, with
        ``cell_lines``, once inside every cell it crosses; hit if any sample is blocked."""
        L = np.hypot(bx - ax, by - ay)
        if not len(L):
            return np.zeros(0, dtype=bool)
        if self.obstacles.cell_lines is not None:
            return _cell_hits(self.obstacles.blocked_at, self.obstacles.cell_lines, ax, ay, bx, by)
        step = min(self.obstacles.blocked_step, 0.25 * self.grid)
        n = int(np.ceil(np.max(L) / step)) + 1
        f = np.linspace(0.0, 1.0, n + 1)
        hit = np.zeros(len(ax), dtype=bool)
        for s in range(0, len(ax), 20000):  # bounded memory on big graphs
            sl = slice(s, s + 20000)
            px = ax[sl, None] + (bx - ax)[sl, None] * f
            py = ay[sl, None] + (by - ay)[sl, None] * f
            hit[sl] = np.asarray(self.obstacles.blocked_at(px, py), dtype=bool).any(axis=1)
        return hit

    def reachable_from(self, v: int) -> np.ndarray:
        """Flat boolean array: vertices reachable from v ignoring the current (BFS)."""
        from scipy.sparse import csr_matrix  # here: only obstacle scenarios need it (~0.2 s to import)
        from scipy.sparse.csgraph import breadth_first_order

        src, dst, _ = self.edge_arrays()
        n = self.nx * self.ny
        adj = csr_matrix((np.ones(len(src), dtype=np.int8), (src, dst)), shape=(n, n))
        order = breadth_first_order(adj, v, directed=True, return_predecessors=False)
        seen = np.zeros(n, dtype=bool)
        seen[order] = True
        return seen

    def __repr__(self) -> str:
        return (
            f"GridGraph({self.nx}×{self.ny} grid {self.grid}, {self.sectors}-sector, "
            f"{self.n_vertices} vertices, {self.n_edges} edges)"
        )
