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
from simstack.geo import LocalFrame
from simstack.guidance.common import GuidanceError, math_to_compass_deg
from simstack.guidance.headings import METHODS, N_SEGMENTS, SIM_MEANS, XTOL_RAD
from simstack.guidance.bracketing import METHODS as BRACKETS
from simstack.guidance.lists import (
    DRListFailed,
    create_dr_list,
    goto_list_ma,
    read_dr_list,
    read_heading_list,
    sniff_list_kind,
)
from simstack.guidance.simple_sim import DEFAULT_STEP_CONTROL, StepControl, fly_dr_list, fly_heading_list
from simstack.path import PathFileError, PlannedPath
from simstack.tactics import PAPER_DIMENSIONLESS, PAPER_TABLE11, Tactics

from simstack.ocean.factory import FIELD_HELP, is_file_spec  # noqa: E402  (one field factory)


#: Tactics that go with the paper's fields when no option says otherwise.
_PAPER_BASE = {"paper_3d_jet": PAPER_TABLE11, "dimensional_jet": PAPER_TABLE11, "meandering_jet": PAPER_DIMENSIONLESS}

# ---------------------------------------------------------------------------
# Shared option handling
# ---------------------------------------------------------------------------

def make_field(spec: str, frame: LocalFrame | None = None):
    """A current field from its command-line name or file(s), imported when first asked for (xarray)."""
    from simstack.ocean.factory import make_field as from_spec

    return from_spec(spec, frame=frame)


def parse_origin(text: str | None) -> LocalFrame | None:
    if text is None:
        return None
    from simstack.geo import parse_latlon

    return LocalFrame(*parse_latlon(text, "--origin", example="36.0,-70.0"))


def _scenario(args):
    """(field, tactics, origin) from --scenario FILE, if given (simstack.planner.scenario)."""
    if not getattr(args, "scenario", None):
        return None
    try:
        from simstack.planner import scenario as sc  # noqa: WPS433 (optional, planner-owned)
    except ImportError:
        raise UserError("--scenario needs simstack.planner.scenario, which this installation lacks; "
                        "give --field and the tactics options instead") from None
    loader = getattr(sc, "load_scenario", None)
    if loader is None:
        raise UserError("simstack.planner.scenario has no load_scenario(); give --field and tactics options")
    try:
        s = loader(args.scenario)
    except (OSError, ValueError) as e:
        raise UserError(str(e)) from None
    make = getattr(s, "make_field", None)
    field = make() if callable(make) else getattr(s, "field", None)
    tactics = getattr(s, "tactics", None)
    origin = getattr(s, "origin", None)
    if field is None or tactics is None:
        raise UserError(f"{args.scenario}: the scenario does not define a current field and tactics")
    return field, tactics, origin


def _scenario_field_name(args) -> str:
    """The scenario's field as a --field name when it is one of ours with the paper's parameters."""
    from simstack.planner import scenario as sc

    cur = getattr(sc.load_scenario(args.scenario), "current", {}) or {}
    model = cur.get("model")
    if set(cur) == {"model"} and model in _PAPER_BASE:
        return model
    return f"scenario {Path(args.scenario).name}"


def _tactics(args, base: Tactics | None) -> Tactics:
    vals = {}
    for name, attr in (("v_sim", "v_sim_mps"), ("v_dr", "v_dr_mps"), ("climb_to", "climb_to_m"), ("dive_to", "dive_to_m")):
        v = getattr(args, name, None)
        if v is None and base is not None:
            v = getattr(base, attr)
        vals[attr] = v
    if vals["v_sim_mps"] is None:
        raise UserError("give the simulation speed --v-sim (m/s), or a --field with paper defaults, or --scenario")
    if vals["v_dr_mps"] is None:
        vals["v_dr_mps"] = vals["v_sim_mps"]
    vals["climb_to_m"] = 0.0 if vals["climb_to_m"] is None else vals["climb_to_m"]
    vals["dive_to_m"] = vals["climb_to_m"] if vals["dive_to_m"] is None else vals["dive_to_m"]
    try:
        return Tactics(**vals)
    except ValueError as e:
        raise UserError(f"tactics: {e}") from None


def field_tactics_origin(args, path_meta: dict | None = None):
    """Resolve field, tactics and origin.

    Precedence: explicit options > --scenario > the speeds a planned path
    file records (``# v_sim_mps`` / ``# v_dr_mps``) > the paper's tactics for
    the paper's fields.
    """
    sc = _scenario(args)
    o = parse_origin(args.origin)
    if sc is not None:
        field, base, origin = sc
        if args.field is not None:
            field = make_field(args.field, o or origin)
    else:
        name = args.field or "paper_3d_jet"
        meta = path_meta or {}
        origin = None
        if "origin_lat_deg" in meta and "origin_lon_deg" in meta:  # a path planned on a current file
            try:
                origin = LocalFrame(float(meta["origin_lat_deg"]), float(meta["origin_lon_deg"]))
            except ValueError as e:
                raise UserError(f"{getattr(args, 'path', 'path')}: '# origin_lat_deg/_lon_deg': {e}") from None
        if is_file_spec(name) and (o or origin) is None:
            raise UserError(f"--field {name}: a current file needs the lat/lon of the local x/y origin: "
                            "add --origin LAT,LON (or a --scenario with one)")
        field = make_field(name, o or origin)
        base = _PAPER_BASE.get(name)
        if "v_sim_mps" in meta and "v_dr_mps" in meta:
            try:
                vs, vd = float(meta["v_sim_mps"]), float(meta["v_dr_mps"])
                base = Tactics(vs, vd, base.climb_to_m if base else 0.0, base.dive_to_m if base else 0.0)
            except ValueError as e:
                raise UserError(f"{args.path}: the path's '# v_sim_mps' / '# v_dr_mps' lines: {e}") from None
    tactics = _tactics(args, base)
    return field, tactics, (o if o is not None else origin)


def step_control(args) -> StepControl:
    d = DEFAULT_STEP_CONTROL
    try:
        return StepControl(h0=args.h0 if args.h0 is not None else d.h0,
                           h_min=args.h_min if args.h_min is not None else d.h_min,
                           h_max=args.h_max if args.h_max is not None else d.h_max,
                           eps=args.eps if args.eps is not None else d.eps,
                           tau=args.tau if args.tau is not None else d.tau)
    except GuidanceError as e:
        raise UserError(str(e)) from None


def _add_field_options(p: argparse.ArgumentParser, list_input: bool = False) -> None:
    from simstack.limits import DEPTH_M, STEP_EPS, STEP_FRACTION, STEP_TAU, VEHICLE_SPEED_MPS, arg

    g = p.add_argument_group("ocean and vehicle (defaults: the paper's Table XI for paper_3d_jet)")
    g.add_argument("--scenario", metavar="FILE", help="scenario TOML (field, tactics, origin); options below override it")
    g.add_argument("--field", metavar="NAME", help=FIELD_HELP + " (default paper_3d_jet)")
    g.add_argument("--v-sim", type=arg(VEHICLE_SPEED_MPS), metavar="M/S",
                   help="speed the glider really makes through water (Table XI: 0.382)")
    g.add_argument("--v-dr", type=arg(VEHICLE_SPEED_MPS), metavar="M/S",
                   help="speed the glider's dead reckoning believes (Table XI: 0.342)"
                   + ("; default: the list's own" if list_input else ""))
    g.add_argument("--climb-to", type=arg(DEPTH_M), metavar="M", help="depth the glider turns up at (Table XI: 2.52)")
    g.add_argument("--dive-to", type=arg(DEPTH_M), metavar="M", help="depth the glider turns down at (Table XI: 102.48)")
    g.add_argument("--origin", metavar="LAT,LON",
                   help="lat/lon (decimal degrees) of the local x/y origin, for the .ma file and lat/lon output")
    a = p.add_argument_group("Simple Simulator accuracy (Table III / eq 5)")
    d = DEFAULT_STEP_CONTROL
    a.add_argument("--eps", type=arg(STEP_EPS), help=f"velocity error tolerance, m/s (default {d.eps})")
    a.add_argument("--h0", type=arg(STEP_FRACTION), help=f"first step, fraction of a dive interval (default {d.h0})")
    a.add_argument("--h-min", type=arg(STEP_FRACTION), help=f"smallest step (default {d.h_min})")
    a.add_argument("--h-max", type=arg(STEP_FRACTION), help=f"largest step (default {d.h_max})")
    a.add_argument("--tau", type=arg(STEP_TAU), help=f"safety factor in (0, 1] (default {d.tau})")


def _labels(field) -> tuple[str, str]:
    """(length unit, time unit) to print after numbers: blank for the dimensionless jet."""
    from simstack.ocean import MeanderingJet

    return ("", "") if isinstance(field, MeanderingJet) else (" m", " s")


def _check_units(where: str, meta: dict, field) -> None:
    """Refuse a dimensionless path in a dimensional field (or the reverse): the numbers would be nonsense."""
    from simstack.ocean import MeanderingJet, UniformCurrent

    units = str(meta.get("units", "")).strip().lower()
    if not units or isinstance(field, UniformCurrent):
        return
    path_dimless = units.startswith("dimensionless")
    field_dimless = isinstance(field, MeanderingJet)
    if path_dimless != field_dimless:
        raise UserError(f"{where}: the path is in {'dimensionless units' if path_dimless else 'metres and seconds'} "
                        f"but the field {field!r} is {'dimensionless' if field_dimless else 'in m and s'}; "
                        "choose the matching --field or --scenario")


def _out(path: str | None, text: str) -> None:
    if path is None:
        return
    if path == "-":
        sys.stdout.write(text)
        return
    try:
        Path(path).write_text(text, encoding="utf-8")
    except OSError as e:
        raise UserError(f"{path}: cannot write: {e.strerror}") from None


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
    if args.json and args.track == "-":
        raise UserError("--json prints to stdout: write the track to a file, not '-'")
    kind = _sniff(args.list)
    try:
        lst = read_dr_list(args.list) if kind == "dr" else read_heading_list(args.list)
    except GuidanceError as e:
        raise UserError(str(e)) from None
    sc = _scenario(args)
    o = parse_origin(args.origin)
    if sc is not None:
        field, base, origin = sc
        origin = o or origin or lst.origin
        if args.field is not None:
            field = make_field(args.field, origin)
    else:
        # the field the list was made for, if it names one of ours; else the paper's
        name = args.field or lst.meta.get("field", "paper_3d_jet")
        if args.field is None and not (name in _PAPER_BASE or name.startswith("uniform:")):
            made = f"the scenario {lst.meta['scenario']}" if "scenario" in lst.meta else f"the field {name!r}"
            raise UserError(f"{args.list}: made for {made}; pass the same --scenario FILE (or a --field)")
        origin = o or lst.origin
        if is_file_spec(name) and origin is None:
            raise UserError(f"--field {name}: a current file needs the list's origin or --origin LAT,LON")
        try:
            field = make_field(name, origin)
        except UserError as e:  # (fuzz) the list's own '# field:' line is at fault, not a --field option
            if args.field is not None:
                raise
            from simstack.guidance.lists import meta_line
            raise UserError(f"{args.list}:{meta_line(args.list, 'field')}: '# field: {name}': "
                            f"{str(e).split(': ', 1)[-1]}") from None
        base = _PAPER_BASE.get(name)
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
    ctl = step_control(args)
    try:
        if kind == "dr":
            v_dr = args.v_dr if args.v_dr is not None else lst.v_dr_mps
            zc = lst.climb_to_m if args.climb_to is None else args.climb_to
            zd = lst.dive_to_m if args.dive_to is None else args.dive_to
            res = fly_dr_list(field, lst.xy_dr, lst.start_time_s, v_dr, v_sim, zc, zd, ctl)
            planned_t = float(lst.t_s[-1])
        else:
            zc = args.climb_to if args.climb_to is not None else (lst.climb_to_m if lst.climb_to_m is not None
                                                                  else (base.climb_to_m if base else 0.0))
            zd = args.dive_to if args.dive_to is not None else (lst.dive_to_m if lst.dive_to_m is not None
                                                                else (base.dive_to_m if base else 0.0))
            res = fly_heading_list(field, lst.start_xy, lst.start_time_s, lst.t_s, lst.headings_rad, lst.end_t_s,
                                   v_sim, zc, zd, ctl)
            planned_t = float(lst.end_t_s)
    except GuidanceError as e:
        raise UserError(f"{args.list}: {e}") from None
    res.meta.update({"list": Path(args.list).name, "field": args.field or lst.meta.get("field", repr(field)),
                     "v_sim_mps": v_sim})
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
    if args.track:
        _out(args.track, res.track_csv())
        summary["track"] = args.track
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    if args.track == "-":
        return 0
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
    return 0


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
