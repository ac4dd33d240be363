"""Benchmark: gridded currents (real HYCOM / HF-radar files) against the analytic jet.

Prints, each as min / median / max over interleaved runs (the machine is shared:
say the load when quoting):

1. current-model calls per second through ``CurrentField.velocity`` (vectorised,
   100 000 points a call, and scalar calls, as a driver sub-step makes them) and
   inside the planner's compiled edge kernel (points per second of A*TVE edges),
   gridded (Cape Hatteras HYCOM, 40 levels) vs ``paper_3d_jet``;
2. the plan time for the Cape Hatteras route (graph with land/shelf, A*TVE search,
   smoothing), 2 km 3-sector grid;
3. the Glider Simulator's mission-h/min flying the same DR list in the gridded
   field vs in the analytic jet (goal: within 1.5x).

    python benchmarks/gridded_currents.py [--runs N]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from simstack.ocean import open_currents, paper_3d_jet  # noqa: E402
from simstack.planner.astar import make_edge_cost  # noqa: E402

DATA = ROOT / "tests" / "data" / "currents"
HATTERAS = DATA / "hycom_glby0.08_expt93.0_2019030712_t003_uv3z_capehatteras.nc"
ROUTE = ((34.5, -75.1), (35.3, -74.5), "2019-03-07T15:00:00Z")


def _stats(xs):
    return f"min {min(xs):.4g}  median {statistics.median(xs):.4g}  max {max(xs):.4g}"


def _fields():
    from simstack.geo import LocalFrame

    frame = LocalFrame(*ROUTE[0])
    return {"grid": open_currents(HATTERAS, frame=frame), "jet": paper_3d_jet()}


def _points(name, f, n, rng):
    if name == "grid":
        x0, x1, y0, y1 = f.bounds_xy_m
        return (rng.uniform(x0, x1, n), rng.uniform(y0, y1, n), rng.uniform(0, 200, n), np.zeros(n))
    return (rng.uniform(-3e5, 3e5, n), rng.uniform(-1.5e5, 1.5e5, n), rng.uniform(0, 200, n),
            rng.uniform(0, 3e5, n))


def calls_per_second(runs: int) -> None:
    fields = _fields()
    rng = np.random.default_rng(0)
    pts = {k: _points(k, f, 100_000, rng) for k, f in fields.items()}
    vec = {k: [] for k in fields}
    sca = {k: [] for k in fields}
    ker = {k: [] for k in fields}
    costs = {k: make_edge_cost(f, 0.382, 2.52, 102.48, 1, None) for k, f in fields.items()}
    edges = {}
    for k, f in fields.items():
        x, y = (pts[k][0][:2000], pts[k][1][:2000])
        edges[k] = (x, y, x + 3000.0, y + 3000.0)
    for _ in range(runs):
        for k, f in fields.items():
            x, y, z, t = pts[k]
            t0 = time.perf_counter()
            f.velocity(x, y, z, t)
            vec[k].append(len(x) / (time.perf_counter() - t0))
            xs, ys, zs, ts = (a[:20000].tolist() for a in (x, y, z, t))
            t0 = time.perf_counter()
            for a, b, c, d in zip(xs, ys, zs, ts):
                f.velocity(a, b, c, d)
            sca[k].append(len(xs) / (time.perf_counter() - t0))
            c0 = f.calls
            cost = costs[k]
            ax, ay, bx, by = edges[k]
            t0 = time.perf_counter()
            for i in range(len(ax)):
                cost(ax[i], ay[i], bx[i], by[i], 0.0)
            ker[k].append((f.calls - c0) / (time.perf_counter() - t0))
    print("1. current-model calls per second (gridded: Cape Hatteras HYCOM 40 levels; analytic: paper_3d_jet)")
    for label, d in (("velocity(), 100 000 points a call", vec), ("velocity(), one point a call", sca),
                     ("inside the A*TVE edge kernel", ker)):
        g, j = statistics.median(d["grid"]), statistics.median(d["jet"])
        print(f"   {label}:")
        print(f"     grid  {_stats(d['grid'])}")
        print(f"     jet   {_stats(d['jet'])}")
        print(f"     grid / jet (medians) {g / j:.2f}")


def plan_time(runs: int) -> None:
    from simstack.planner.field_plan import field_scenario
    from simstack.planner.plan import plan_scenario

    tot, search, graph = [], [], []
    res = None
    for _ in range(runs):
        t0 = time.perf_counter()
        sc, _f = field_scenario(str(HATTERAS), *ROUTE, grid_km=2.0, sectors=3)
        res = plan_scenario(sc)
        tot.append(time.perf_counter() - t0)
        search.append(res.computing_time_s)
        graph.append(res.graph_time_s)
    p = res.smoothed or res.unsmoothed
    print(f"2. Cape Hatteras plan {ROUTE[0]} -> {ROUTE[1]}, 2 km 3-sector grid: {res.vertices} vertices, "
          f"{res.edges} edges, {res.cost_function_calls} cost-function and {res.current_model_calls} current-model "
          f"calls; {p.length_m / 1000:.1f} km in {p.travel_time_s / 3600:.2f} h")
    print(f"   A*TVE search s   {_stats(search)}")
    print(f"   graph (land) s   {_stats(graph)}")
    print(f"   total s          {_stats(tot)}  (file already read; includes smoothing)")


def glider_speed(runs: int) -> None:
    import json
    import subprocess
    import tempfile

    from simstack.guidance.field_mission import plan_on_field

    out = Path(tempfile.mkdtemp(prefix="gridded_bench_"))
    plan_on_field(str(HATTERAS), *ROUTE, out_dir=out, grid_km=3.0, sectors=2)
    dr = out / "dr_list.csv"
    rates = {"grid": [], "jet": []}
    hours = {}
    for _ in range(runs):
        for k, spec in (("grid", str(HATTERAS)), ("jet", "paper_3d_jet")):
            r = subprocess.run([sys.executable, "-m", "simstack", "run", str(dr), "--field", spec, "--json"],
                               capture_output=True, text=True, check=True, cwd=ROOT)
            s = json.loads(r.stdout)
            rates[k].append(s["mission_hours"] * 60.0 / s["wall_s"])
            hours[k] = s["mission_hours"]
    g, j = statistics.median(rates["grid"]), statistics.median(rates["jet"])
    print(f"3. Glider Simulator, the Cape Hatteras DR list ({hours['grid']:.1f} mission h in the grid, "
          f"{hours['jet']:.1f} h in the jet), mission-h per wall minute:")
    print(f"     grid  {_stats(rates['grid'])}")
    print(f"     jet   {_stats(rates['jet'])}")
    print(f"     jet / grid (medians) {j / g:.2f}  (goal <= 1.5)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    calls_per_second(a.runs)
    plan_time(a.runs)
    glider_speed(max(3, a.runs // 2))


if __name__ == "__main__":
    main()
