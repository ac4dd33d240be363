"""Tables XI and XII: the dimensional 3-D scenario, flown by the Simple and the Glider Simulator.

Table XI: plan ``missions/table11.toml`` (the paper's tactical data) with
A*TVE and smoothing; compare graph size, counts, lengths, waypoints, times.

Table XII: DR waypoint lists by CALC / SIM / OPT for the unsmoothed and the
smoothed path, flown

* by the Simple Simulator with the paper's Table XI tactical data -- the
  paper's own setting, so these rows are the like-for-like reproduction of
  its "Simple Simulator" columns;
* by the Glider Simulator (``simstack.glidersim.runner.fly``: the list wrapped
  into a Slocum mission by ``mission_writer``, the paper_glider vehicle, the
  3-D jet with field time offset = the start time, 4000 m of water, current
  correction off, no GPS until the end). As the paper did with its simulator,
  the plan and the lists for these runs use the tactical data measured on
  *our* Glider Simulator (``simstack.glidersim.tactical.tactical_data``);
  the Simple Simulator flies the same lists too (its prediction of the
  glider, the blue line of the paper's Figs 5 and 6).

Position error: distance between the goal and the true end point (Simple
Simulator: the end of the list; Glider Simulator: the true position when the
dead reckoning reaches the last DR waypoint). Time delay: that time minus the
planned travel time, in minutes.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field as dc_field, replace
from pathlib import Path
from typing import Any

import numpy as np

from simstack.experiments import paper_values as pv
from simstack.experiments.progress import Progress
from simstack.experiments.scenarios import TABLE11_FILE, Scenario, load
from simstack.guidance.headings import XTOL_RAD
from simstack.guidance.lists import DRList, DRListFailed, create_dr_list
from simstack.guidance.simple_sim import DEFAULT_STEP_CONTROL, StepControl, fly_dr_list
from simstack.path import PlannedPath
from simstack.errors import UserError
from simstack.planner.astar import NoPathError
from simstack.planner.plan import ScenarioPlan, plan_scenario
from simstack.tactics import Tactics

DAY_S = 86_400.0
PATHS = ("unsmoothed", "smoothed")
SIMULATORS = ("simple", "glider")

#: Water depth for the Glider Simulator runs (m): deep enough that the seafloor never matters.
WATER_DEPTH_M = 4000.0

#: Depth at which the track figures show the current (m): mid-dive, below the 15 m wind layer.
FIGURE_DEPTH_M = 50.0


@dataclass(frozen=True)
class Table12Config:
    """What to run. ``glider_runs``: (path, method) pairs flown in the Glider Simulator."""

    methods: tuple[str, ...] = pv.METHODS
    paths: tuple[str, ...] = PATHS
    glider_runs: tuple[tuple[str, str], ...] = tuple((p, m) for p in PATHS for m in pv.METHODS)
    xtol_rad: float = XTOL_RAD
    control: StepControl = DEFAULT_STEP_CONTROL
    water_depth_m: float = WATER_DEPTH_M
    tactical_hours: float = 12.0
    record_every: int = 1
    diagnostics: bool = True

    @classmethod
    def quick(cls) -> "Table12Config":
        return cls(methods=("CALC", "OPT"), paths=("unsmoothed",), glider_runs=(("unsmoothed", "OPT"),), xtol_rad=1e-3,
                   control=replace(DEFAULT_STEP_CONTROL, eps=4 * DEFAULT_STEP_CONTROL.eps),
                   tactical_hours=4.0, record_every=2, diagnostics=False)


@dataclass
class ListRun:
    """One DR list flown by one simulator."""

    path: str
    method: str
    simulator: str
    tactics: str  # "paper" or "measured"
    ok: bool
    message: str = ""
    position_error_m: float | None = None
    time_delay_min: float | None = None
    dr: DRList | None = None
    track_xy: np.ndarray | None = None
    dr_track_xy: np.ndarray | None = None
    arrays: dict[str, np.ndarray] | None = None
    summary: dict[str, Any] | None = None
    mission_file: str | None = None
    surfaced_position_error_m: float | None = None
    surfaced_time_delay_min: float | None = None
    elapsed_s: float = 0.0


@dataclass
class Table12Run:
    scenario: Scenario
    plan_paper: ScenarioPlan
    plan_measured: ScenarioPlan | None = None
    tactics_measured: Tactics | None = None
    tactical: dict[str, Any] | None = None
    tactical_source: str = ""
    runs: list[ListRun] = dc_field(default_factory=list)
    missing: list[str] = dc_field(default_factory=list)
    diagnostics: dict[str, Any] = dc_field(default_factory=dict)
    plan_elapsed_s: float = 0.0

    def get(self, path: str, method: str, simulator: str, tactics: str) -> ListRun | None:
        for r in self.runs:
            if (r.path, r.method, r.simulator, r.tactics) == (path, method, simulator, tactics):
                return r
        return None


# ---------------------------------------------------------------------------
# running
# ---------------------------------------------------------------------------

def measure_tactics(hours: float) -> tuple[Tactics | None, dict[str, Any] | None, str]:
    """Tactical data of our Glider Simulator (``simstack tactical``'s function), or None if not available."""
    try:
        from drivers.vehicle import paper_glider
        from simstack.glidersim.tactical import tactical_data
    except ImportError as e:
        return None, None, f"simstack.glidersim.tactical not available ({e})"
    r = tactical_data(paper_glider(), climb_to_m=pv.COMMANDED_BAND_M[0], dive_to_m=pv.COMMANDED_BAND_M[1],
                      hours=hours)
    tac = Tactics(v_sim_mps=float(r.v_true_mps), v_dr_mps=float(r.v_dr_mps),
                  climb_to_m=float(r.climb_to_m), dive_to_m=float(r.dive_to_m))
    src = (f"simstack.glidersim.tactical.tactical_data(paper_glider(), climb_to_m=5, dive_to_m=100, "
           f"hours={hours:g}) -- the equivalent of `simstack tactical`")
    return tac, r.as_dict(), src


def _simple(field, path: PlannedPath, which: str, method: str, tac: Tactics, tag: str,
            cfg: Table12Config) -> ListRun:
    t0 = time.perf_counter()
    try:
        dr = create_dr_list(field, path, tac, method, xtol_rad=cfg.xtol_rad, control=cfg.control)
    except DRListFailed as e:
        return ListRun(which, method, "simple", tag, ok=False, message=str(e), elapsed_s=time.perf_counter() - t0)
    sim = fly_dr_list(field, dr.xy_dr, path.t_s[0], tac.v_dr_mps, tac.v_sim_mps, dr.climb_to_m, dr.dive_to_m,
                      cfg.control)
    err = float(np.hypot(*(sim.end_xy - path.xy_m[-1])))
    delay = (sim.duration_s - path.travel_time_s) / 60.0
    return ListRun(which, method, "simple", tag, ok=True, position_error_m=err, time_delay_min=delay, dr=dr,
                   track_xy=np.column_stack([sim.x_m, sim.y_m]), elapsed_s=time.perf_counter() - t0)


def fly_glider(scn: Scenario, dr: DRList, path: PlannedPath, which: str, method: str, out_dir: Path,
               cfg: Table12Config) -> ListRun:
    """Wrap the DR list into a mission, fly it in the Glider Simulator, measure at the last DR waypoint."""
    from simstack.glidersim.dr_flight import fly_dr_list

    t0 = time.perf_counter()
    name = f"t12_{which[:5]}_{method.lower()}"
    zc, zd = pv.COMMANDED_BAND_M
    mdir = out_dir / "table12" / name
    planned_s = path.travel_time_s
    fl = fly_dr_list(scn, dr.xy_dr, path.xy_m[-1], planned_s, mdir, name, climb_to_m=zc, dive_to_m=zd,
                     header=f"Table XII: {which} path, {method} DR list (simstack experiments)",
                     water_depth_m=cfg.water_depth_m, record=cfg.record_every)
    mpath = fl.mission_path
    dr.write(mdir / f"{name}_drlist.csv")
    res = fl.result
    s = res.summary()
    a = res.arrays
    rel = str(mpath.relative_to(out_dir)) if mpath.is_relative_to(out_dir) else str(mpath)
    if fl.t_last_s is None:
        why = s.get("abort") or s.get("end_reason") or "mission ended"
        return ListRun(which, method, "glider", "measured", ok=False, dr=dr, summary=s, mission_file=rel,
                       message=f"the glider never reached the last DR waypoint ({why})",
                       elapsed_s=time.perf_counter() - t0)
    k = fl.k_last
    err, delay = fl.position_error_m, fl.time_delay_min
    keep = slice(0, k + 1)
    arrays = {n: a[n][keep] for n in ("t_s", "m_depth", "xs_water_vx", "xs_water_vy", "xs_x_lmc", "xs_y_lmc",
                                       "m_x_lmc", "m_y_lmc")}
    et = s.get("end_true") or {}
    surf_err = float(np.hypot(et["x_m"] - path.xy_m[-1][0], et["y_m"] - path.xy_m[-1][1])) if et else None
    surf_delay = (float(s["end_t_s"]) - planned_s) / 60.0 if s.get("end_t_s") is not None else None
    return ListRun(which, method, "glider", "measured", ok=True, position_error_m=err, time_delay_min=delay,
                   surfaced_position_error_m=surf_err, surfaced_time_delay_min=surf_delay, dr=dr, track_xy=np.column_stack([arrays["xs_x_lmc"], arrays["xs_y_lmc"]]),
                   dr_track_xy=np.column_stack([arrays["m_x_lmc"], arrays["m_y_lmc"]]), arrays=arrays,
                   summary=s, mission_file=rel, elapsed_s=time.perf_counter() - t0)


def run(missions_dir: Path, out_dir: Path, cfg: Table12Config, progress: Progress | None = None,
        only_plan: bool = False) -> Table12Run:
    scn = load(missions_dir / TABLE11_FILE)
    if scn.origin is None:
        raise UserError(f"{scn.path}: the Glider Simulator needs an [origin] (lat_deg, lon_deg) for its missions")
    if progress:
        progress.start("table11: A*TVE plan + smoothing (paper tactics)")
    t_plan = time.perf_counter()
    try:
        plan_paper = plan_scenario(scn)
    except NoPathError as e:
        raise UserError(f"{scn.path}: no path from the start to the goal: {e}") from None
    if progress:
        progress.advance("table11 plan")
    out = Table12Run(scn, plan_paper, plan_elapsed_s=time.perf_counter() - t_plan)
    if only_plan:
        return out
    field = scn.make_field()
    # 1. Simple Simulator with the paper's tactical data (the paper's own setting)
    for which in cfg.paths:
        path = plan_paper.to_planned_path(which)
        for m in cfg.methods:
            if progress:
                progress.start(f"table12 {which} {m}: DR list + Simple Simulator (paper tactics)")
            out.runs.append(_simple(field, path, which, m, scn.tactics, "paper", cfg))
            if progress:
                progress.advance(f"table12 {which} {m} simple")
    if cfg.diagnostics:
        if progress:
            progress.start("table12 diagnostics: re-timed plan, SIM plain mean, no wind layer")
        out.diagnostics = run_diagnostics(scn, plan_paper, cfg)
        if progress:
            progress.advance("table12 diagnostics")
    # 2. our Glider Simulator's tactical data -> plan, lists, Simple + Glider Simulator
    if progress:
        progress.start("table12: tactical data of our Glider Simulator")
    tac, tac_dict, src = measure_tactics(cfg.tactical_hours)
    if progress:
        progress.advance("tactical data")
    out.tactics_measured, out.tactical, out.tactical_source = tac, tac_dict, src
    if tac is None:
        out.missing.append(f"Glider Simulator rows: {src}")
        return out
    scn_m = dataclasses.replace(scn, tactics=tac)
    out.plan_measured = plan_scenario(scn_m)
    for which, m in cfg.glider_runs:
        path = out.plan_measured.to_planned_path(which)
        if progress:
            progress.start(f"table12 {which} {m}: DR list (our tactics) + Simple + Glider Simulator")
        sr = _simple(field, path, which, m, tac, "measured", cfg)
        out.runs.append(sr)
        if sr.dr is None:
            out.runs.append(ListRun(which, m, "glider", "measured", ok=False, message=sr.message))
        else:
            try:
                out.runs.append(fly_glider(scn_m, sr.dr, path, which, m, out_dir, cfg))
            except ImportError as e:
                out.missing.append(f"Glider Simulator ({which}, {m}): {e}")
            except (ValueError, RuntimeError, OSError) as e:  # a mission the runner refuses, a file error
                out.runs.append(ListRun(which, m, "glider", "measured", ok=False,
                                        message=f"Glider Simulator failed: {type(e).__name__}: {e}"))
        if progress:
            progress.advance(f"table12 {which} {m} glider")
    return out


def run_diagnostics(scn: Scenario, plan_paper: ScenarioPlan, cfg: Table12Config) -> dict[str, Any]:
    """Numbers that explain the differences to the paper (paper tactics, Simple Simulator)."""
    from simstack.experiments.diagnostics import retime_path

    d: dict[str, Any] = {}
    field = scn.make_field()
    path_u = plan_paper.to_planned_path("unsmoothed")
    for prof in ("time", "distance"):
        d[f"retime_{prof}_min"] = (retime_path(field, path_u, scn.tactics, depth_profile=prof)
                                   - path_u.travel_time_s) / 60.0
    for which in cfg.paths:
        path = plan_paper.to_planned_path(which)
        try:
            dr = create_dr_list(field, path, scn.tactics, "SIM", sim_mean="samples", control=cfg.control)
            d[f"sim_samples_{which}"] = (dr.position_error, dr.time_delay_s / 60.0)
        except DRListFailed as e:
            d[f"sim_samples_{which}"] = str(e)
    nowind = dataclasses.replace(scn, current={**scn.current, "W0_mps": 0.0})
    p_nw = plan_scenario(nowind, smooth=False)
    path_nw = p_nw.to_planned_path("unsmoothed")
    dr = create_dr_list(nowind.make_field(), path_nw, scn.tactics, "OPT", xtol_rad=cfg.xtol_rad, control=cfg.control)
    d["nowind_opt"] = (dr.position_error, dr.time_delay_s / 60.0)
    return d
