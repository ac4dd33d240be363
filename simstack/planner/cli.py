"""``simstack plan SCENARIO``: the A*TVE plan of a scenario file, Table XI style.

Prints graph size, cost-function and current-model calls, computing time and
the length, legs and travel time of the unsmoothed and smoothed paths beside
the paper's figures (the scenario's ``[paper]`` table), and writes the path
files that ``simstack dr-list`` reads (``<name>_unsmoothed.csv``,
``<name>_smoothed.csv`` in ``--out``, default ``logs/``). ``--json`` prints
the same figures as one JSON object on stdout instead.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from simstack.errors import UserError


def register(sub) -> None:
    p = sub.add_parser(
        "plan",
        help="plan a time-optimal path for a scenario file (A*TVE + smoothing)",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario TOML file, e.g. missions/table11.toml")
    p.add_argument("--out", metavar="DIR", default="logs", help="folder for the path files (default: logs/)")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object on stdout")
    p.add_argument("--sectors", type=int, metavar="N", help="override the graph's n-sector structure (1, 2, 3, ...)")
    p.add_argument("--no-smooth", action="store_true", help="skip smoothing")
    p.add_argument("--no-write", action="store_true", help="do not write path files")
    p.set_defaults(func=run)


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, int):
        return f"{v:d}"
    return f"{v:.4g}" if abs(v) < 1 else f"{v:.6g}"


def run(args: argparse.Namespace) -> int:
    from simstack.planner.astar import NoPathError
    from simstack.planner.plan import plan_scenario
    from simstack.planner.scenario import ScenarioError, load_scenario

    if args.sectors is not None:
        from simstack.limits import SECTORS
        SECTORS.check(args.sectors, "--sectors")
    try:
        sc = load_scenario(args.scenario)
    except ScenarioError as e:
        raise UserError(str(e)) from None
    try:
        res = plan_scenario(sc, sectors=args.sectors, smooth=False if args.no_smooth else None)
    except NoPathError as e:
        print(f"simstack plan: no path: {e}", file=sys.stderr)
        return 1
    files: list[Path] = []
    if not args.no_write:
        try:
            files = res.write(args.out)
        except OSError as e:
            raise UserError(f"cannot write path files into {args.out}: {e.strerror}") from None
    d = res.to_dict()
    d["files"] = [str(f) for f in files]
    if args.json:
        json.dump(d, sys.stdout)
        sys.stdout.write("\n")
        return 0
    paper = sc.paper
    lu, tu = ("", "") if sc.dimensionless else (" km", " d")
    rows = [
        ("No. of vertices", d["vertices"], paper.get("vertices")),
        ("No. of edges", d["edges"], paper.get("edges")),
        ("No. of cost function calls", d["cost_function_calls"], paper.get("cost_function_calls")),
        ("No. of current model calls", d["current_model_calls"], paper.get("current_model_calls")),
        ("Computing time (s)", d["computing_time_s"], paper.get("computing_time_s")),
    ]
    for which in ("unsmoothed", "smoothed"):
        p = d[which]
        if p is None:
            continue
        W = which.capitalize()
        rows += [
            (f"Length {which} path{lu}", p["length_km"], paper.get(f"{which}_length_km")),
            (f"No. of waypoints (legs) {which}", p["waypoints"], paper.get(f"{which}_waypoints")),
            (f"Travel time {W.lower()} path{tu}", p["travel_time_d"], paper.get(f"{which}_travel_time_d")),
        ]
    print(f"{sc.name}: {sc.description}" if sc.description else sc.name)
    print(f"{d['sectors']}-sector grid, {res.unsmoothed.n_expanded} vertices expanded, "
          f"graph built in {res.graph_time_s:.3f} s, dive depth linear in {sc.depth_profile}")
    w = max(len(r[0]) for r in rows)
    print(f"{'':{w}}  {'simstack':>12}  {'paper':>12}")
    for name, ours, theirs in rows:
        print(f"{name:{w}}  {_fmt(ours):>12}  {_fmt(theirs):>12}")
    for key, what in (("start_snap", "start"), ("goal_snap", "goal")):
        snap = res.unsmoothed.extra.get(key, 0.0)
        if snap > 1e-9 * sc.grid_m:
            print(f"note: the {what} is not on a grid vertex; planned from the nearest vertex, {snap:.6g} away")
    for f in files:
        print(f"wrote {f}")
    return 0
