"""A*TVE: time-dependent A* over the grid graph with travel-time edge costs.

The label of a vertex is its earliest arrival time. Expanding vertex u at
time g(u) evaluates TRAVELTIME for all its outgoing edges to vertices not yet
closed, starting at g(u) -- the edge cost depends on when the vehicle sets
off (the current varies in time). The vehicle never waits at a vertex.

Heuristic and why it is admissible
----------------------------------
h(v) = kappa × |goal - v|, kappa a lower bound of the travel time per metre
(``simstack.planner.bounds.min_time_per_metre``). Holding any track, the
ground speed is v_path_ef = ê·c + sqrt(V^2 - |c×ê|^2) <= V + |c|, so an edge
takes at least ∫ ds / (V + b(z(s))) with b(z) a bound of the current speed at
depth z; every edge is flown in whole dives, so that is kappa × its length.
Without depth dependence kappa = 1 / (V + c_max), c_max = ``field.max_speed()``.
Any path to the goal is at least as long as the straight line, so h never
overestimates the remaining time (admissible). It is also consistent,
h(u) <= cost(u, v, t) + h(v), by the triangle inequality, so a closed vertex
is never reopened. With the FIFO property of the travel times (leaving later
never means arriving earlier -- true for these slowly varying currents,
where a later start is not overtaken within one edge), label-setting is exact:
A*TVE returns the same arrival time as an exhaustive time-dependent Dijkstra
(``heuristic=False``), which tests check.

Lazy edge evaluation (default)
------------------------------
Expanding u does not evaluate its edges at once: each edge u -> w enters the
queue with the optimistic key g(u) + kappa·L(u, w) + h(w), a lower bound of the
true key, and its TRAVELTIME is computed only when that entry is popped. An
edge whose optimistic key exceeds the optimum is never evaluated, and an edge
to w is not queued at all if g(u) + kappa·L already misses w's best arrival.
The goal is popped with its exact arrival time, and every entry left has a key
(a lower bound) no smaller, so the answer is the same as with eager
evaluation (``lazy=False``: all out edges of an expanded vertex at once, which
tests compare), with fewer cost-function calls.

Counts: ``cost_function_calls`` = edges whose TRAVELTIME was evaluated;
``current_model_calls`` = current points evaluated (the field's ``calls``).
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field as dc_field

import numpy as np

from simstack.ocean.base import CurrentField
from simstack.planner.bounds import min_time_per_metre
from simstack.planner.graph import GridGraph
from simstack.planner.fastcost import EdgeCost, compile_field
from simstack.planner.traveltime import (
    DEFAULT_ACCURACY,
    DEFAULT_DEPTH_PROFILE,
    N_SEGMENTS_EDGE,
)
from simstack.planner.traveltime_batch import batch_element_travel_times


class NoPathError(RuntimeError):
    """No path from the start to the goal (enclosed by obstacles, or against the current)."""


@dataclass
class PlanResult:
    """The A*TVE answer, scipy.optimize style.

    ``xy_m`` (k, 2) waypoints (vertices of the path, start first), ``t_s`` (k,)
    arrival times (s; the first is the start time), ``leg_times_s`` (k-1,)
    per-element travel times, ``climb_to_m`` / ``dive_to_m`` the dive band used
    for every element (not optimised here). Counts as described in the module.
    """

    success: bool
    message: str
    xy_m: np.ndarray
    t_s: np.ndarray
    leg_times_s: np.ndarray
    vertices: np.ndarray
    cost_function_calls: int
    current_model_calls: int
    n_expanded: int
    computing_time_s: float
    climb_to_m: float = 0.0
    dive_to_m: float = 0.0
    extra: dict = dc_field(default_factory=dict)

    @property
    def n_legs(self) -> int:
        return max(len(self.xy_m) - 1, 0)

    @property
    def length_m(self) -> float:
        if len(self.xy_m) < 2:
            return 0.0
        return float(np.sum(np.hypot(*np.diff(self.xy_m, axis=0).T)))

    @property
    def travel_time_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0]) if len(self.t_s) else math.inf


class GenericEdgeCost:
    """``EdgeCost``'s interface for any ``CurrentField`` (through ``field.velocity``)."""

    def __init__(self, field: CurrentField, v_mps: float, climb_to_m: float, dive_to_m: float,
                 n_segments: int, accuracy: dict, depth_profile: str = DEFAULT_DEPTH_PROFILE) -> None:
        self.field = field
        self.v, self.zc, self.zd, self.n = float(v_mps), float(climb_to_m), float(dive_to_m), int(n_segments)
        self.acc = dict(accuracy)
        self.acc["depth_profile"] = depth_profile
        self.depth_profile = depth_profile
        self.cost_function_calls = 0

    def many(self, x0: float, y0: float, xs: np.ndarray, ys: np.ndarray, t0: float) -> np.ndarray:
        xt = np.column_stack([xs, ys])
        r = batch_element_travel_times(self.field, np.broadcast_to([x0, y0], xt.shape), xt, t0,
                                       self.v, self.zc, self.zd, self.n, **self.acc)
        self.cost_function_calls += len(xt)
        return r.t_travel_s

    def __call__(self, x0: float, y0: float, x1: float, y1: float, t0: float) -> float:
        return float(self.many(x0, y0, np.array([x1]), np.array([y1]), t0)[0])

    def leg(self, x0: float, y0: float, x1: float, y1: float, t0: float, n_segments: int) -> float:
        r = batch_element_travel_times(self.field, [[x0, y0]], [[x1, y1]], t0, self.v, self.zc, self.zd,
                                       int(n_segments), **self.acc)
        self.cost_function_calls += 1
        return float(r.t_travel_s[0])


def make_edge_cost(field: CurrentField, v_mps: float, climb_to_m: float, dive_to_m: float,
                   n_segments: int = N_SEGMENTS_EDGE, accuracy: dict | None = None, compiled: bool = True,
                   depth_profile: str = DEFAULT_DEPTH_PROFILE):
    """The fastest edge-cost evaluator for this field (inline kernel if the field is known)."""
    acc = dict(DEFAULT_ACCURACY)
    acc.update(accuracy or {})
    if compile_field(field) is not None:
        return EdgeCost(field, v_mps, climb_to_m, dive_to_m, n_segments, acc, compiled=compiled,
                        depth_profile=depth_profile)
    return GenericEdgeCost(field, v_mps, climb_to_m, dive_to_m, n_segments, acc, depth_profile)


def astar_tve(
    graph: GridGraph,
    field: CurrentField,
    start_xy: tuple[float, float],
    goal_xy: tuple[float, float],
    t_start_s: float,
    v_mps: float,
    climb_to_m: float,
    dive_to_m: float,
    *,
    n_segments: int = N_SEGMENTS_EDGE,
    accuracy: dict | None = None,
    heuristic: bool = True,
    c_max_mps: float | None = None,
    lazy: bool = True,
    edge_cost=None,
    depth_profile: str | None = None,
) -> PlanResult:
    """Time-optimal path from ``start_xy`` to ``goal_xy`` leaving at ``t_start_s``.

    Start and goal are taken at their nearest vertices. ``heuristic=False``
    turns A* into the exhaustive time-dependent Dijkstra (the reference).
    ``c_max_mps`` overrides the field's current-speed bound (then
    kappa = 1 / (V + c_max_mps), depth-independent). ``lazy`` selects lazy
    edge evaluation (see the module docstring). ``edge_cost`` overrides the
    evaluator (default ``make_edge_cost``; ``GenericEdgeCost`` is the numpy one).
    ``depth_profile`` (``"time"`` or ``"distance"``, see
    ``simstack.planner.traveltime``): default ``edge_cost``'s, else ``"time"``;
    the heuristic's bound follows it. Raises ``NoPathError`` if the goal cannot be reached.
    """
    V = float(v_mps)
    depth_profile = _depth_profile(edge_cost, depth_profile)
    # the heuristic's bound is a property of the field, computed (and cached) before the clock starts
    kappa = _kappa(field, V, climb_to_m, dive_to_m, heuristic, c_max_mps, depth_profile)
    cost = edge_cost or make_edge_cost(field, V, climb_to_m, dive_to_m, n_segments, accuracy,
                                       depth_profile=depth_profile)
    t_wall = time.perf_counter()
    calls0 = field.calls
    cost_calls0 = cost.cost_function_calls
    src, dst = _end_vertices(graph, start_xy, goal_xy)
    search = _search_lazy if lazy else _search_eager
    g, parent, closed, expanded = search(graph, cost, src, dst, float(t_start_s), kappa if heuristic else 0.0,
                                         kappa)
    wall = time.perf_counter() - t_wall
    if not closed[dst]:
        raise NoPathError(
            f"no path to the goal {tuple(goal_xy)}: every route is blocked by currents the vehicle "
            f"cannot beat (explored {expanded} vertices, {cost.cost_function_calls - cost_calls0} edges)"
        )
    verts = _vertex_path(parent, src, dst)
    xy, t_s, goal_end = _to_exact_goal(graph, cost, graph.xy(verts).astype(float), g[verts].copy(),
                                       np.asarray(goal_xy, dtype=float), n_segments)
    return PlanResult(
        success=True,
        message="ok" if goal_end.get("goal_reached", True) else goal_end["goal_note"],
        xy_m=xy,
        t_s=t_s,
        leg_times_s=np.diff(t_s),
        vertices=verts,
        cost_function_calls=cost.cost_function_calls - cost_calls0,
        current_model_calls=field.calls - calls0,
        n_expanded=expanded,
        computing_time_s=wall,
        climb_to_m=float(climb_to_m),
        dive_to_m=float(dive_to_m),
        extra={
            "kappa_s_per_m": kappa,
            "lazy": lazy,
            "depth_profile": depth_profile,
            # start and goal are taken at their nearest vertices: how far they moved
            "start_snap": float(np.hypot(*(graph.xy(src) - np.asarray(start_xy, dtype=float)))),
            "goal_snap": float(np.hypot(*(graph.xy(dst) - np.asarray(goal_xy, dtype=float)))),
            **goal_end,
        },
    )


def _depth_profile(edge_cost, depth_profile: str | None) -> str:
    """The depth profile the search uses: the one given, else the edge cost's, else the default."""
    if depth_profile is None:
        return getattr(edge_cost, "depth_profile", DEFAULT_DEPTH_PROFILE)
    if edge_cost is not None and getattr(edge_cost, "depth_profile", depth_profile) != depth_profile:
        raise ValueError(f"depth_profile {depth_profile!r} differs from the edge cost's "
                         f"{edge_cost.depth_profile!r}")
    return depth_profile


def _kappa(field: CurrentField, V: float, climb_to_m: float, dive_to_m: float, heuristic: bool,
           c_max_mps: float | None, depth_profile: str) -> float:
    """The heuristic's lower bound of the travel time per metre (s/m; 0 without a heuristic)."""
    if not heuristic:
        return 0.0
    if c_max_mps is not None:
        return 1.0 / (V + float(c_max_mps))
    try:
        return min_time_per_metre(field, V, climb_to_m, dive_to_m, depth_profile=depth_profile)
    except ValueError as e:
        raise ValueError(f"{e}; pass c_max_mps or heuristic=False") from None


def _end_vertices(graph: GridGraph, start_xy, goal_xy) -> tuple[int, int]:
    """(start, goal) vertices, the nearest to the points; NoPathError if either is blocked, they
    coincide, or obstacles enclose the goal."""
    src = graph.nearest_vertex(*start_xy)
    dst = graph.nearest_vertex(*goal_xy)
    bl = graph.blocked.reshape(-1)
    if bl[src]:
        raise NoPathError(f"start {tuple(start_xy)} lies in an obstacle")
    if bl[dst]:
        raise NoPathError(f"goal {tuple(goal_xy)} lies in an obstacle")
    if src == dst:
        raise NoPathError(f"start and goal fall on the same vertex {tuple(graph.xy(src))}")
    # without obstacles the clipped grid is strongly connected; with them, a
    # static breadth-first search tells an enclosed goal at once
    has_obstacles = bool(graph.obstacles.polygons) or graph.obstacles.mask is not None
    if has_obstacles and not graph.reachable_from(src)[dst]:
        raise NoPathError(
            f"goal {tuple(goal_xy)} is not connected to the start by any edge (enclosed by obstacles)"
        )
    return src, dst


def _vertex_path(parent: np.ndarray, src: int, dst: int) -> np.ndarray:
    """The vertices from ``src`` to ``dst`` along the search's parents."""
    verts = [dst]
    while verts[-1] != src:
        verts.append(int(parent[verts[-1]]))
    return np.array(verts[::-1])


#: How many vertices before the last the path's final leg to the exact goal may start from.
GOAL_TAIL = 4


def _to_exact_goal(graph: GridGraph, cost, xy: np.ndarray, t_s: np.ndarray, goal: np.ndarray,
                   n_segments: int) -> tuple[np.ndarray, np.ndarray, dict]:
    """The vertex path ended at the goal itself, not at its nearest vertex (up to 0.7 grid steps short,
    that last leg's time left out): a straight last leg from the last vertex or one of the
    :data:`GOAL_TAIL` before it -- the earliest arrival of those clear of obstacles and flyable (in a
    strong current the goal may be reachable only from upstream). If none is, the path ends at the
    nearest vertex, and ``goal_reached`` False says so with ``goal_miss_m``.

    A leg of length L is flown in ``n_segments * ceil(L / longest edge)`` dives, as smoothing does."""
    miss = float(np.hypot(*(xy[-1] - goal)))
    if miss <= 1e-9 * graph.grid:
        return xy, t_s, {}
    max_edge = float(np.max(graph.offset_lengths))
    best = None
    for k in range(max(len(xy) - 1 - GOAL_TAIL, 0), len(xy)):  # the last leg from one of the last vertices
        a = xy[k]
        if graph.segment_blocked(a, goal):
            continue
        L = float(np.hypot(*(goal - a)))
        dt = cost.leg(a[0], a[1], goal[0], goal[1], float(t_s[k]),
                      n_segments * max(1, math.ceil(L / max_edge * (1 - 1e-12))))
        if math.isfinite(dt) and (best is None or t_s[k] + dt < best[1]):
            best = (k, float(t_s[k] + dt))
    if best is None:
        return xy, t_s, {"goal_reached": False, "goal_miss_m": miss,
                         "goal_note": f"the last leg to the goal is not flyable (land, or a current the vehicle "
                                      f"cannot beat): the path ends at the nearest feasible vertex, {miss:.0f} m "
                                      "from the goal"}
    k, t_goal = best
    return (np.vstack([xy[:k + 1], goal[None]]), np.append(t_s[:k + 1], t_goal),
            {"goal_reached": True, "goal_miss_m": 0.0})


def _search_eager(graph, cost, src, dst, t_start, h_scale, kappa):
    """Expand a vertex: evaluate all its edges to open vertices at once."""
    nv = graph.nx * graph.ny
    xy = graph.xy(np.arange(nv))
    X, Y = xy[:, 0].copy(), xy[:, 1].copy()
    hv = h_scale * np.hypot(X - X[dst], Y - Y[dst])
    g = np.full(nv, math.inf)
    parent = np.full(nv, -1, dtype=np.int64)
    closed = np.zeros(nv, dtype=bool)
    g[src] = t_start
    heap = [(g[src] + hv[src], src)]
    expanded = 0
    while heap:
        _, u = heapq.heappop(heap)
        if closed[u]:
            continue
        closed[u] = True
        if u == dst:
            break
        expanded += 1
        tg, _ = graph.out_edges(u)
        tg = tg[~closed[tg]]
        if tg.size == 0:
            continue
        gu = g[u]
        arr = gu + cost.many(X[u], Y[u], X[tg], Y[tg], gu)
        better = arr < g[tg]
        tb, ab = tg[better], arr[better]
        g[tb] = ab
        parent[tb] = u
        for f_, v_ in zip((ab + hv[tb]).tolist(), tb.tolist()):
            heapq.heappush(heap, (f_, v_))
    return g, parent, closed, expanded


def _search_lazy(graph, cost, src, dst, t_start, h_scale, kappa):
    """Queue edges with optimistic keys; evaluate an edge when its entry is popped.

    Heap entries (key, kind, a, b): kind 0 = vertex a reached at g[a];
    kind 1 = edge a -> b not yet evaluated, key = g[a] + kappa L + h(b).
    With the inline kernel the loop calls it directly (``EdgeCost.raw``) and
    hands the counts over at the end: this loop is the hot path.
    """
    nv = graph.nx * graph.ny
    xy = graph.xy(np.arange(nv))
    X, Y = xy[:, 0].tolist(), xy[:, 1].tolist()
    hv = (h_scale * np.hypot(xy[:, 0] - xy[dst, 0], xy[:, 1] - xy[dst, 1])).tolist()
    lb_len = (kappa * graph.offset_lengths).tolist()
    g = [math.inf] * nv
    parent = [-1] * nv
    closed = bytearray(nv)
    g[src] = t_start
    heap = [(t_start + hv[src], 0, src, -1)]
    push, pop = heapq.heappush, heapq.heappop
    out_edges = graph.out_edges
    expanded = 0
    raw = cost.raw() if hasattr(cost, "raw") else None
    kern, codes, params, cfg = raw if raw is not None else (None, None, None, None)
    n_edges = n_points = 0
    try:
        while heap:
            _, kind, a, b = pop(heap)
            if kind == 0:
                if closed[a]:
                    continue
                closed[a] = 1
                if a == dst:
                    break
                expanded += 1
                ga = g[a]
                tg, offs = out_edges(a)
                for w, o in zip(tg.tolist(), offs.tolist()):
                    if closed[w]:
                        continue
                    lb = ga + lb_len[o]
                    if lb >= g[w]:
                        continue
                    push(heap, (lb + hv[w], 1, a, w))
            else:
                if closed[b]:
                    continue
                ga = g[a]
                if ga >= g[b]:  # b already reached no later than a left
                    continue
                if kern is None:
                    arr = ga + cost(X[a], Y[a], X[b], Y[b], ga)
                else:
                    tt, pts = kern(codes, params, cfg, X[a], Y[a], X[b], Y[b], ga)
                    n_edges += 1
                    n_points += pts
                    arr = ga + tt
                if arr < g[b]:
                    g[b] = arr
                    parent[b] = a
                    push(heap, (arr + hv[b], 0, b, -1))
    finally:
        if kern is not None:
            cost.add_counts(n_edges, n_points)
    closed_a = np.frombuffer(bytes(closed), dtype=np.uint8).astype(bool)
    return np.array(g), np.array(parent, dtype=np.int64), closed_a, expanded
