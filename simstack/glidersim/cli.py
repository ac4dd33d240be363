"""Subcommands ``run`` (fly a mission in the Glider Simulator) and ``tactical`` (section VI.C).

``simstack run MISSION`` takes a Slocum ``.mi`` (with its ``mafiles/``), a
guidance DR waypoint list or timed heading list (``.csv`` from
``simstack dr-list``), or a ``goto_list`` ``.ma`` file. Lists are wrapped into
a mission with the paper's settings (current correction off, no surfacing
until the end; :mod:`simstack.control.mission_writer`).

Observers: ``simstack.telemetry.cli_hooks`` and ``simstack.dinkum.cli_hooks``,
if installed, each add their options (``add_arguments(parser)``) and build
observers from them (``make_observers(args) -> list``); a hook module that
does not exist is skipped silently (the package may be installed without
it), any other import error is reported.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
from pathlib import Path
from typing import Any

from simstack.errors import UserError

#: Modules that may contribute observer options to ``simstack run``.
OBSERVER_HOOKS = ("simstack.telemetry.cli_hooks", "simstack.dinkum.cli_hooks", "simstack.telemetry.foxglove")

FIELDS_HELP = ("uniform:U,V (m/s east, north), paper_3d_jet, dimensional_jet, current file(s) FILE.nc[,FILE...] / "
               "a glob / a folder (their bottom is the seafloor), or none (default)")


def _hooks() -> list[Any]:
    out = []
    for name in OBSERVER_HOOKS:
        try:
            out.append(importlib.import_module(name))
        except ModuleNotFoundError as e:
            if e.name != name:  # the hook exists but something it imports does not
                raise
    return out


# ---------------------------------------------------------------------------- options

def _field(spec: str):
    s = spec.strip()
    if s == "none":
        from simstack.ocean import UniformCurrent
        return UniformCurrent(0.0, 0.0)
    if s == "meandering_jet":
        raise UserError("--field meandering_jet is dimensionless (section VI.A); the Glider Simulator needs "
                        "a field in m/s: paper_3d_jet, dimensional_jet or uniform:U,V")
    from simstack.ocean.factory import make_field
    return make_field(s)


def _origin(text: str | None) -> tuple[float, float] | None:
    from simstack.geo import parse_latlon

    return None if text is None else parse_latlon(text, "--origin", example="54.3161,7.4098")


def _sets(items: list[str] | None) -> list[tuple[str, float, str]]:
    """``--set NAME=VALUE`` -> (name, value, where) settings of u_/c_/f_ sensors (checked by the flight software)."""
    out = []
    for it in items or []:
        name, sep, val = it.partition("=")
        try:
            v = float(val)
        except ValueError:
            v = float("nan")
        if not sep or not name.strip() or not math.isfinite(v):
            raise UserError(f"--set expects SENSOR=NUMBER (e.g. u_angle_of_attack=0.09), got {it!r}")
        out.append((name.strip(), v, f"--set {it}"))
    return out


def _vehicle(name: str):
    from simstack.glidersim.dr_check import vehicle_preset
    try:
        return vehicle_preset(name)
    except ValueError:
        raise UserError(f"--vehicle must be one of comet, paper; got {name!r}") from None


# ---------------------------------------------------------------------------- missions

def _mission_from_path(path: Path, args: argparse.Namespace) -> tuple[Any, dict[str, Any]]:
    """(Mission, hints) for a .mi, a DR list / heading list CSV, or a goto_list .ma.

    hints: origin (lat, lon), start_xy (in the origin's frame), field_t0_s,
    vehicle (default preset name).
    """
    from simstack.control.mission_file import MissionFileError, load_mission, parse_mission_text
    from simstack.control import mission_writer as mw
    from simstack.geo import LocalFrame, PAPER_ORIGIN

    if not path.exists():
        raise UserError(f"{path}: no such file")
    suffix = path.suffix.lower()
    hints: dict[str, Any] = {"origin": None, "start_xy": (0.0, 0.0), "field_t0_s": None, "vehicle": "comet"}
    depths = dict(climb_to_m=args.climb_to, dive_to_m=args.dive_to)
    try:
        if suffix == ".mi":
            from simstack.control.vocabulary import sensor_vocabulary
            from simstack.control.autoexec import autoexec_as_mission, looks_like_autoexec, read_autoexec
            from simstack.textio import TextFileError, read_text
            try:
                is_autoexec = looks_like_autoexec(read_text(path))
            except TextFileError:  # not UTF-8: the mission reader says where
                is_autoexec = False
            if is_autoexec:  # a glider's configuration named as a mission: applied, as at boot
                m = autoexec_as_mission(read_autoexec(path))
                print(f"simstack run: {m.notes[0]}", file=sys.stderr, flush=True)
                return m, hints
            m = load_mission(path, known_sensors=sensor_vocabulary())  # names and units checked at file:line
            return m, hints  # its start: s_ini_lat / s_ini_lon, else its first waypoint (limits.run_origin)
        if suffix == ".csv":
            from simstack.guidance.common import GuidanceError
            from simstack.guidance.lists import read_dr_list, read_heading_list, sniff_list_kind
            try:
                kind = sniff_list_kind(path)
                hints["vehicle"] = "paper"
                if kind == "dr":
                    dr = read_dr_list(path)
                    frame = _frame_arg(args) or dr.origin or PAPER_ORIGIN
                    mi, ma = mw.dr_list_mission(dr.xy_dr[1:], frame, name=_safe_name(path.stem),
                                                list_when_wpt_dist_m=args.wpt_dist or _wpt_dist(dr.xy_dr),
                                                **depths)
                    hints.update(origin=(frame.lat0_deg, frame.lon0_deg), start_xy=tuple(dr.xy_dr[0]),
                                 field_t0_s=dr.start_time_s, frame=frame, planned_s=float(dr.t_s[-1]),
                                 list_v_dr_mps=float(dr.v_dr_mps))
                else:
                    hl = read_heading_list(path)
                    frame = _frame_arg(args) or hl.origin or PAPER_ORIGIN
                    from simstack.guidance.common import math_to_compass_deg
                    import numpy as np
                    hd = np.atleast_1d(math_to_compass_deg(hl.headings_rad))
                    mi, ma = mw.heading_list_mission(hl.t_s, hd, hl.end_t_s, name=_safe_name(path.stem), **depths)
                    hints.update(origin=(frame.lat0_deg, frame.lon0_deg), start_xy=tuple(hl.start_xy),
                                 field_t0_s=hl.start_time_s, frame=frame, planned_s=float(hl.end_t_s))
            except GuidanceError as e:
                raise UserError(str(e)) from None
            return parse_mission_text(mi, ma, name=_safe_name(path.stem)), hints
        if suffix == ".ma":
            hints["vehicle"] = "paper"
            text = path.read_text(encoding="utf-8", errors="replace")
            mi, ma = mw.dr_list_mission([[0.0, 0.0]], LocalFrame(0.0, 0.0), name=_safe_name(path.stem),
                                        **depths)
            (ma_name,) = ma
            try:
                return parse_mission_text(mi, {ma_name: text}, name=_safe_name(path.stem)), hints
            except MissionFileError as e:
                raise UserError(f"{path}: {e}") from None
    except MissionFileError as e:
        raise UserError(str(e)) from None
    except ValueError as e:
        raise UserError(f"{path}: {e}") from None
    raise UserError(f"{path}: expected a mission .mi, a DR waypoint / heading list .csv, or a goto_list .ma")


def _frame_arg(args: argparse.Namespace):
    from simstack.geo import LocalFrame
    o = _origin(args.origin)
    return LocalFrame(*o) if o else None


def _safe_name(stem: str) -> str:
    import re
    s = re.sub(r"[^A-Za-z0-9_\-]", "_", stem)[:64]
    return s or "mission"


def _wpt_dist(xy) -> float:
    from simstack.guidance.goto_ma import default_wpt_dist_m
    return float(default_wpt_dist_m(xy))


# ---------------------------------------------------------------------------- run

def _fmt_pos(p: dict[str, float]) -> str:
    from simstack.geo import deg_to_ddmm
    return (f"{p['lat']:.5f}, {p['lon']:.5f} ({deg_to_ddmm(p['lat']):.3f} {deg_to_ddmm(p['lon']):.3f}), "
            f"LMC x {p['x_m']:.1f} m, y {p['y_m']:.1f} m")


def _run(args: argparse.Namespace) -> int:
    """``simstack run``: check the options, load the mission, build the world, fly, report.

    Each step is its own function so an error is raised where its input is read; the order of the
    steps is the order in which errors are reported (an option error before a mission error).
    """
    speed = _check_run_options(args)
    mission, hints = _load_run_mission(args)
    vehicle, env, start = _build_environment(args, mission, hints)
    res, pilot_log, observers, battery = _fly_run(args, mission, hints, vehicle, env, start, speed)
    return _report_run(args, mission, env, res, pilot_log, observers, battery)


def _check_run_options(args: argparse.Namespace) -> float | None:
    """The options that need no mission, checked against :mod:`simstack.limits` (as the service checks a
    submission's; the options' argparse types check the same limits); returns the speed (None: 'max')."""
    speed = args.speed
    from simstack import limits
    limits.check_run({"speed": speed, "cycle_s": args.cycle, "cycle_overrun_ms": args.cycle_overrun_ms,
                      "command_latency_s": args.command_latency, "max_hours": args.max_hours,
                      "water_depth_m": args.water_depth, "field_t0_days": args.field_t0})
    return speed


def _load_run_mission(args: argparse.Namespace) -> tuple[Any, dict[str, Any]]:
    """The mission (a .mi, a DR list or a .ma, wrapped) and its hints, with ``--autoexec`` applied."""
    mission, hints = _mission_from_path(Path(args.mission), args)
    if args.autoexec is not None:
        from simstack.control.autoexec import apply_autoexec, read_autoexec
        from simstack.control.mission_file import MissionFileError
        if not Path(args.autoexec).is_file():
            raise UserError(f"--autoexec {args.autoexec}: no such file")
        try:
            mission = apply_autoexec(mission, read_autoexec(args.autoexec))
        except MissionFileError as e:
            raise UserError(str(e)) from None
    return mission, hints


def _run_vehicle(args: argparse.Namespace, hints: dict[str, Any]) -> Any:
    """The vehicle preset (``--vehicle`` or the mission's), warning when a DR list was built for another."""
    vehicle = _vehicle(args.vehicle or hints["vehicle"])
    if "list_v_dr_mps" in hints:  # a DR list built for another DR speed misses the goal silently
        from simstack.glidersim.dr_check import dr_speed_warning
        warn = dr_speed_warning(hints["list_v_dr_mps"], args.vehicle or hints["vehicle"], source=str(args.mission))
        if warn:
            print(f"simstack run: {warn}", file=sys.stderr, flush=True)
    if args.flight_model is not None:
        if args.flight_model not in ("steady", "dynamic"):
            raise UserError(f"--flight-model must be steady or dynamic, got {args.flight_model!r}")
        vehicle = vehicle.with_(flight_model=args.flight_model)
    return vehicle


def _build_environment(args: argparse.Namespace, mission: Any, hints: dict[str, Any]) -> tuple[Any, Any, Any]:
    """(vehicle, environment, start state): current field, water depth, origin and frame from the options,
    else from the mission's shoebox ``s_`` settings, else the defaults."""
    from drivers.environment import Environment
    from drivers.state import StartState
    from simstack import limits
    from simstack.control.sim_settings import simulator_settings
    from simstack.geo import LocalFrame
    sim = simulator_settings(mission)  # the shoebox simulator's s_ settings; options override them
    if args.field is None and sim.current_east_north() is not None:
        from simstack.ocean import UniformCurrent
        field = UniformCurrent(*sim.current_east_north())
    else:
        field = _field(args.field or "none")
    water_depth = args.water_depth if args.water_depth is not None else (sim.water_depth() or 1000.0)
    vehicle = _run_vehicle(args, hints)
    listed = (*hints["origin"], f"{args.mission}: the list's origin") if hints["origin"] else None
    bare_ma = Path(args.mission).suffix.lower() == ".ma"  # its first waypoint is the first leg's end
    start = limits.run_origin(_origin(args.origin), "--origin", sim, mission, listed, first_waypoint=not bare_ma)
    if start is None:
        if bare_ma:
            raise UserError(f"{args.mission}: a .ma file has no start position; give --origin LAT,LON")
        from simstack.geo import PAPER_ORIGIN
        start = (PAPER_ORIGIN.lat0_deg, PAPER_ORIGIN.lon0_deg, "the default start", "the default start")
    from simstack.control.sensor_ranges import check_settings
    check_settings(_sets(args.set), mission)  # --set and sensor: lines, named as given / at file:line
    limits.check_run({}, start)  # the start, named at the option or file:line it came from
    origin = start[:2]
    frame = hints.get("frame") or LocalFrame(*origin)
    sx, sy = hints["start_xy"] if "frame" in hints else (0.0, 0.0)
    t0 = args.field_t0 * 86400.0 if args.field_t0 is not None else (hints["field_t0_s"] or 0.0)
    try:
        env = Environment(field, frame, field_t0_s=t0, water_depth_m=water_depth)
        start = StartState(x_m=float(sx), y_m=float(sy))
    except (TypeError, ValueError) as e:
        raise UserError(str(e)) from None
    return vehicle, env, start


def _fly_run(args: argparse.Namespace, mission: Any, hints: dict[str, Any], vehicle: Any, env: Any, start: Any,
             speed: float | None) -> tuple[Any, Any, list[Any], Any]:
    """Fly with the command line's settings and observers; returns (result, pilot log, observers, the
    driver's battery: the summary's energy is the pack the driver charged, not a second integration)."""
    from simstack.control.flight import MissionConfigError
    from simstack.glidersim import summary as pilot
    from simstack.glidersim.runner import RunnerError, fly, make_driver
    settings = []
    if args.cycle is not None:
        settings.append(("u_cycle_time", args.cycle, "--cycle"))
    if args.current_correction is not None:
        settings.append(("u_use_current_correction", float(args.current_correction), "--current-correction"))
    settings.extend(_sets(args.set))
    observers = []
    for h in _hooks():
        observers.extend(h.make_observers(args))
    pilot_log = pilot.PilotLog()
    observers.append(pilot_log)
    overrun = args.cycle_overrun_ms / 1000.0 if args.cycle_overrun_ms is not None else None
    try:
        planned = hints.get("planned_s")
        max_s = (args.max_hours * 3600.0 if args.max_hours is not None
                 else (2.0 * planned + 6 * 3600.0 if planned else 24 * 3600.0))
        drv = make_driver(vehicle, env, start)
        res = fly(mission, driver=drv, observers=observers, speed=speed,
                  max_mission_s=max_s, settings=settings,
                  record=False, cycle_overrun_s=overrun, command_latency_s=args.command_latency,
                  engine=args.engine)
    except (MissionConfigError, RunnerError) as e:
        raise UserError(str(e)) from None
    return res, pilot_log, observers, getattr(drv, "battery", None)


def _report_run(args: argparse.Namespace, mission: Any, env: Any, res: Any, pilot_log: Any,
                observers: list[Any], battery: Any) -> int:
    """Print the run's summary (text or ``--json``); exit status 1 if a log was lost mid-run, or the run
    failed (:func:`summary.run_failure`: off the field, beached, the time limit; said on stderr too)."""
    from simstack.glidersim import summary as pilot
    from simstack.logtargets import log_failures
    s = res.summary()
    # a .mi's last waypoint is its goal; a DR list's last waypoint is only where the glider will *believe* it is
    goal = pilot.goal_latlon(mission) if Path(args.mission).suffix.lower() == ".mi" else None
    ps = pilot.pilot_summary(pilot_log, env, goal=goal, files=pilot.observer_files(observers), battery=battery)
    s["log_failures"] = log_failures(observers, s)  # a log lost mid-run fails the run (exit 1)
    s["engine"], s["engine_why"] = res.meta.get("engine"), res.meta.get("engine_why")
    s["failed"] = pilot.run_failure(s, res.events, time_limit_chosen=args.max_hours is not None)
    rc = 1 if s["log_failures"] or s["failed"] else 0
    if s["failed"]:
        print(f"simstack run: failed: {s['failed']}", file=sys.stderr, flush=True)
    if args.json:
        print(json.dumps({**s, **ps.as_dict()}, default=_json_default))
        return rc
    print(f"mission {s['mission']}: {s['mission_hours']:.2f} mission hours in {s['wall_s']:.2f} s wall "
          f"({s['cycles']} cycles, {s['mission_hours'] * 60.0 / max(s['wall_s'], 1e-9):.0f} mission-h/min, "
          f"{s['engine']} engine)")
    print(f"  ended: {s['end_reason']}" + (f"  ABORT {s['abort']}" if s["abort"] else ""))
    print(f"  distance: true {s['distance_true_m'] / 1000:.2f} km, dead-reckoned {s['distance_dr_m'] / 1000:.2f} km")
    where = "at the last surfacing, before its fix" if s["end_at_surfacing"] else "at the last cycle"
    print(f"  end ({where}):")
    print(f"    true: {_fmt_pos(s['end_true'])}")
    print(f"    DR:   {_fmt_pos(s['end_dr'])}")
    print(f"  DR error: {s['dr_error_m']:.1f} m;  surfacings: {s['surfacings']};  inflections: {s['inflections']}")
    print(f"  current estimate m_water_vx/vy: {s['m_water_vx']:.3f}, {s['m_water_vy']:.3f} m/s")
    if s.get("not_modelled"):
        print(f"  sensors set, kept, not modelled: {', '.join(s['not_modelled'])}")
    print("\n".join(pilot.format_summary(ps)))
    for f in s["log_failures"]:
        print(f"  LOG LOST: {f}")
    return rc


def _json_default(o: Any) -> Any:
    try:
        return float(o)
    except (TypeError, ValueError):
        return str(o)


def _tactical(args: argparse.Namespace) -> int:
    from simstack.glidersim.tactical import tactical_data

    if not 0 <= args.climb_to < args.dive_to:
        raise UserError(f"need 0 <= --climb-to < --dive-to, got {args.climb_to}, {args.dive_to}")
    try:
        tr = tactical_data(_vehicle(args.vehicle), climb_to_m=args.climb_to, dive_to_m=args.dive_to,
                           pitch_deg=args.pitch_deg, hours=args.hours, cycle_s=args.cycle, settings=_sets(args.set))
    except ValueError as e:  # MissionConfigError included (an unknown --set sensor)
        raise UserError(str(e)) from None
    d = tr.as_dict()
    if args.json:
        print(json.dumps(d))
        return 0
    print(f"tactical data ({args.vehicle}, still water, commanded [{args.climb_to:g}, {args.dive_to:g}] m, "
          f"{tr.mission_hours:.1f} h):")
    paper = args.vehicle.startswith("paper") and (args.climb_to, args.dive_to) == (5.0, 100.0)
    print(f"  climb-to {tr.climb_to_m:.2f} m, dive-to {tr.dive_to_m:.2f} m"
          + ("   (paper: [2.52, 102.48] m)" if paper else ""))
    print(f"  DR speed {tr.v_dr_mps:.3f} m/s, true speed {tr.v_true_mps:.3f} m/s, ratio {d['dr_to_true_speed_ratio']:.3f}"
          + ("   (paper: 0.342, 0.382 m/s)" if paper else ""))
    print(f"  from {tr.n_peaks} dive-to peaks, {tr.n_troughs} climb-to troughs")
    return 0


def register(sub) -> None:
    from simstack.limits import (COMMAND_LATENCY_S, CYCLE_OVERRUN_MS, CYCLE_S, DEPTH_M, FIELD_T0_DAYS, MAX_HOURS,
                                 PITCH_DEG, SPEED, WATER_DEPTH_M, WPT_DIST_M, arg)

    p = sub.add_parser(
        "run", help="fly a mission (.mi, DR list / heading list .csv, goto_list .ma) in the Glider Simulator",
        description="Fly a mission in the Glider Simulator: the emulated Slocum flight software over a "
                    "simdrvr-style driver. Prints duration, distance, end position (true and dead-reckoned), "
                    "DR error and surfacings.",
        epilog="examples:\n"
               "  simstack run missions/comet/missions/nsb3.mi --origin 54.3161,7.4098 --water-depth 45 "
               "--max-hours 24\n"
               "  simstack run dr.csv --field paper_3d_jet --json\n"
               "  simstack run nsb3.mi --field uniform:0.1,0 --speed 100",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mission", help="mission .mi (mafiles/ beside missions/), DR / heading list .csv, or goto_list .ma")
    p.add_argument("--field", default=None, help=f"current field: {FIELDS_HELP.replace(' (default)', '')} "
                   "(default: the mission's s_water_speed / s_water_direction if set, else none)")
    p.add_argument("--field-t0", type=arg(FIELD_T0_DAYS), default=None, metavar="DAYS",
                   help="field time at mission start in days (default: the list's start_time_s, else 0)")
    p.add_argument("--origin", default=None, metavar="LAT,LON",
                   help="start position and LMC origin, decimal degrees or DD MM.mmm as for plan --start (default: a list's origin, else the "
                        "mission's s_ini_lat/s_ini_lon, else the first waypoint of the mission's first goto_list, else 36.0,-70.0)")
    p.add_argument("--water-depth", type=arg(WATER_DEPTH_M), default=None, metavar="M",
                   help="water depth (m; default the mission's s_water_depth_avg (+- s_water_depth_delta), else 1000)")
    p.add_argument("--max-hours", type=arg(MAX_HOURS), default=None, metavar="H",
                   help="stop after this much mission time (default: lists twice their planned time + 6 h; "
                        ".mi / .ma missions 24 h -- a mission like nsb3 never ends by itself)")
    p.add_argument("--speed", type=arg(SPEED, words={"max": None}), default="max",
                   help="'max' (default: as fast as possible) or a factor x real time")
    p.add_argument("--engine", default="auto", choices=("auto", "python", "compiled"),
                   help="the cycle loop: compiled (numba, the same numbers bit for bit, ~8x faster), python, or "
                        "auto (default: compiled for runs of 16 h and more)")
    p.add_argument("--cycle", type=arg(CYCLE_S), default=None, metavar="S", help="u_cycle_time (s; default the mission's, else 4)")
    p.add_argument("--cycle-overrun-ms", type=arg(CYCLE_OVERRUN_MS), default=None, metavar="MS",
                   help="how long each cycle runs past u_cycle_time (default: the vehicle preset's; "
                        "comet 466 ms as its logs show, paper glider 0)")
    p.add_argument("--command-latency", type=arg(COMMAND_LATENCY_S), default=None, metavar="S",
                   help="seconds from a cycle's sensor reading to its commands reaching the motors (default: the "
                        "vehicle preset's; comet 7.5 s, fitted on its logs, paper glider 0)")
    p.add_argument("--vehicle", default=None, help="comet or paper (default: comet for .mi, paper for lists)")
    p.add_argument("--flight-model", default=None, metavar="steady|dynamic",
                   help="the vehicle's flight model (default the preset's, steady: fast); dynamic: the glide has "
                   "inertia, closer to a real glider through inflections, ~2x the CPU")
    p.add_argument("--current-correction", type=int, choices=(0, 1), default=None,
                   help="override the mission's u_use_current_correction")
    p.add_argument("--climb-to", type=arg(DEPTH_M), default=5.0, metavar="M", help="lists: commanded climb-to depth (5 m)")
    p.add_argument("--dive-to", type=arg(DEPTH_M), default=100.0, metavar="M", help="lists: commanded dive-to depth (100 m)")
    p.add_argument("--wpt-dist", type=arg(WPT_DIST_M), default=None, metavar="M",
                   help="DR lists: list_when_wpt_dist (default 1%% of the shortest leg, 10-500 m)")
    p.add_argument("--set", action="append", metavar="SENSOR=VALUE",
                   help="set a u_/c_/f_ sensor after the mission's own sensor: lines (repeatable), "
                        "e.g. u_angle_of_attack=0.09")
    p.add_argument("--autoexec", default=None, metavar="FILE",
                   help="the glider's autoexec.mi: its u_/f_ sensor settings apply before the mission's own")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    for h in _hooks():
        h.add_arguments(p)
    p.set_defaults(func=_run)

    t = sub.add_parser(
        "tactical", help="tactical data: actual climb-to/dive-to depths, DR and true speed (paper VI.C)",
        description="Fly a straight test mission in still water with commanded dive/climb depths and report, "
                    "from the logged profile, the depths actually reached and the DR and true speeds "
                    "(distance between consecutive dive-to peaks over time).")
    t.add_argument("--vehicle", default="paper", help="paper (default) or comet")
    t.add_argument("--climb-to", type=arg(DEPTH_M), default=5.0, metavar="M", help="commanded climb-to depth (5 m)")
    t.add_argument("--dive-to", type=arg(DEPTH_M), default=100.0, metavar="M", help="commanded dive-to depth (100 m)")
    t.add_argument("--pitch-deg", type=arg(PITCH_DEG), default=26.0, help="servo pitch of dives and climbs (deg, 26)")
    t.add_argument("--hours", type=arg(MAX_HOURS), default=12.0, help="mission length (h, 12)")
    t.add_argument("--cycle", type=arg(CYCLE_S), default=None, metavar="S", help="u_cycle_time (s, default 4)")
    t.add_argument("--set", action="append", metavar="SENSOR=VALUE",
                   help="set a u_/c_/f_ sensor of the flight software (repeatable), e.g. u_angle_of_attack=0.09")
    t.add_argument("--json", action="store_true",
                   help="one JSON object: climb_to_m, dive_to_m, v_dr_mps, v_true_mps, ...")
    t.set_defaults(func=_tactical)
