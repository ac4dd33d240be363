"""``simstack paper``: the paper's Table XI scenario end to end, in one command.

What a pilot would do before a 2.5-day dive without GPS, and what the paper
did (sections II, V and VI.C):

1. plan the time-optimal path through the 3-D meandering jet with A*TVE
   (``missions/table11.toml``) and smooth it;
2. turn it into a dead-reckoning waypoint list (CALC / SIM / OPT heading
   detection, OPT with Brent by default) built with the DR speed;
3. fly that list in the Simple Simulator (Table III) -- the planner's own
   vehicle model, so it should land almost on the goal;
4. wrap the list into a real Slocum mission (``.mi`` + ``goto_list`` ``.ma``,
   current correction off, no surfacing until the end) and fly it in the
   Glider Simulator, publishing every cycle on Zenoh from an embedded peer
   (loopback only) and logging the run to MCAP;
5. print where each simulator really ended versus the goal.

Watch it live with ``simstack listen`` in another terminal; open the MCAP in
Foxglove (the map panel shows the true and the dead-reckoned track).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from simstack.errors import UserError

DEFAULT_SCENARIO = Path("missions") / "table11.toml"


def register(sub) -> None:
    from simstack.limits import SPEED, WATER_DEPTH_M, arg

    p = sub.add_parser(
        "paper",
        help="the paper's Table XI scenario end to end: plan, DR list, Simple and Glider Simulator, Zenoh + MCAP",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--scenario", default=str(DEFAULT_SCENARIO), metavar="TOML",
                   help=f"scenario file (default {DEFAULT_SCENARIO})")
    p.add_argument("--path", choices=("unsmoothed", "smoothed"), default="unsmoothed",
                   help="which planned path to fly (default unsmoothed, the paper's Fig. 5)")
    p.add_argument("--method", choices=("CALC", "SIM", "OPT"), default="OPT", type=str.upper,
                   help="heading detection for the DR list (default OPT, Brent)")
    p.add_argument("--out", default="logs/paper", metavar="DIR",
                   help="where the path, DR list and mission files go (default logs/paper)")
    p.add_argument("--speed", type=arg(SPEED, words={"max": None}), default="max", metavar="max|FACTOR",
                   help="Glider Simulator pace: max (default) or a factor x real time")
    p.add_argument("--water-depth", type=arg(WATER_DEPTH_M), default=4000.0, metavar="M",
                   help="water depth for the Glider Simulator (default 4000 m: open ocean)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    from simstack.telemetry import cli_hooks

    cli_hooks.add_arguments(p)
    p.set_defaults(func=run, mission="paper")


def _say(args, msg: str) -> None:
    print(msg, file=sys.stderr if args.json else sys.stdout, flush=True)


DAY_S = 86_400.0


class _Failed(Exception):
    """A step that cannot go on: ``simstack paper: <message>`` on stderr, exit 1."""


def run(args: argparse.Namespace) -> int:
    """The paper's job end to end: plan, DR list, Simple Simulator, Glider Simulator (Zenoh + MCAP)."""
    speed = args.speed  # None: 'max'; the option's type checked its range (simstack.limits.SPEED)
    scn = _scenario(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    try:
        plan, path = _plan(args, scn, out)
        field = scn.make_field()
        stem = f"{scn.name}_{args.path}_{args.method.lower()}"
        dr = _dr_list(args, scn, field, path, out, stem)
        simple_err, simple_delay = _simple(args, scn, field, path, dr)
        observers, fl = _glider(args, scn, field, path, out, stem, speed)
    except _Failed as e:
        print(f"simstack paper: {e}", file=sys.stderr)
        return 1
    s = fl.result.summary()
    glider_err, glider_delay = fl.position_error_m, fl.time_delay_min
    if fl.t_last_s is not None:
        _say(args, f"   reached its last DR waypoint {glider_err:.0f} m from the goal, time delay "
                   f"{glider_delay:+.1f} min; {s['mission_hours']:.1f} mission hours in {s['wall_s']:.1f} s wall")
    else:
        _say(args, f"   never reached the last DR waypoint ({s.get('abort') or 'mission ended'})")
    mcaps = [str(c.mcap_path) for o in observers for c in [getattr(o, "config", None)]
             if c is not None and getattr(c, "mcap_path", None)]
    if mcaps:
        _say(args, f"5. MCAP log: {', '.join(mcaps)} (open in Foxglove; replay: simstack replay FILE --rate 3600)")
    if args.json:
        print(json.dumps({
            "scenario": scn.name, "path": args.path, "method": args.method,
            "plan": {k: plan.to_dict()[k] for k in ("vertices", "edges", "cost_function_calls",
                                                    "current_model_calls", "computing_time_s")},
            "travel_time_d": path.travel_time_s / DAY_S, "legs": path.n_legs,
            "simple": {"position_error_m": simple_err, "time_delay_min": simple_delay},
            "glider": {"position_error_m": glider_err, "time_delay_min": glider_delay,
                       "mission_hours": s["mission_hours"], "wall_s": s["wall_s"]},
            "mcap": mcaps, "wall_s": time.perf_counter() - t0,
        }))
    return 0 if glider_err is not None else 1


def _scenario(args: argparse.Namespace):
    """The scenario; the Glider Simulator needs it dimensional, with an [origin]."""
    from simstack.planner import ScenarioError, load_scenario

    try:
        scn = load_scenario(args.scenario)
    except ScenarioError as e:
        raise UserError(str(e)) from None
    if scn.dimensionless or scn.origin is None:
        raise UserError(f"{args.scenario}: the Glider Simulator needs a dimensional scenario with an [origin]")
    return scn


def _plan(args: argparse.Namespace, scn, out: Path):
    """1. The A*TVE plan (written to ``out``) and the path the lists follow."""
    from simstack.planner import NoPathError, plan_scenario

    try:
        plan = plan_scenario(scn)
    except NoPathError as e:
        raise _Failed(f"no path: {e}") from None
    plan.write(out)
    path = plan.to_planned_path(args.path)
    p_un, p_sm = plan.unsmoothed, plan.smoothed
    _say(args, f"1. A*TVE plan of {scn.name}: {plan.vertices} vertices, {plan.edges} edges, "
               f"{plan.cost_function_calls} cost-function calls, {plan.current_model_calls} current-model calls, "
               f"{plan.computing_time_s:.3f} s")
    _say(args, f"   unsmoothed {p_un.length_m / 1000:.1f} km, {p_un.n_legs} legs, {p_un.travel_time_s / DAY_S:.3f} d"
               + (f"; smoothed {p_sm.length_m / 1000:.1f} km, {p_sm.n_legs} legs, {p_sm.travel_time_s / DAY_S:.3f} d"
                  if p_sm is not None else "")
               + "   (paper: 168.6 km, 17 legs, 2.459 d; 6 legs, 2.456 d)")
    return plan, path


def _make_list(field, path, tac, method: str, origin):
    from simstack.guidance.lists import DRListFailed, create_dr_list

    try:
        return create_dr_list(field, path, tac, method, origin=origin)
    except DRListFailed as e:
        raise _Failed(str(e)) from None


def _dr_list(args: argparse.Namespace, scn, field, path, out: Path, stem: str):
    """2. The DR list with the scenario's tactical data (the paper's Table XI)."""
    tac = scn.tactics
    dr = _make_list(field, path, tac, args.method, scn.origin)
    dr.write(out / f"{stem}_drlist.csv")
    _say(args, f"2. DR waypoint list ({args.method}, DR speed {tac.v_dr_mps} m/s): {len(dr.xy_dr) - 1} legs, "
               f"{dr.nfev} error-function calls -> {out / (stem + '_drlist.csv')}")
    return dr


def _simple(args: argparse.Namespace, scn, field, path, dr) -> tuple[float, float]:
    """3. The Simple Simulator flies the list: its end's distance to the goal (m) and delay (min)."""
    from simstack.guidance.simple_sim import fly_dr_list

    tac = scn.tactics
    sim = fly_dr_list(field, dr.xy_dr, path.t_s[0], tac.v_dr_mps, tac.v_sim_mps, dr.climb_to_m, dr.dive_to_m)
    simple_err = float(np.hypot(*(sim.end_xy - path.xy_m[-1])))
    simple_delay = (sim.duration_s - path.travel_time_s) / 60.0
    _say(args, f"3. Simple Simulator: ends {simple_err:.0f} m from the goal, time delay {simple_delay:+.1f} min")
    return simple_err, simple_delay


def _glider(args: argparse.Namespace, scn, field, path, out: Path, stem: str, speed):
    """4. The Glider Simulator with Zenoh + MCAP flies a mission of the list.

    Like the paper (section VI.C), the DR list for the real vehicle is built with the tactical data
    measured on that vehicle (our Glider Simulator's own ``simstack tactical``), so the glider switches
    legs when the plan expects it to. Returns the observers (to name their logs) and the flight.
    """
    from simstack.experiments.table12 import measure_tactics
    from simstack.glidersim.dr_flight import fly_dr_mission, write_dr_list_mission
    from simstack.telemetry import cli_hooks

    gtac, _, _ = measure_tactics(hours=6.0)
    if gtac is None:
        raise UserError("the Glider Simulator's tactical data could not be measured")
    gdr = _make_list(field, path, gtac, args.method, scn.origin)
    _say(args, f"4. Glider Simulator tactical data (measured): climb/dive to {gtac.climb_to_m:.2f} / "
               f"{gtac.dive_to_m:.2f} m, DR speed {gtac.v_dr_mps:.3f} m/s, true speed {gtac.v_sim_mps:.3f} m/s "
               f"(paper: 2.52 / 102.48 m, 0.342, 0.382 m/s)")
    gdr.write(out / f"{stem}_glider_drlist.csv")
    mpath = write_dr_list_mission(scn, gdr.xy_dr, out / "mission", stem,
                                  header=f"simstack paper: {args.path} path, {args.method} DR list")
    args.mission = str(mpath)
    if not args.glider:
        args.glider = "paper"
    observers = cli_hooks.make_observers(args)
    _say(args, f"   mission {mpath} (watch: simstack listen 'simstack/{args.glider}/**')")
    try:
        fl = fly_dr_mission(scn, mpath, len(gdr.xy_dr), path.xy_m[-1], path.travel_time_s,
                            water_depth_m=args.water_depth, observers=observers, speed=speed, record=10)
    finally:
        for o in observers:
            close = getattr(o, "close", None)
            if callable(close):
                close()
    return observers, fl
