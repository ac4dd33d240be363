"""A*TVE planner: graph counts, exactness against independent shortest paths,
the inline kernel against the generic TRAVELTIME, obstacles, no-path cases."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from simstack.ocean import MeanderingJet, UniformCurrent, paper_3d_jet
from simstack.planner.astar import GenericEdgeCost, NoPathError, astar_tve, make_edge_cost
from simstack.planner.bounds import min_time_per_metre
from simstack.planner.fastcost import EdgeCost
from simstack.planner.graph import GridGraph, Obstacles, sector_offsets
from simstack.planner.smoothing import smooth_path
from simstack.planner.traveltime import (
    DEFAULT_ACCURACY,
    element_travel_time,
)
from simstack.planner.traveltime_batch import batch_element_travel_times
from simstack.tactics import PAPER_TABLE11, Tactics

DIMLESS = Tactics(v_sim_mps=0.5, v_dr_mps=0.5)


# --- graph ------------------------------------------------------------------

def _brute_force_edges(nx, ny, n):
    """Count directed edges by looping over every vertex and offset (independent of GridGraph)."""
    count = 0
    for i in range(nx):
        for j in range(ny):
            for dx in range(-n, n + 1):
                for dy in range(-n, n + 1):
                    if (dx, dy) == (0, 0) or math.gcd(abs(dx), abs(dy)) != 1:
                        continue
                    if 0 <= i + dx < nx and 0 <= j + dy < ny:
                        count += 1
    return count


def test_sector_offsets_counts():
    assert [len(sector_offsets(n)) for n in (1, 2, 3)] == [8, 16, 32]
    o = sector_offsets(3)
    assert np.all(np.max(np.abs(o), axis=1) <= 3)
    assert all(math.gcd(abs(a), abs(b)) == 1 for a, b in o)


@pytest.mark.parametrize("n, edges", [(1, 65_920), (2, 130_688), (3, 257_936)])
def test_table11_graph_size(n, edges):
    g = GridGraph((-320e3, 320e3), (-160e3, 160e3), 5000.0, n)
    assert (g.nx, g.ny) == (129, 65)
    assert g.n_vertices == 8385
    assert g.n_edges == edges


def test_edge_count_matches_brute_force_on_small_grid():
    g = GridGraph((0, 9), (0, 6), 1.0, 3)
    assert g.n_edges == _brute_force_edges(10, 7, 3)
    src, dst, _ = g.edge_arrays()
    assert len(src) == g.n_edges
    # corner vertex (0, 0): only offsets with dx >= 0 and dy >= 0
    tg, _ = g.out_edges(0)
    assert len(tg) == sum(1 for a, b in sector_offsets(3) if a >= 0 and b >= 0)


# --- edge costs ---------------------------------------------------------------

def test_uniform_current_edge_cost_equals_closed_form():
    c = np.array([0.15, -0.2])
    field = UniformCurrent(*c)
    V = PAPER_TABLE11.v_sim_mps
    g = GridGraph((-20e3, 20e3), (-20e3, 20e3), 5000.0, 3)
    v0 = g.nearest_vertex(0.0, 0.0)
    tg, _ = g.out_edges(v0)
    xy = g.xy(tg)
    for cost in (make_edge_cost(field, V, 2.52, 102.48, 1),
                 GenericEdgeCost(field, V, 2.52, 102.48, 1, DEFAULT_ACCURACY)):
        got = cost.many(0.0, 0.0, xy[:, 0], xy[:, 1], 1000.0)
        for (x, y), t in zip(xy, got):
            L = math.hypot(x, y)
            e = np.array([x, y]) / L
            cross = e[0] * c[1] - e[1] * c[0]
            expected = L / (e @ c + math.sqrt(V * V - cross * cross))
            assert t == pytest.approx(expected, rel=1e-9)


def _random_edges(n, seed):
    rng = np.random.default_rng(seed)
    offs = sector_offsets(3) * 5000.0
    p = rng.uniform([-150e3, -120e3], [150e3, 60e3], size=(n, 2))
    q = p + offs[rng.integers(0, len(offs), n)]
    t0 = 2.378 * 86400 + rng.uniform(0, 3 * 86400, n)
    return p, q, t0


@pytest.mark.parametrize("n_segments", [1, 3])
@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("profile", ["time", "distance"])
def test_inline_kernel_equals_generic_travel_time(n_segments, compiled, profile):
    """Same scheme, same evaluation points: times equal to rounding, counts exactly."""
    field = paper_3d_jet()
    p, q, t0 = _random_edges(60, seed=3)
    cost = EdgeCost(field, PAPER_TABLE11.v_sim_mps, PAPER_TABLE11.climb_to_m, PAPER_TABLE11.dive_to_m,
                    n_segments, DEFAULT_ACCURACY, compiled=compiled, depth_profile=profile)
    ref_field = paper_3d_jet()
    n_passable = 0
    for a, b, t in zip(p, q, t0):
        c0 = field.calls
        got = cost(a[0], a[1], b[0], b[1], t)
        ref = element_travel_time(ref_field, a, b, t, PAPER_TABLE11, n_segments, depth_profile=profile)
        assert field.calls - c0 == ref.current_calls
        if ref.passable:
            n_passable += 1
            assert got == pytest.approx(ref.t_travel_s, rel=1e-12)
        else:
            assert got == math.inf
    assert 10 < n_passable < 60  # both kinds occur
    assert cost.cost_function_calls == 60


@pytest.mark.parametrize("n_segments", [1, 2])
@pytest.mark.parametrize("profile", ["time", "distance"])
def test_batch_kernel_equals_scalar(n_segments, profile):
    """Same evaluation points and decisions: counts and passability exactly equal, times
    to 1e-13 relative. Not asserted bit for bit: numpy's array and 0-d evaluations of the
    jet's sin/cosh may differ in the last bit (seen once in 80 edges), a field matter."""
    field = paper_3d_jet()
    p, q, t0 = _random_edges(80, seed=4)
    c0 = field.calls
    r = batch_element_travel_times(field, p, q, t0, PAPER_TABLE11.v_sim_mps, PAPER_TABLE11.climb_to_m,
                                   PAPER_TABLE11.dive_to_m, n_segments, depth_profile=profile)
    batch_calls = field.calls - c0
    ref = [element_travel_time(field, a, b, t, PAPER_TABLE11, n_segments, depth_profile=profile)
           for a, b, t in zip(p, q, t0)]
    ok = np.array([e.passable for e in ref])
    assert np.array_equal(r.passable, ok)
    assert 10 < ok.sum() < 70
    assert np.all(r.t_travel_s[~ok] == math.inf)
    np.testing.assert_allclose(r.t_travel_s[ok], np.array([e.t_travel_s for e in ref])[ok], rtol=1e-13, atol=0)
    assert batch_calls == sum(e.current_calls for e in ref) == r.current_calls


@pytest.mark.parametrize("profile", ["time", "distance"])
def test_heuristic_bound_never_exceeds_edge_cost(profile):
    """kappa × L is a lower bound of every edge's travel time (admissibility)."""
    field = paper_3d_jet()
    kappa = min_time_per_metre(field, PAPER_TABLE11.v_sim_mps, PAPER_TABLE11.climb_to_m, PAPER_TABLE11.dive_to_m,
                               depth_profile=profile)
    assert kappa > 1.0 / (PAPER_TABLE11.v_sim_mps + field.max_speed())  # the depth band pays
    if profile == "time":  # Jensen: the time profile's bound is the weaker one
        assert kappa < min_time_per_metre(field, PAPER_TABLE11.v_sim_mps, PAPER_TABLE11.climb_to_m,
                                          PAPER_TABLE11.dive_to_m, depth_profile="distance")
    cost = make_edge_cost(field, PAPER_TABLE11.v_sim_mps, PAPER_TABLE11.climb_to_m, PAPER_TABLE11.dive_to_m,
                          depth_profile=profile)
    p, q, t0 = _random_edges(300, seed=5)
    for a, b, t in zip(p, q, t0):
        assert kappa * math.hypot(*(b - a)) <= cost(a[0], a[1], b[0], b[1], t)


# --- exactness of the search -----------------------------------------------------

def _small_graph(sectors=3, obstacles=None):
    return GridGraph((-1.0, 5.0), (-2.4, 2.4), 0.4, sectors, obstacles)


def test_steady_current_equals_static_dijkstra_exactly():
    """Time-invariant jet (omega = c = 0): A*TVE == scipy's Dijkstra over the same edge costs."""
    field = MeanderingJet(omega=0.0, c=0.0, eps=0.3)
    g = _small_graph()
    cost = make_edge_cost(field, 0.5, 0.0, 0.0, 1)
    src, dst, _ = g.edge_arrays()
    xy = g.xy(np.arange(g.nx * g.ny))
    w = np.array([cost(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], 0.0) for a, b in zip(src, dst)])
    ok = np.isfinite(w)
    assert 0 < (~ok).sum() < len(w)  # some edges impassable against the jet, most not
    n = g.nx * g.ny
    M = csr_matrix((w[ok], (src[ok], dst[ok])), shape=(n, n))
    start, goal = (0.2, -2.0), (4.2, 2.0)
    s, t = g.nearest_vertex(*start), g.nearest_vertex(*goal)
    dist = dijkstra(M, directed=True, indices=s)
    for lazy in (True, False):
        for heuristic in (True, False):
            # c_max given: MeanderingJet.max_speed() divides by omega (0 here); the
            # sampled maximum of the jet over all amplitudes is about 1.02
            r = astar_tve(g, field, start, goal, 0.0, 0.5, 0.0, 0.0, lazy=lazy, heuristic=heuristic,
                          c_max_mps=1.2)
            assert r.t_s[-1] == dist[t]
            # and the path's own edge costs add up to every arrival time, bit for bit
            acc = 0.0
            for i, (a, b) in enumerate(zip(r.xy_m[:-1], r.xy_m[1:])):
                acc = acc + cost(a[0], a[1], b[0], b[1], 0.0)
                assert r.t_s[i + 1] == acc


def _reference_td_dijkstra(g, field, start, goal, t0, tactics):
    """Exhaustive time-dependent Dijkstra, written independently with the generic TRAVELTIME."""
    s, goal_v = g.nearest_vertex(*start), g.nearest_vertex(*goal)
    best = {s: t0}
    heap = [(t0, s)]
    done = set()
    while heap:
        t, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        if u == goal_v:
            return t
        for w in g.out_edges(u)[0].tolist():
            if w in done:
                continue
            r = element_travel_time(field, g.xy(u), g.xy(w), t, tactics, 1)
            if r.passable and t + r.t_travel_s < best.get(w, math.inf):
                best[w] = t + r.t_travel_s
                heapq.heappush(heap, (best[w], w))
    return math.inf


def test_time_varying_jet_astar_equals_exhaustive_dijkstra():
    field = MeanderingJet()
    g = GridGraph((-1.0, 4.2), (-2.4, 2.4), 0.4, 3)
    start, goal, t0 = (0.2, -2.0), (3.8, 2.0), 3.0
    ref = _reference_td_dijkstra(g, MeanderingJet(), start, goal, t0, DIMLESS)
    r = astar_tve(g, field, start, goal, t0, 0.5, 0.0, 0.0)
    assert r.t_s[-1] == pytest.approx(ref, rel=1e-12)
    r2 = astar_tve(g, MeanderingJet(), start, goal, t0, 0.5, 0.0, 0.0, heuristic=False, lazy=False,
                   edge_cost=GenericEdgeCost(field, 0.5, 0.0, 0.0, 1, DEFAULT_ACCURACY))
    assert r2.t_s[-1] == pytest.approx(ref, rel=1e-12)
    # the heuristic and lazy evaluation save work
    assert r.cost_function_calls < r2.cost_function_calls


@pytest.mark.parametrize("profile", ["time", "distance"])
def test_3d_jet_with_wind_layer_astar_equals_exhaustive_dijkstra(profile):
    """Where depth matters (the wind layer in the dive band): A*TVE with the inline
    kernel and its profile's heuristic == the exhaustive Dijkstra over the scalar TRAVELTIME."""
    g = GridGraph((-5e3, 35e3), (-20e3, 10e3), 5e3, 3)  # the start of the Table XI route
    start, goal, t0 = (0.0, 0.0), (30e3, -10e3), 2.378 * 86400
    tac = PAPER_TABLE11
    ref_field = paper_3d_jet()
    s_, goal_v = g.nearest_vertex(*start), g.nearest_vertex(*goal)
    best, heap, done, ref = {s_: t0}, [(t0, s_)], set(), math.inf
    while heap:
        t, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        if u == goal_v:
            ref = t
            break
        for w in g.out_edges(u)[0].tolist():
            if w not in done:
                r = element_travel_time(ref_field, g.xy(u), g.xy(w), t, tac, 1, depth_profile=profile)
                if r.passable and t + r.t_travel_s < best.get(w, math.inf):
                    best[w] = t + r.t_travel_s
                    heapq.heappush(heap, (best[w], w))
    res = astar_tve(g, paper_3d_jet(), start, goal, t0, tac.v_sim_mps, tac.climb_to_m, tac.dive_to_m,
                    depth_profile=profile)
    assert res.extra["depth_profile"] == profile
    assert res.t_s[-1] == pytest.approx(ref, rel=1e-12)


# --- obstacles and no path ----------------------------------------------------------

def test_wall_with_gap_routes_through_the_gap():
    wall = [np.array([[1.9, -3.0], [2.1, -3.0], [2.1, 1.1], [1.9, 1.1]]),
            np.array([[1.9, 1.7], [2.1, 1.7], [2.1, 3.0], [1.9, 3.0]])]
    g = _small_graph(obstacles=Obstacles(polygons=wall))
    field = UniformCurrent(0.0, 0.0)
    r = astar_tve(g, field, (0.2, -1.2), (4.2, -1.2), 0.0, 0.5, 0.0, 0.0)
    # the straight route would be 4.0 long; the path climbs through the gap 1.1 < y < 1.7
    assert r.length_m > 4.5
    crossings = [(a, b) for a, b in zip(r.xy_m[:-1], r.xy_m[1:]) if (a[0] - 2.0) * (b[0] - 2.0) < 0]
    assert len(crossings) == 1
    (a, b), = crossings
    y_cross = a[1] + (b[1] - a[1]) * (2.0 - a[0]) / (b[0] - a[0])
    assert 1.1 < y_cross < 1.7
    assert not g.blocked.reshape(-1)[r.vertices].any()
    for a, b in zip(r.xy_m[:-1], r.xy_m[1:]):
        assert not g.segment_blocked(a, b)
    # smoothing keeps clear of the wall and is not slower
    cost = make_edge_cost(field, 0.5, 0.0, 0.0, 1)
    s = smooth_path(r, g, cost, 1)
    assert s.n_legs < r.n_legs
    assert s.travel_time_s <= r.travel_time_s
    for a, b in zip(s.xy_m[:-1], s.xy_m[1:]):
        assert not g.segment_blocked(a, b)


def test_enclosed_goal_is_no_path_quickly():
    box = np.array([[3.0, -1.0], [4.6, -1.0], [4.6, 1.0], [3.0, 1.0]])
    inner = np.array([[3.3, -0.7], [4.3, -0.7], [4.3, 0.7], [3.3, 0.7]])
    # a ring: the outer box minus its inside -- as four wall polygons
    walls = [
        np.array([box[0], box[1], [4.6, -0.7], [3.0, -0.7]]),
        np.array([[3.0, 0.7], [4.6, 0.7], box[2], box[3]]),
        np.array([box[0], [3.3, -1.0], [3.3, 1.0], box[3]]),
        np.array([[4.3, -1.0], box[1], box[2], [4.3, 1.0]]),
    ]
    g = _small_graph(obstacles=Obstacles(polygons=walls))
    # "quickly": no search at all -- only the static reachability check before the search says
    # "enclosed by obstacles" (a search that ran dry says "every route is blocked"); no wall-clock bound
    with pytest.raises(NoPathError, match="enclosed by obstacles"):
        astar_tve(g, UniformCurrent(0.0, 0.0), (0.2, 0.0), (3.8, 0.0), 0.0, 0.5, 0.0, 0.0)
    assert inner[0, 0] < 3.8 < inner[1, 0]


def test_goal_against_a_current_too_strong_is_no_path():
    field = UniformCurrent(0.6, 0.0)  # eastward 0.6 > vehicle 0.5
    g = _small_graph()
    with pytest.raises(NoPathError, match="currents the vehicle cannot beat"):
        astar_tve(g, field, (4.2, 0.0), (0.2, 0.0), 0.0, 0.5, 0.0, 0.0)
    with pytest.raises(NoPathError, match="lies in an obstacle"):
        astar_tve(_small_graph(obstacles=Obstacles(polygons=[np.array([[0, -1], [1, -1], [1, 1.0]])])),
                  field, (0.6, -0.4), (4.2, 0.0), 0.0, 0.5, 0.0, 0.0)


def test_fifo_leaving_later_never_arrives_earlier():
    """The premise of label-setting A*TVE: arrival time grows with departure time (3-D jet edges)."""
    field = paper_3d_jet()
    cost = make_edge_cost(field, PAPER_TABLE11.v_sim_mps, PAPER_TABLE11.climb_to_m, PAPER_TABLE11.dive_to_m)
    p, q, _ = _random_edges(80, seed=6)
    t0 = 2.378 * 86400 + np.linspace(0.0, 86400.0, 97)
    checked = 0
    for a, b in zip(p, q):
        arr = np.array([t + cost(a[0], a[1], b[0], b[1], t) for t in t0])
        fin = np.isfinite(arr)
        if fin.all():
            checked += 1
            assert np.all(np.diff(arr) > 0)
    assert checked >= 10
