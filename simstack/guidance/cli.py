"""Subcommands ``dr-list`` and ``simple-sim``.

``simstack dr-list PATH.csv`` turns a planned path (``simstack plan`` output,
or any ``simstack path v1`` file) into a dead-reckoning waypoint list and/or a
timed heading list (paper Table I), with the heading of every leg chosen by
CALC, SIM or OPT. ``simstack simple-sim LIST.csv`` flies such a list through
the current field with the Simple Simulator (Table III) and reports where the
glider really ends up.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from simstack.errors import UserError
from simstack.guidance.common import GuidanceError, math_to_compass_deg
from simstack.guidance.headings import METHODS, N_SEGMENTS, SIM_MEANS, XTOL_RAD
from simstack.guidance.bracketing import METHODS as BRACKETS
from simstack.guidance.lists import (
    DRListFailed,
    create_dr_list,
    read_dr_list,
    read_heading_list,
    sniff_list_kind,
)
from simstack.guidance.goto_ma import goto_list_ma
from simstack.guidance.simple_sim import fly_dr_list, fly_heading_list
from simstack.path import PathFileError, PlannedPath
from simstack.ocean.factory import is_file_spec, make_field
from simstack.tactics import Tactics

from simstack.guidance.options import (
    _PAPER_BASE,
    _add_field_options,
    _check_units,
    _labels,
    _out,
    _scenario,
    _scenario_field_name,
    field_tactics_origin,
    parse_origin,
    step_control,
)


# ---------------------------------------------------------------------------
# dr-list
# ---------------------------------------------------------------------------

def _dr_list(args: argparse.Namespace) -> int:
    try:
        path = PlannedPath.read(args.path)
    except PathFileError as e:
        raise UserError(str(e)) from None
    field, tactics, origin = field_tactics_origin(args, path.meta)
    if args.vehicle:  # tactics measured on that vehicle (simstack tactical); explicit options still win
        from simstack.glidersim.dr_check import vehicle_tactics
        try:
            vs, vd, zc, zd = vehicle_tactics(args.vehicle)
        except ValueError as e:
            raise UserError(f"--vehicle: {e}") from None
        tactics = Tactics(args.v_sim or vs, args.v_dr or vd, args.climb_to if args.climb_to is not None else zc,
                          args.dive_to if args.dive_to is not None else zd)
    ctl = step_control(args)
    _check_units(args.path, path.meta, field)
    if args.json and "-" in (args.output, args.heading_list, args.ma):
        raise UserError("--json prints to stdout: write the lists to files, not '-'")
    if args.ma and origin is None:
        raise UserError("--ma needs the lat/lon of the local origin: add --origin LAT,LON (or a --scenario with one)")
    try:
        dr = create_dr_list(field, path, tactics, args.method, bracket=args.bracket, xtol_rad=args.xtol_rad,
                            n_segments=args.n_segments, control=ctl, origin=origin, sim_mean=args.sim_mean)
    except DRListFailed as e:
        print(f"simstack dr-list: {e}", file=sys.stderr)
        return 1
    except GuidanceError as e:
        raise UserError(str(e)) from None
    if args.scenario:
        dr.meta["scenario"] = Path(args.scenario).name
    dr.meta["field"] = args.field or (_scenario_field_name(args) if args.scenario else "paper_3d_jet")
    dr.meta["path_file"] = Path(args.path).name
    out = args.output
    if out is None and not (args.ma or args.heading_list):
        out = str(Path(args.path).with_name(Path(args.path).stem + f"_dr_{args.method.lower()}.csv"))
    _out(out, dr.to_csv())
    if args.heading_list:
        _out(args.heading_list, dr.heading_list().to_csv())
    if args.ma:
        try:
            _out(args.ma, goto_list_ma(dr, origin, args.wpt_dist))
        except GuidanceError as e:
            raise UserError(str(e)) from None
    summary = {
        "method": dr.method, "bracket": args.bracket if dr.method == "OPT" else None,
        "n_legs": dr.n_legs, "position_error": dr.position_error, "time_delay_s": dr.time_delay_s,
        "planned_travel_time_s": path.travel_time_s, "simulated_travel_time_s": float(dr.t_s[-1]),
        "error_function_calls": dr.nfev, "current_calls": dr.current_calls,
        "legs": [
            {"leg": i + 1, "heading_deg": float(math_to_compass_deg(h.heading_rad)), "t_travel_s": float(dr.t_travel_s[i]),
             "error_function_calls": h.nfev, "current_calls": h.current_calls, "ok": h.success,
             **({"message": h.message} if h.message != "ok" else {})}
            for i, h in enumerate(dr.heading_results)
        ],
        "outputs": {k: v for k, v in (("dr_list", out), ("heading_list", args.heading_list), ("ma", args.ma)) if v},
    }
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    if out == "-" or args.heading_list == "-" or args.ma == "-":
        return 0
    su = " m/s" if _labels(field)[1] else ""
    print(f"DR waypoint list by {dr.method}" + (f" ({args.bracket})" if dr.method == "OPT" else "")
          + f": {dr.n_legs} legs, v_dr {tactics.v_dr_mps}{su}, v_sim {tactics.v_sim_mps}{su}")
    print(" leg  heading(deg)  travel time(s)  errfn calls  current calls")
    for leg in summary["legs"]:
        flag = "" if leg["ok"] else f"  ! {leg.get('message', '')}"
        print(f"{leg['leg']:4d}  {leg['heading_deg']:12.3f}  {leg['t_travel_s']:14.1f}  "
              f"{leg['error_function_calls']:11d}  {leg['current_calls']:13d}{flag}")
    lu, tu = _labels(field)
    print(f"position error at the goal: {dr.position_error:.6g}{lu}")
    print(f"time delay: {dr.time_delay_s:+.6g}{tu} (simulated {dr.t_s[-1]:.6g}{tu}, planned {path.travel_time_s:.6g}{tu})")
    for k, v in summary["outputs"].items():
        print(f"wrote {k}: {v}")
    return 0


# ---------------------------------------------------------------------------
# simple-sim
# ---------------------------------------------------------------------------

def _simple_sim(args: argparse.Namespace) -> int:
    """``simstack simple-sim LIST``: fly a DR or heading list in the Simple Simulator and say where it ends."""
    if args.json and args.track == "-":
        raise UserError("--json prints to stdout: write the track to a file, not '-'")
    kind = _sniff(args.list)
    try:
        lst = read_dr_list(args.list) if kind == "dr" else read_heading_list(args.list)
    except GuidanceError as e:
        raise UserError(str(e)) from None
    field, base, origin = _sim_field(args, lst)
    v_sim = _sim_speed(args, lst, kind, base)
    res, planned_t = _fly_list(args, lst, kind, field, base, v_sim)
    res.meta.update({"list": Path(args.list).name, "field": args.field or lst.meta.get("field", repr(field)),
                     "v_sim_mps": v_sim})
    summary = _sim_summary(args, kind, res, origin, field, planned_t)
    if args.track:
        _out(args.track, res.track_csv())
        summary["track"] = args.track
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    if args.track == "-":
        return 0
    _print_sim(args, summary, res, field, v_sim, origin)
    return 0


def _sim_field(args: argparse.Namespace, lst):
    """(field, base tactics, origin): the --scenario's, else the field the list was made for if it names
    one of ours (the paper's by default); a --field replaces either."""
    sc = _scenario(args)
    o = parse_origin(args.origin)
    if sc is not None:
        field, base, origin = sc
        origin = o or origin or lst.origin
        if args.field is not None:
            field = make_field(args.field, frame=origin)
        return field, base, origin
    name = args.field or lst.meta.get("field", "paper_3d_jet")
    if args.field is None and not (name in _PAPER_BASE or name.startswith("uniform:")):
        made = f"the scenario {lst.meta['scenario']}" if "scenario" in lst.meta else f"the field {name!r}"
        raise UserError(f"{args.list}: made for {made}; pass the same --scenario FILE (or a --field)")
    origin = o or lst.origin
    if is_file_spec(name) and origin is None:
        raise UserError(f"--field {name}: a current file needs the list's origin or --origin LAT,LON")
    try:
        field = make_field(name, frame=origin)
    except UserError as e:  # (fuzz) the list's own '# field:' line is at fault, not a --field option
        if args.field is not None:
            raise
        from simstack.guidance.lists import meta_line
        raise UserError(f"{args.list}:{meta_line(args.list, 'field')}: '# field: {name}': "
                        f"{str(e).split(': ', 1)[-1]}") from None
    return field, _PAPER_BASE.get(name), origin


def _sim_speed(args: argparse.Namespace, lst, kind: str, base) -> float:
    """The simulation speed (m/s): --v-sim, else the list's, else its ``# v_sim_mps:`` line, else the base's."""
    v_sim = args.v_sim
    if v_sim is None:
        v_sim = getattr(lst, "v_sim_mps", None) if kind == "dr" else None
    if v_sim is None and "v_sim_mps" in lst.meta:
        try:
            v_sim = float(lst.meta["v_sim_mps"])
        except ValueError:
            raise UserError(f"{args.list}: '# v_sim_mps: {lst.meta['v_sim_mps']}' is not a speed; "
                            "fix it or give --v-sim") from None
    if v_sim is None and base is not None:
        v_sim = base.v_sim_mps
    if v_sim is None:
        raise UserError("give the simulation speed --v-sim (m/s): the list does not say it")
    from simstack.limits import VEHICLE_SPEED_MPS
    VEHICLE_SPEED_MPS.check(v_sim, "--v-sim")  # 1e6 m/s put the glider at latitude -1174901
    return v_sim


def _fly_list(args: argparse.Namespace, lst, kind: str, field, base, v_sim: float):
    """Fly the list (depths: the options, else the list's, else the base's); returns the result and the
    planned duration (s)."""
    ctl = step_control(args)
    try:
        if kind == "dr":
            v_dr = args.v_dr if args.v_dr is not None else lst.v_dr_mps
            zc = lst.climb_to_m if args.climb_to is None else args.climb_to
            zd = lst.dive_to_m if args.dive_to is None else args.dive_to
            return fly_dr_list(field, lst.xy_dr, lst.start_time_s, v_dr, v_sim, zc, zd, ctl), float(lst.t_s[-1])
        zc = args.climb_to if args.climb_to is not None else (lst.climb_to_m if lst.climb_to_m is not None
                                                              else (base.climb_to_m if base else 0.0))
        zd = args.dive_to if args.dive_to is not None else (lst.dive_to_m if lst.dive_to_m is not None
                                                            else (base.dive_to_m if base else 0.0))
        res = fly_heading_list(field, lst.start_xy, lst.start_time_s, lst.t_s, lst.headings_rad, lst.end_t_s,
                               v_sim, zc, zd, ctl)
        return res, float(lst.end_t_s)
    except GuidanceError as e:
        raise UserError(f"{args.list}: {e}") from None


def _sim_summary(args: argparse.Namespace, kind: str, res, origin, field, planned_t: float) -> dict:
    """The ``--json`` summary: the end (and its lat/lon), and against --path the error to its goal."""
    summary = {
        "list": str(args.list), "kind": "dr_list" if kind == "dr" else "heading_list",
        "end_x": float(res.end_xy[0]), "end_y": float(res.end_xy[1]),
        "duration_s": res.duration_s, "start_time_s": res.start_time_s,
        "legs": int(len(res.leg_end_t_s)), "steps": res.nsteps, "rejected_steps": res.nrejected,
        "current_calls": res.current_calls,
    }
    if origin is not None:
        lat, lon = origin.to_latlon(res.end_xy[0], res.end_xy[1])
        summary["end_lat_deg"], summary["end_lon_deg"] = float(lat), float(lon)
    if args.path:
        try:
            path = PlannedPath.read(args.path)
        except PathFileError as e:
            raise UserError(str(e)) from None
        _check_units(args.path, path.meta, field)
        summary["goal_x"], summary["goal_y"] = (float(v) for v in path.xy_m[-1])
        summary["position_error"] = float(np.hypot(*(res.end_xy - path.xy_m[-1])))
        summary["time_delay_s"] = res.duration_s - path.travel_time_s
    else:
        summary["planned_duration_s"] = planned_t
    return summary


def _print_sim(args: argparse.Namespace, summary: dict, res, field, v_sim: float, origin) -> None:
    su = " m/s" if _labels(field)[1] else ""
    print(f"Simple Simulator: {summary['kind'].replace('_', ' ')} {args.list}, {summary['legs']} legs, "
          f"v_sim {v_sim}{su}")
    print(f"end point: x {summary['end_x']:.6g}, y {summary['end_y']:.6g}"
          + (f"  (lat {summary['end_lat_deg']:.6f}, lon {summary['end_lon_deg']:.6f})" if origin else ""))
    lu, tu = _labels(field)
    print(f"duration: {res.duration_s:.6g}{tu}" + (f" ({res.duration_s / 3600:.3f} h)" if tu else ""))
    if "position_error" in summary:
        print(f"position error to the goal of {args.path}: {summary['position_error']:.6g}{lu}")
        print(f"time delay: {summary['time_delay_s']:+.6g}{tu}")
    print(f"steps {res.nsteps} (rejected {res.nrejected}), current calls {res.current_calls}")
    if args.track:
        print(f"wrote track: {args.track}")


def _sniff(path: str) -> str:
    try:
        return sniff_list_kind(path)
    except GuidanceError as e:
        raise UserError(str(e)) from None


# ---------------------------------------------------------------------------

def register(sub) -> None:
    from simstack.limits import N_SEGMENTS as SEGMENTS_LIMIT, WPT_DIST_M, XTOL_RAD as XTOL_LIMIT, arg

    p = sub.add_parser(
        "dr-list",
        help="turn a planned path into a DR waypoint list / timed heading list (CALC, SIM or OPT headings)",
        description=(
            "Turn a planned path (waypoints with times, 'simstack path v1' CSV, e.g. from 'simstack plan') into "
            "the commands a Slocum glider flies without GPS (paper Table I): a dead-reckoning waypoint list "
            "built with the DR speed, so the glider's own dead reckoning (current correction off) reaches each "
            "DR waypoint when the plan wants the next leg, and/or a timed heading list. Each leg's single "
            "heading is CALC (mean current, eqs 6-11), SIM (mean of the track-holding headings along the leg) "
            "or OPT (the heading whose simulated end point is closest to the waypoint; the default and best). "
            "Prints per-leg headings, error-function calls, and the position error and time delay at the goal "
            "as the Simple Simulator predicts them."
        ),
        epilog=(
            "examples:\n"
            "  simstack dr-list plan.csv --method OPT -o dr.csv --ma goto_l20.ma --origin 36.0,-70.0\n"
            "  simstack dr-list plan.csv --method SIM --heading-list headings.csv\n"
            "  simstack dr-list path.csv --field meandering_jet --method CALC --json\n"
            "heading list format: '# start_time_s', '# end_t_s', '# start_x_m/_y_m' lines, then\n"
            "  t_s,heading_deg,climb_to_m,dive_to_m  (t_s since mission start; compass heading, 0 = north, clockwise)"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("path", help="planned path CSV (x_m,y_m,t_s[,climb_to_m,dive_to_m])")
    p.add_argument("--method", type=str.upper, choices=METHODS, default="OPT",
                   help="heading detection: CALC, SIM or OPT (default OPT)")
    p.add_argument("--bracket", type=str.lower, choices=BRACKETS, default="brent",
                   help="OPT's 1-D search: golden, fibonacci or brent (default brent, fewest simulations)")
    p.add_argument("--xtol-rad", type=arg(XTOL_LIMIT), default=XTOL_RAD,
                   help=f"OPT heading tolerance in radians (default {XTOL_RAD})")
    p.add_argument("--sim-mean", choices=SIM_MEANS, default="length",
                   help="how SIM averages its heading sequence: length (weighted by sub-segment length: the mean "
                        "heading along the element, default) or samples (plain mean over the sequence; biased "
                        "towards the short steps in the wind layer)")
    p.add_argument("--n-segments", type=arg(SEGMENTS_LIMIT, integer=True), default=N_SEGMENTS,
                   help=f"dives per leg in the travel-time / SIM heading simulation (default {N_SEGMENTS})")
    p.add_argument("-o", "--output", metavar="FILE",
                   help="DR waypoint list CSV to write ('-' = stdout; default <path>_dr_<method>.csv "
                        "unless only --ma / --heading-list are asked for)")
    p.add_argument("--heading-list", metavar="FILE", help="also write the timed heading list CSV")
    p.add_argument("--ma", metavar="FILE", help="also write the DR list as a Slocum goto_list .ma file (needs --origin)")
    p.add_argument("--wpt-dist", type=arg(WPT_DIST_M), metavar="M",
                   help="list_when_wpt_dist of the .ma (default 1%% of the shortest DR leg, 10-500 m)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--vehicle", metavar="NAME", help="build the list with the tactics measured on this Glider "
                   "Simulator vehicle (comet or paper: its DR and true speed, turn depths; simstack tactical)")
    _add_field_options(p)
    p.set_defaults(func=_dr_list)

    s = sub.add_parser(
        "simple-sim",
        help="fly a DR waypoint list or timed heading list in the Simple Simulator; where does the glider end up?",
        description=(
            "Fly a DR waypoint list or a timed heading list (from 'simstack dr-list') through the current field "
            "with the paper's Simple Simulator (Table III): constant heading per leg, a saw-tooth of 10 dives per "
            "leg, the true current at every step. A DR list's legs last |leg| / v_dr (the glider switches when "
            "its dead reckoning reaches the DR waypoint) and are flown at v_sim. Prints the end point and, with "
            "--path, the position error and time delay against the plan; --track writes the whole track."
        ),
        epilog=(
            "examples:\n"
            "  simstack simple-sim dr.csv --path plan.csv --track track.csv\n"
            "  simstack simple-sim headings.csv --json"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    s.add_argument("list", help="DR list or heading list CSV (the kind is read from the file's first line)")
    s.add_argument("--path", metavar="FILE", help="the planned path, to report position error and time delay")
    s.add_argument("--track", metavar="FILE", help="write the track CSV t_s,x_m,y_m,z_m ('-' = stdout)")
    s.add_argument("--json", action="store_true", help="print the end-point summary as JSON")
    _add_field_options(s, list_input=True)
    s.set_defaults(func=_simple_sim)
