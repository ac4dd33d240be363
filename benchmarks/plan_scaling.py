"""Benchmark: how ``plan --field`` scales with the grid spacing, the route's length and the file's size.

Each case plans in a fresh process (so its peak memory is its own) and prints one row: the graph's
vertices (land removed) and edges, the vertices A*TVE expanded, the CPU seconds of reading the file and of the plan (the corridor's graph,
the search, smoothing), the whole process's CPU seconds and peak RSS (MiB, the interpreter and its
libraries included), and the plan's CPU per expanded vertex -- which must not grow with the file's size: the same Long Island route is planned on the 1000 x 1000 km CMEMS extract
and, given its path, on the full CMEMS North Atlantic file (661 x 1441 nodes).

    python benchmarks/plan_scaling.py [--natl PATH/cmems_glo12_anfc_P1D_20240101_natl_surface.nc]

Files: HYCOM Cape Hatteras (3-D, 40 levels), the CMEMS North Atlantic extract (surface), the MARACOOS
HF-radar day (24 hourly files, time-varying) in tests/data/currents; the full NATL file by path.
The machine is shared: say its load when quoting the CPU figures.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "currents"
HATTERAS = DATA / "hycom_glby0.08_expt93.0_2019030712_t003_uv3z_capehatteras.nc"
EXTRACT = DATA / "cmems_glo12_anfc_P1D_20240101_natl_surface_extract.nc"
HFR = DATA / "hfradar_maracoos_6km_oi_20190101_hourly"
LONG_ISLAND = ((40.55, -73.8), (41.15, -72.0))
CMEMS_WHEN = "2024-01-01T00:00:00Z"


def cases(natl: str | None) -> list[tuple[str, str, tuple, tuple, str, float]]:
    """(label, field, start, goal, start time, grid km) for every row."""
    hat_when, hfr_when = "2019-03-07T15:00:00Z", "2019-01-01T00:00:00Z"
    rows = []
    for km in (1.0, 2.0, 4.0):
        rows.append(("hatteras 60 km", str(HATTERAS), (34.5, -75.1), (34.9, -74.7), hat_when, km))
        rows.append(("hatteras 105 km", str(HATTERAS), (34.5, -75.1), (35.3, -74.5), hat_when, km))
    for km in (2.0, 4.0):
        rows.append(("hf radar 25 km", str(HFR), (40.0, -73.0), (40.15, -72.8), hfr_when, km))
    for km in (2.0, 4.0):
        rows.append(("extract long island 160 km", str(EXTRACT), *LONG_ISLAND, CMEMS_WHEN, km))
        rows.append(("extract 60 km", str(EXTRACT), (40.3, -70.2), (40.6, -69.6), CMEMS_WHEN, km))
    if natl:
        for km in (2.0, 4.0):
            rows.append(("NATL long island 160 km", natl, *LONG_ISLAND, CMEMS_WHEN, km))
            rows.append(("NATL 60 km", natl, (40.3, -70.2), (40.6, -69.6), CMEMS_WHEN, km))
    return rows


def one(field: str, start: str, goal: str, when: str, km: float) -> None:
    """Plan one case in this process; print its figures as one JSON line."""
    sys.path.insert(0, str(ROOT))
    from simstack.geo import parse_latlon
    from simstack.guidance.field_mission import plan_on_field

    from simstack.ocean.factory import open_field_files

    c0 = time.process_time()
    open_field_files(field)  # read once: the plan below takes it from the process's cache
    read_cpu = time.process_time() - c0
    c0 = time.process_time()
    fp = plan_on_field(field, parse_latlon(start, "start"), parse_latlon(goal, "goal"), when, out_dir=None,
                       grid_km=km)
    plan_cpu = time.process_time() - c0
    ru = resource.getrusage(resource.RUSAGE_SELF)
    p = fp.plan
    print(json.dumps({"vertices": p.vertices, "edges": p.edges, "expanded": p.unsmoothed.n_expanded,
                      "read_cpu_s": read_cpu, "plan_cpu_s": plan_cpu, "process_cpu_s": ru.ru_utime + ru.ru_stime,
                      "peak_mib": ru.ru_maxrss / 1024.0, "travel_time_d": p.smoothed.travel_time_s / 86400.0,
                      "corridor_tries": fp.corridor["tries"], "goal_reached": p.to_dict()["goal_reached"]}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--natl", help="the full CMEMS North Atlantic daily file (cmems_glo12_anfc_P1D_20240101_natl_surface.nc)")
    ap.add_argument("--one", nargs=5, metavar=("FIELD", "START", "GOAL", "WHEN", "KM"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        one(*a.one[:4], float(a.one[4]))
        return
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    head = (f"{'case':28} {'km':>4} {'vertices':>9} {'edges':>9} {'expanded':>9} {'read CPU s':>10} {'plan CPU s':>10} "
            f"{'proc CPU s':>10} {'peak MiB':>8} {'us/expanded':>11} {'days':>6}")
    print(head)
    for label, field, start, goal, when, km in cases(a.natl):
        out = subprocess.run([sys.executable, __file__, "--one", field, f"{start[0]},{start[1]}",
                              f"{goal[0]},{goal[1]}", when, str(km)], capture_output=True, text=True,
                             env={**os.environ, "PYTHONPATH": str(ROOT)})
        if out.returncode != 0:
            print(f"{label:28} {km:4g} failed: {out.stderr.strip().splitlines()[-1] if out.stderr else out.returncode}")
            continue
        r = json.loads(out.stdout.strip().splitlines()[-1])
        per = 1e6 * r["plan_cpu_s"] / max(r["expanded"], 1)
        print(f"{label:28} {km:4g} {r['vertices']:9d} {r['edges']:9d} {r['expanded']:9d} {r['read_cpu_s']:10.2f} {r['plan_cpu_s']:10.2f} "
              f"{r['process_cpu_s']:10.2f} {r['peak_mib']:8.0f} {per:11.0f} {r['travel_time_d']:6.3f}")


if __name__ == "__main__":
    main()
