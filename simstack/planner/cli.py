"""``simstack plan SCENARIO``: the A*TVE plan of a scenario file, Table XI style.

Prints graph size, cost-function and current-model calls, computing time and
the length, legs and travel time of the unsmoothed and smoothed paths beside
the paper's figures (the scenario's ``[paper]`` table), and writes the path
files that ``simstack dr-list`` reads (``<name>_unsmoothed.csv``,
``<name>_smoothed.csv`` in ``--out``, default ``logs/``). ``--json`` prints
the same figures as one JSON object on stdout instead.

Without a scenario, ``--field FILE --start LAT,LON --goal LAT,LON
--start-time ISO8601`` plans on a current file
(:mod:`simstack.planner.field_plan`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from simstack.errors import UserError


def register(sub) -> None:
    from simstack.limits import DEPTH_M, GRID_KM, SECTORS, VEHICLE_SPEED_MPS, arg

    p = sub.add_parser(
        "plan",
        help="plan a time-optimal path for a scenario file (A*TVE + smoothing)",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument("scenario", metavar="SCENARIO", nargs="?",
                   help="scenario TOML file, e.g. missions/table11.toml (or plan on a current file with --field)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="folder for the path files (default: logs/; with --field logs/plan/)")
    f = p.add_argument_group("plan on a current file without a scenario (writes DIR/path.csv, DIR/dr_list.csv, "
                             "DIR/goto_l10.ma)")
    f.add_argument("--field", metavar="FILE", help="current file(s): FILE.nc[,FILE...], a glob or a folder")
    f.add_argument("--start", metavar="LAT,LON", help="start position: decimal degrees (-38.5,30.0) or DD MM.mmm (-38 30.0,30 00.0; 38 30.0S,...); the local x/y origin")
    f.add_argument("--goal", metavar="LAT,LON", help="goal position, as --start")
    f.add_argument("--start-time", metavar="ISO8601", help="departure, UTC (e.g. 2019-03-07T15:00:00Z)")
    f.add_argument("--grid-km", type=arg(GRID_KM), default=2.0, metavar="K", help="grid spacing in km (default 2)")
    f.add_argument("--v-sim", type=arg(VEHICLE_SPEED_MPS), metavar="M/S", help="speed through water (default Table XI: 0.382)")
    f.add_argument("--v-dr", type=arg(VEHICLE_SPEED_MPS), metavar="M/S", help="speed the dead reckoning believes (default 0.342)")
    f.add_argument("--climb-to", type=arg(DEPTH_M), metavar="M", help="climb-to depth (default 2.52)")
    f.add_argument("--dive-to", type=arg(DEPTH_M), metavar="M", help="dive-to depth (default 102.48)")
    f.add_argument("--min-water-depth", type=arg(DEPTH_M), metavar="M",
                   help="water shallower than this is impassable (3-D files; default: the dive-to depth)")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object on stdout")
    p.add_argument("--sectors", type=arg(SECTORS, integer=True), metavar="N", help="override the graph's n-sector structure (1, 2, 3, ...)")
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

    if args.field is not None:
        if args.scenario is not None:
            raise UserError("give a SCENARIO or --field FILE --start --goal --start-time, not both")
        return _run_field(args)
    if args.scenario is None:
        raise UserError("give a SCENARIO file, or --field FILE --start LAT,LON --goal LAT,LON --start-time ISO8601")
    args.out = args.out or "logs"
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
    snap = res.unsmoothed.extra.get("start_snap", 0.0)
    if snap > 1e-9 * sc.grid_m:
        print(f"note: the start is not on a grid vertex; planned from the nearest vertex, {snap:.6g} away")
    if not d["goal_reached"]:
        print(f"note: {res.unsmoothed.message}")
    for f in files:
        print(f"wrote {f}")
    return 0


def _run_field(args: argparse.Namespace) -> int:
    """``simstack plan --field FILE --start --goal --start-time``: plan, write path / DR list / .ma."""
    from simstack.planner.astar import NoPathError
    from simstack.geo import parse_latlon
    from simstack.guidance.field_mission import plan_on_field
    from simstack.tactics import PAPER_TABLE11, Tactics

    for opt in ("start", "goal", "start_time"):
        if getattr(args, opt) is None:
            raise UserError(f"--field needs --{opt.replace('_', '-')}")
    start = parse_latlon(args.start, "--start")
    goal = parse_latlon(args.goal, "--goal")
    b = PAPER_TABLE11
    try:
        tac = Tactics(v_sim_mps=args.v_sim if args.v_sim is not None else b.v_sim_mps,
                      v_dr_mps=args.v_dr if args.v_dr is not None else (args.v_sim or b.v_dr_mps),
                      climb_to_m=args.climb_to if args.climb_to is not None else b.climb_to_m,
                      dive_to_m=args.dive_to if args.dive_to is not None else b.dive_to_m)
    except ValueError as e:
        raise UserError(f"tactics: {e}") from None
    out = None if args.no_write else (args.out or "logs/plan")
    try:
        fp = plan_on_field(args.field, start, goal, args.start_time, out_dir=out, grid_km=args.grid_km,
                           sectors=args.sectors or 3, tactics=tac, min_water_depth_m=args.min_water_depth,
                           smooth=not args.no_smooth)
    except NoPathError as e:
        print(f"simstack plan: no path: {e}", file=sys.stderr)
        return 1
    d = fp.to_dict()
    d["files"] = [str(f) for f in fp.files.values()]
    if args.json:
        json.dump(d, sys.stdout)
        sys.stdout.write("\n")
        return 0
    p = d["smoothed"] or d["unsmoothed"]
    print(f"{args.field}: {d['sectors']}-sector {args.grid_km:g} km grid, {d['vertices']} vertices (land removed), "
          f"{d['edges']} edges")
    print(f"from {start[0]:.4f},{start[1]:.4f} at {args.start_time} to {goal[0]:.4f},{goal[1]:.4f}: "
          f"{p['length_km']:.1f} km, {p['waypoints']} legs, {p['travel_time_s'] / 3600.0:.2f} h "
          f"({d['computing_time_s']:.3f} s, {d['current_model_calls']} current-model calls)")
    if not d["goal_reached"]:
        print(f"note: {fp.plan.unsmoothed.message}")
    for f in fp.files.values():
        print(f"wrote {f}")
    if "dr_list" in fp.files:
        print(f"fly it: simstack run {fp.files['dr_list']} --field {args.field}")
    return 0
