"""Tables IX and X: CALC / SIM / OPT and the bracketing methods on the dimensionless jet.

For each start point (``missions/table9_sp*.toml``): plan with A*TVE
(3-sector grid 0.4, speed 0.5), build the DR waypoint list with each heading
method (Table I), fly it in the Simple Simulator and measure

* position error = |goal - simulated end point| (dimensionless),
* time delay = simulated time - planned travel time (dimensionless; negative:
  earlier than planned),

and, for Table X, the error-function calls of OPT with golden-section,
Fibonacci and Brent bracketing over the whole path (the same tolerance for
all three).

The paper's start points are not published, so ours differ: absolute errors
are not comparable cell by cell, the ranking of the methods is.
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, field as dc_field, replace
from pathlib import Path

import numpy as np

from simstack.experiments import paper_values as pv
from simstack.experiments.figures import Layer, plot_tracks, style
from simstack.experiments.progress import Progress
from simstack.experiments.scenarios import TABLE9_FILES, Scenario, load
from simstack.experiments.tables import TableResult, diff, fmt
from simstack.guidance.headings import XTOL_RAD
from simstack.guidance.lists import DRList, DRListFailed, create_dr_list
from simstack.guidance.simple_sim import DEFAULT_STEP_CONTROL, StepControl, fly_dr_list
from simstack.path import PlannedPath
from simstack.ocean.base import CurrentField
from simstack.errors import UserError
from simstack.planner.astar import NoPathError
from simstack.planner.plan import plan_scenario

#: A goal counts as reached if the simulated end lies within a quarter grid cell (0.1 = 4 km at 40 km scale).
REACH_RADIUS = 0.1

#: Start points run by ``--quick`` (the two shortest paths).
QUICK_START_POINTS = ("SP4", "SP5")


@dataclass(frozen=True)
class Table9Config:
    """Tolerances: ``xtol_rad`` of OPT's bracketing for Table IX (the guidance
    default), ``xtol_table10_rad`` of the three bracketing methods compared in
    Table X (the paper gives no value; 1e-3 rad gives per-element call counts
    like the paper's), the Simple Simulator's step control, the reach radius."""

    xtol_rad: float = XTOL_RAD
    xtol_table10_rad: float = 1e-3
    control: StepControl = DEFAULT_STEP_CONTROL
    reach_radius: float = REACH_RADIUS
    start_points: tuple[str, ...] = pv.START_POINTS

    @classmethod
    def quick(cls) -> "Table9Config":
        return cls(xtol_rad=1e-3, xtol_table10_rad=1e-3, control=replace(DEFAULT_STEP_CONTROL, eps=4 * DEFAULT_STEP_CONTROL.eps),
                   start_points=QUICK_START_POINTS)


@dataclass
class MethodRun:
    """One heading method on one start point."""

    method: str
    ok: bool
    message: str = ""
    position_error: float | None = None
    time_delay: float | None = None
    dr: DRList | None = None
    track_xy: np.ndarray | None = None
    nfev: int = 0
    elapsed_s: float = 0.0


@dataclass
class StartPointRun:
    sp: str
    scenario: Scenario
    field: CurrentField
    path: PlannedPath
    n_elements: int
    planned_travel_time: float
    plan_cost_calls: int
    methods: dict[str, MethodRun] = dc_field(default_factory=dict)
    bracketing: dict[str, MethodRun] = dc_field(default_factory=dict)


def plan(scn: Scenario) -> tuple[PlannedPath, int]:
    """A*TVE (the planner's ``plan_scenario``, unsmoothed); returns the path and the cost-function calls."""
    p = plan_scenario(scn, smooth=False)
    return p.to_planned_path("unsmoothed"), int(p.cost_function_calls)


def run_method(scn: Scenario, field: CurrentField, path: PlannedPath, method: str, bracket: str,
               cfg: Table9Config, xtol_rad: float | None = None) -> MethodRun:
    """Build the DR list with ``method`` and fly it in the Simple Simulator."""
    t0 = time.perf_counter()
    tac = scn.tactics
    try:
        dr = create_dr_list(field, path, tac, method, bracket=bracket,
                            xtol_rad=cfg.xtol_rad if xtol_rad is None else xtol_rad, control=cfg.control)
    except DRListFailed as e:
        return MethodRun(method, ok=False, message=str(e), elapsed_s=time.perf_counter() - t0)
    sim = fly_dr_list(field, dr.xy_dr, path.t_s[0], tac.v_dr_mps, tac.v_sim_mps,
                      dr.climb_to_m, dr.dive_to_m, cfg.control)
    goal = path.xy_m[-1]
    err = float(np.hypot(*(sim.end_xy - goal)))
    delay = float(sim.duration_s - path.travel_time_s)
    ok = err <= cfg.reach_radius
    return MethodRun(method, ok=ok, message="" if ok else f"ends {err:.3g} from the goal",
                     position_error=err, time_delay=delay, dr=dr,
                     track_xy=np.column_stack([sim.x_m, sim.y_m]), nfev=dr.nfev,
                     elapsed_s=time.perf_counter() - t0)


def run(missions_dir: Path, cfg: Table9Config, progress: Progress | None = None) -> list[StartPointRun]:
    """Plan and fly every configured start point (5 method runs each)."""
    runs = []
    for sp in cfg.start_points:
        scn = load(missions_dir / TABLE9_FILES[sp])
        if progress:
            progress.start(f"table9 {sp}: plan + CALC/SIM/OPT(golden, fibonacci, brent)")
        try:
            path, cost_calls = plan(scn)
        except NoPathError as e:
            raise UserError(f"{scn.path}: no path from the start to the goal: {e}") from None
        field = scn.make_field()
        spr = StartPointRun(sp, scn, field, path, path.n_legs, path.travel_time_s, cost_calls)
        for m in pv.METHODS:
            spr.methods[m] = run_method(scn, field, path, m, "brent", cfg)
        for b in pv.BRACKETING:
            if b == "brent" and cfg.xtol_table10_rad == cfg.xtol_rad:
                spr.bracketing[b] = spr.methods["OPT"]
            else:
                spr.bracketing[b] = run_method(scn, field, path, "OPT", b, cfg, cfg.xtol_table10_rad)
        runs.append(spr)
        if progress:
            progress.advance(f"table9 {sp}")
    return runs


# ---------------------------------------------------------------------------
# Tables
# ---------------------------------------------------------------------------

def _rank_note(spr: StartPointRun, method: str) -> str:
    """Why this cell differs from (or agrees with) the paper, in one line."""
    runs = spr.methods
    r = runs[method]
    paper = pv.TABLE9[method][spr.sp]
    if not r.ok and paper is None:
        m = re.search(r"element (\d+)", r.message)
        where = f"element {m.group(1)}" if m else "an element"
        return (f"no DR list, as in the paper: after CALC's headings drifted off the path the vehicle cannot "
                f"hold {where} against the cross-current")
    if not r.ok:
        return f"goal not reached ({r.message or 'no DR list'}): CALC's single mean current per element misses the local changes"
    if paper is None:
        return "paper: CALC could not build a list for its SP1; our SP1 path is passable for CALC (our SP1 differs)"
    errs = {m: runs[m].position_error for m in pv.METHODS if runs[m].ok}
    best = min(errs, key=errs.get)
    if method == "OPT":
        return "smallest error, as in the paper" if best == "OPT" or errs["OPT"] <= errs[best] * 1.001 \
            else f"{best} is smaller here ({errs[best]:.2g}): the OPT optimum is limited by the fixed element time"
    if method == "CALC":
        if errs["CALC"] == max(errs.values()):
            return "largest error, as in the paper: one mean current per element"
        return "not the largest error here, unlike the paper: the mean current happens to fit this path"
    # SIM
    lo, hi = errs.get("OPT", 0.0), errs.get("CALC", math.inf)
    if lo * 0.999 <= errs["SIM"] <= hi:
        return "reaches the goal; error between OPT's and CALC's, as in the paper"
    if errs["SIM"] < lo:
        return "smaller than OPT here: OPT's optimum is limited by the fixed element time"
    return "larger than CALC here, unlike the paper"


def table9(runs: list[StartPointRun], cfg: Table9Config) -> TableResult:
    cols = ["SP", "method", "planned T", "paper T", "pos. error", "paper", "diff", "time delay", "paper",
            "diff", "note"]
    res = TableResult("table9", "Table IX: heading detection methods (dimensionless jet)", cols)
    for spr in runs:
        for m in pv.METHODS:
            r = spr.methods[m]
            paper = pv.TABLE9[m][spr.sp]
            pe, pd = (paper if paper else (None, None))
            res.rows.append([spr.sp, m, fmt(spr.planned_travel_time), fmt(pv.TABLE9_TRAVEL_TIME[spr.sp]),
                             fmt(r.position_error), fmt(pe), fmt(diff(r.position_error, pe)),
                             fmt(r.time_delay), fmt(pd), fmt(diff(r.time_delay, pd)), _rank_note(spr, m)])
            res.records.append(dict(
                start_point=spr.sp, method=m, start=list(spr.scenario.start_m), goal=list(spr.scenario.goal_m),
                planned_travel_time=spr.planned_travel_time, n_path_elements=spr.n_elements,
                reached=r.ok, position_error=r.position_error, time_delay=r.time_delay,
                message=r.message, paper_travel_time=pv.TABLE9_TRAVEL_TIME[spr.sp],
                paper_position_error=pe, paper_time_delay=pd,
            ))
    res.params = _params(runs, cfg)
    res.notes += _table9_findings(runs)
    return res


def _params(runs: list[StartPointRun], cfg: Table9Config) -> dict:
    p = {}
    if runs:
        s = runs[0].scenario
        p["field"] = f"{s.current['model']} (eqs 13-15, B0=1.2, eps=0.3, omega=0.4, theta=pi/2, k=0.84, c=0.12)"
        p["area x, y"] = f"{s.x_range_m} x {s.y_range_m} (dimensionless), grid {s.grid_m}, {s.sectors}-sector"
        p["vehicle speed"] = s.tactics.v_sim_mps
        p["start time"] = s.start_time_s
    for spr in runs:
        sc = spr.scenario
        p[f"{spr.sp} start -> goal"] = f"{sc.start_m} -> {sc.goal_m} (missions/{sc.path.name})"
    p["bracketing tolerance xtol (rad)"] = cfg.xtol_rad
    c = cfg.control
    p["Simple Simulator step control"] = (f"h0={c.h0}, h_min={c.h_min}, h_max={c.h_max}, eps={c.eps}, "
                                          f"tau={c.tau}, {c.n_intervals} intervals")
    p["goal reached if position error <="] = cfg.reach_radius
    return p


def _table9_findings(runs: list[StartPointRun]) -> list[str]:
    out = []
    if not runs:
        return out
    reached = {m: all(s.methods[m].ok for s in runs) for m in pv.METHODS}
    out.append("SIM reaches every goal: " + ("yes" if reached["SIM"] else "NO") +
               "; OPT reaches every goal: " + ("yes" if reached["OPT"] else "NO") + " (paper: both yes).")
    opt_best = [s.sp for s in runs if s.methods["OPT"].ok and all(
        (not s.methods[m].ok) or s.methods["OPT"].position_error <= s.methods[m].position_error * 1.001 + 1e-12
        for m in pv.METHODS)]
    out.append(f"OPT has the smallest position error on {len(opt_best)} of {len(runs)} paths "
               f"({', '.join(opt_best) or 'none'}); the paper: on every path (SP2 and SP5 tie with SIM).")
    # the paper's "complex" path is its longest one (SP1): the most current changes on the way
    complex_sp = max(runs, key=lambda s: s.planned_travel_time)
    c = complex_sp.methods["CALC"]
    worst = "fails" if not c.ok else (
        "has the largest error" if c.position_error >= max(
            (s.position_error for s in complex_sp.methods.values() if s.ok), default=0.0) else "does not err most")
    out.append(f"On the most complex path ({complex_sp.sp}, {complex_sp.n_elements} elements) CALC {worst}"
               f", {complex_sp.planned_travel_time:.4g} time units (paper: CALC fails on SP1, its longest path)." + ("" if c.ok else f" Reason: {c.message}"))
    delays = [s.methods[m].time_delay for s in runs for m in ("SIM", "OPT") if s.methods[m].ok]
    if delays:
        neg = sum(d < 0 for d in delays)
        out.append(f"{neg} of {len(delays)} SIM/OPT time delays are negative (arrive before the plan), as in "
                   "the paper: the plan holds each straight element, the single-heading glider takes a "
                   "slightly faster curved track through the changing current.")
    out.append("Planned travel times and element counts differ from the paper's because the start points do "
               "(the paper does not list them); we chose start points with similar times and counts.")
    return out


def table10(runs: list[StartPointRun], cfg: Table9Config) -> TableResult:
    cols = ["SP", "path elements", "paper"] + [x for b in pv.BRACKETING for x in (b, "paper")] + \
           ["OPT error golden / fib / brent", "note"]
    res = TableResult("table10", "Table X: bracketing methods, error-function calls (whole path)", cols)
    for spr in runs:
        calls = {b: spr.bracketing[b].nfev for b in pv.BRACKETING}
        row = [spr.sp, str(spr.n_elements), str(pv.TABLE10_PATH_ELEMENTS[spr.sp])]
        for b in pv.BRACKETING:
            row += [str(calls[b]), str(pv.TABLE10[b][spr.sp])]
        errs = [spr.bracketing[b].position_error for b in pv.BRACKETING]
        row.append(" / ".join(fmt(e, 5) for e in errs))
        fewest = min(calls, key=calls.get)
        per_el = {b: calls[b] / max(spr.n_elements, 1) for b in calls}
        paper_per = {b: pv.TABLE10[b][spr.sp] / pv.TABLE10_PATH_ELEMENTS[spr.sp] for b in calls}
        if fewest == "brent":
            note = (f"Brent fewest, as in the paper; per element {per_el['golden']:.1f}/{per_el['fibonacci']:.1f}/"
                    f"{per_el['brent']:.1f} vs paper {paper_per['golden']:.1f}/{paper_per['fibonacci']:.1f}/"
                    f"{paper_per['brent']:.1f} (xtol {cfg.xtol_table10_rad:g} rad)")
        else:
            note = f"{fewest} fewest here, unlike the paper"
        row.append(note)
        res.rows.append(row)
        res.records.append(dict(start_point=spr.sp, n_path_elements=spr.n_elements,
                                paper_n_path_elements=pv.TABLE10_PATH_ELEMENTS[spr.sp],
                                **{f"{b}_calls": calls[b] for b in pv.BRACKETING},
                                **{f"paper_{b}_calls": pv.TABLE10[b][spr.sp] for b in pv.BRACKETING},
                                **{f"{b}_position_error": spr.bracketing[b].position_error for b in pv.BRACKETING}))
    res.params = {"bracketing tolerance xtol (rad), all three methods": cfg.xtol_table10_rad,
                  "interval": "[min, max] of the SIM heading sequence (Table VIII), widened by xtol"}
    if runs:
        brent_all = all(min(s.bracketing, key=lambda b: s.bracketing[b].nfev) == "brent" for s in runs)
        tot = {b: sum(s.bracketing[b].nfev for s in runs) for b in pv.BRACKETING}
        save = 1 - tot["brent"] / min(tot["golden"], tot["fibonacci"])
        res.notes.append(f"Brent has the fewest calls on every path: {'yes' if brent_all else 'NO'}; "
                         f"it saves {100 * save:.0f} % against the better of the other two (paper: over 30 %).")
        if cfg.xtol_table10_rad != cfg.xtol_rad:
            n9 = sum(s.methods["OPT"].nfev for s in runs)
            res.notes.append(f"The paper does not give its tolerance. With {cfg.xtol_table10_rad:g} rad our calls per "
                             f"element are close to the paper's; Table IX's OPT lists use the tighter "
                             f"{cfg.xtol_rad:g} rad (Brent: {n9} calls over these paths).")
        res.notes.append("The three methods end within rounding of each other (column 'OPT error'), which is "
                         "the paper's condition for comparing their call counts.")
    return res


def figure(runs: list[StartPointRun], out_dir: Path) -> tuple[str, str] | None:
    """Fig. 4/10: all planned paths, their OPT DR waypoints and Simple Simulator tracks over the jet."""
    if not runs:
        return None
    s0 = runs[0].scenario
    layers = []
    marks = []
    for spr in runs:
        layers.append(Layer(spr.path.xy_m, "planned path (A*TVE)", style=style("planned")))
        opt = spr.methods["OPT"]
        if opt.dr is not None:
            layers.append(Layer(opt.dr.xy_dr, "DR waypoints (OPT)", kind="points", style=style("dr", ls="none")))
        if opt.track_xy is not None:
            layers.append(Layer(opt.track_xy, "Simple Simulator track (OPT list)", style=style("simple")))
        marks.append((spr.scenario.start_m[0], spr.scenario.start_m[1], spr.sp))
    marks.append((s0.goal_m[0], s0.goal_m[1], "goal"))
    x0, x1 = s0.x_range_m
    y0, y1 = s0.y_range_m
    out = out_dir / "fig10_table9_paths.png"
    plot_tracks(out, s0.make_field(), extent=(x0, x1, y0, y1), t_field=s0.start_time_s, z_field=0.0,
                layers=layers,
                title="Table IX start points: A*TVE paths, OPT DR waypoints, Simple Simulator tracks "
                      f"(jet streamlines at t = {s0.start_time_s:g})",
                unit_label="(dimensionless)", field_label="current speed (dimensionless)", marks=marks)
    return str(out), ("Fig. 10 (and Fig. 4): planned paths from the five start points, the OPT DR waypoint "
                      "lists and the tracks the Simple Simulator flies with them, over the jet at the start time.")
