"""``simstack currents FILE...``: what the reader finds in a current file -- the first thing to run on one.

Prints the velocity variables and the rule that chose them, their units,
the grid, depth levels, time span, land fraction, water depth and speed
statistics at a few depths (``--json``: the same as one object, the
``GriddedCurrent.describe()`` dict).
"""

from __future__ import annotations

import argparse
import json
import sys


def register(sub) -> None:
    p = sub.add_parser("currents", help="what simstack reads in current file(s): variables, units, grid, times, land",
                       description=__doc__.split("\n\n")[0],
                       epilog="examples:\n"
                              "  simstack currents tests/data/currents/hycom_glby0.08_expt93.0_2019030712_t003_uv3z_capehatteras.nc\n"
                              "  simstack currents 'tests/data/currents/hfradar_maracoos_6km_oi_20190101_hourly/*.nc' --json",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("files", nargs="+", metavar="FILE",
                   help="NetCDF / Zarr file(s), comma lists, globs or a folder: read together as one time series")
    p.add_argument("--json", action="store_true", help="print the description as one JSON object")
    p.set_defaults(func=run)


def _files(args) -> list[str]:
    out: list[str] = []
    for f in args.files:
        out.extend(p for p in f.split(",") if p.strip())
    return out


def run(args: argparse.Namespace) -> int:
    from simstack.ocean.gridded import open_currents

    g = open_currents(_files(args))  # CurrentsError is a UserError: one line, exit 2
    d = g.describe()
    if args.json:
        json.dump(d, sys.stdout)
        sys.stdout.write("\n")
        return 0
    files = d["files"]
    print(f"{files[0]}" + (f" (+{len(files) - 1} more files)" if len(files) > 1 else ""))
    for c in ("u", "v"):
        print(f"  {c}: {d[c]['variable']} ({d[c]['how']}), units {d[c]['units']!r}")
    gr = d["grid"]
    step = f", step {gr['dlon_deg']:.4g} x {gr['dlat_deg']:.4g} deg" if gr["dlon_deg"] else ""
    print(f"  grid: {gr['kind']}, {gr['nx']} x {gr['ny']} nodes, lon {gr['lon_deg'][0]:.3f}..{gr['lon_deg'][1]:.3f}, "
          f"lat {gr['lat_deg'][0]:.3f}..{gr['lat_deg'][1]:.3f}{step}")
    if "rotation" in d:
        print(f"  vectors: {d['rotation']}")
    z = d["depth_levels_m"]
    zs = ", ".join(f"{v:g}" for v in z[:8]) + (f", ... {z[-1]:g}" if len(z) > 8 else "")
    print(f"  depth: {d['depth']}; {len(z)} level(s): {zs} m")
    t = d["times"]
    print(f"  time: {d['time']}; {t['n']} time(s) {t['first']} .. {t['last']} (field time 0 = {t['epoch']})")
    print(f"  land / no data: {d['land']}; {100 * d['land_fraction']:.1f} % of the nodes")
    if "coverage" in d:
        print(f"  coverage: {d['coverage']}")
    if "decoding" in d:
        print(f"  decoding: {d['decoding']}")
    if d["water_depth_m"]:
        wd = d["water_depth_m"]
        print(f"  water depth (last level with data): {wd['min']:g} .. {wd['max']:g} m")
    print(f"  speed (m/s) over water nodes and times, max {d['max_speed_mps']:.3f}:")
    for s in d["speed_at_depth"]:
        print(f"    {s['depth_m']:7g} m: mean {s['mean']:.3f}, 95 % {s['p95']:.3f}, max {s['max']:.3f} "
              f"({s['nodes']} nodes)")
    return 0
