"""One ensemble member: the shared plan and DR list, flown in the member's own truth.

:func:`prepare` does what ``simstack paper`` does once -- plan the scenario
with A*TVE, measure our Glider Simulator's tactical data (or take the
scenario's), build the DR waypoint list -- and returns a :class:`SharedPlan`
(plain numbers and arrays: it is scattered to the workers once, not sent
with every task). :func:`run_member` flies one member in the Glider
Simulator or the Simple Simulator and returns a flat dict of results; it
never raises: a member that fails comes back with ``error`` set, so one bad
member cannot take the ensemble down.

Positions are in the scenario's local frame (x east, y north, m, about its
``[origin]``). "Arrival" is what the pilot planned for: the dead reckoning
reaching the last DR waypoint (Table XII's measuring point); the glider then
surfaces, and the surfacing is "the end" (where the GPS fix would show it).
"""

from __future__ import annotations

import dataclasses
import math
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from simstack.errors import UserError

from .perturb import perturbed_current
from .spec import DR_AOA_KEY, EnsembleSpec, ForecastPerturbation

#: Result fields of a member (all floats; NaN where the member has no value). ``error`` is separate text.
RESULT_FIELDS = ("end_x_m", "end_y_m", "end_dr_x_m", "end_dr_y_m", "dr_error_m", "end_t_s",
                 "arrival_t_s", "arrival_x_m", "arrival_y_m", "goal_error_m", "arrival_error_m",
                 "surfacings", "mission_hours", "wall_s", "cpu_s")


@dataclass(frozen=True)
class SharedPlan:
    """What every member shares: the DR list, its timing and the world it is flown in.

    ``xy_dr`` (N, 2) DR waypoints, row 0 the planned start (scenario frame,
    m); ``start_time_s`` field time of the planned departure; ``travel_time_s``
    the plan's; ``goal_xy`` the goal; ``v_dr_mps`` / ``v_sim_mps`` /
    ``climb_to_m`` / ``dive_to_m`` the tactical data the list was built with;
    ``current`` the scenario's ``[current]`` table (the forecast);
    ``mission_mi`` / ``mission_ma`` the Slocum mission flying the list.
    """

    name: str
    simulator: str
    xy_dr: np.ndarray
    start_time_s: float
    travel_time_s: float
    goal_xy: np.ndarray
    v_dr_mps: float
    v_sim_mps: float
    climb_to_m: float
    dive_to_m: float
    current: dict[str, Any]
    origin_lat: float
    origin_lon: float
    forecast: ForecastPerturbation
    preset: str
    water_depth_m: float
    max_mission_s: float
    record_every: int
    mission_mi: str
    mission_ma: dict[str, str]
    plan_info: dict[str, Any]

    def to_json(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["xy_dr"] = self.xy_dr.tolist()
        d["goal_xy"] = self.goal_xy.tolist()
        return d

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> "SharedPlan":
        d = dict(d)
        d["xy_dr"] = np.asarray(d["xy_dr"], dtype=float)
        d["goal_xy"] = np.asarray(d["goal_xy"], dtype=float)
        d["forecast"] = ForecastPerturbation(**d["forecast"])
        return cls(**d)


def prepare(spec: EnsembleSpec, say=lambda msg: None) -> SharedPlan:
    """Plan, tactical data and DR list, once for the whole ensemble (raises UserError on bad input)."""
    from simstack.control.mission_writer import dr_list_mission
    from simstack.guidance.lists import DRListFailed, create_dr_list
    from simstack.planner import NoPathError, ScenarioError, load_scenario, plan_scenario

    try:
        scn = load_scenario(spec.scenario)
    except ScenarioError as e:
        raise UserError(str(e)) from None
    if scn.dimensionless or scn.origin is None:
        raise UserError(f"{spec.scenario}: an ensemble needs a dimensional scenario with an [origin]")
    t0 = time.perf_counter()
    try:
        plan = plan_scenario(scn)
    except NoPathError as e:
        raise UserError(f"{spec.scenario}: no path to the goal: {e}") from None
    path = plan.to_planned_path(spec.path)
    say(f"plan of {scn.name}: {path.n_legs} legs, {path.travel_time_s / 86400.0:.3f} d "
        f"({time.perf_counter() - t0:.1f} s)")
    tac = scn.tactics
    if spec.tactics == "measured":
        from simstack.experiments.table12 import measure_tactics

        tac, _, why = measure_tactics(hours=6.0)
        if tac is None:
            raise UserError(f"the Glider Simulator's tactical data could not be measured: {why}")
    try:
        dr = create_dr_list(scn.make_field(), path, tac, spec.method, origin=scn.origin)
    except DRListFailed as e:
        raise UserError(f"{spec.scenario}: {e}") from None
    say(f"{spec.method} DR list: {len(dr.xy_dr) - 1} legs, DR speed {tac.v_dr_mps:.3f} m/s, "
        f"true speed {tac.v_sim_mps:.3f} m/s")
    mi, ma = dr_list_mission(dr.xy_dr[1:], scn.origin, name=f"ens_{spec.name}"[:64],
                             header=f"simstack ensemble {spec.name}: {spec.path} path, {spec.method} DR list")
    max_s = 3600.0 * spec.max_hours if spec.max_hours else 2.0 * path.travel_time_s + 6 * 3600.0
    return SharedPlan(
        name=spec.name, simulator=spec.simulator, xy_dr=np.asarray(dr.xy_dr, dtype=float),
        start_time_s=float(path.t_s[0]), travel_time_s=float(path.travel_time_s),
        goal_xy=np.asarray(path.xy_m[-1], dtype=float), v_dr_mps=float(tac.v_dr_mps), v_sim_mps=float(tac.v_sim_mps),
        climb_to_m=float(np.mean(dr.climb_to_m)), dive_to_m=float(np.mean(dr.dive_to_m)),
        current=dict(scn.current), origin_lat=scn.origin.lat0_deg, origin_lon=scn.origin.lon0_deg,
        forecast=spec.forecast, preset=spec.preset, water_depth_m=spec.water_depth_m, max_mission_s=max_s,
        record_every=spec.record_every, mission_mi=mi, mission_ma=dict(ma),
        plan_info={"scenario": scn.name, "legs": int(path.n_legs), "dr_legs": int(len(dr.xy_dr) - 1),
                   "method": spec.method, "path": spec.path, "tactics": spec.tactics},
    )


def warm_up() -> str:
    """Import and exercise the simulators once in this process, so no member pays for it.

    Run on every worker when it joins (a Dask worker plugin): the imports of
    the runner, drivers and numba-compiled parts, and a few cycles of flight
    (with the compiled engine, so its machine code is loaded -- or compiled into
    the cache, on a new machine -- before the first member).
    """
    from drivers.vehicle import paper_glider
    from simstack.glidersim.runner import fly
    from simstack.glidersim.tactical import straight_mission

    try:
        fly(straight_mission(), vehicle=paper_glider(), record=False, max_mission_s=120.0, engine="compiled")
    except Exception as e:  # a warm-up is an optimisation: a member will report the real error
        return f"warm-up failed: {type(e).__name__}: {e}"
    return "warm"


def _nan_result() -> dict[str, float]:
    return {k: math.nan for k in RESULT_FIELDS}


def run_member(member: dict[str, Any], shared: SharedPlan) -> dict[str, Any]:
    """Fly one member; returns ``{"member", RESULT_FIELDS..., "error"}`` (``error`` None if it flew)."""
    t0, c0 = time.perf_counter(), time.process_time()
    out: dict[str, Any] = {"member": int(member["member"]), **_nan_result(), "error": None}
    try:
        fly = _fly_glider if shared.simulator == "glider" else _fly_simple
        out.update(fly(member, shared))
    except Exception as e:  # recorded, never raised: one bad member must not end the ensemble
        tb = traceback.extract_tb(e.__traceback__)
        where = f" ({Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
        out["error"] = f"{type(e).__name__}: {e}{where}"
    out["wall_s"] = time.perf_counter() - t0
    out["cpu_s"] = time.process_time() - c0
    if out["error"] is None:
        g = shared.goal_xy
        out["goal_error_m"] = float(math.hypot(out["end_x_m"] - g[0], out["end_y_m"] - g[1]))
        if math.isfinite(out["arrival_x_m"]):
            out["arrival_error_m"] = float(math.hypot(out["arrival_x_m"] - g[0], out["arrival_y_m"] - g[1]))
    return out


def _start_xy(member: dict[str, Any], shared: SharedPlan) -> tuple[float, float]:
    return (float(shared.xy_dr[0, 0] + member["start_dx_m"]), float(shared.xy_dr[0, 1] + member["start_dy_m"]))


def _vehicle(member: dict[str, Any], shared: SharedPlan):
    from drivers import vehicle as presets

    base = getattr(presets, shared.preset)()
    changes = {k: v for k, v in member["vehicle"].items() if k != DR_AOA_KEY}
    return dataclasses.replace(base, **changes) if changes else base


def _fly_glider(member: dict[str, Any], shared: SharedPlan) -> dict[str, Any]:
    from drivers.environment import Environment
    from drivers.state import StartState
    from simstack.control.mission_file import parse_mission_text
    from simstack.geo import LocalFrame
    from simstack.glidersim.runner import fly

    frame = LocalFrame(shared.origin_lat, shared.origin_lon)
    field = perturbed_current(shared.current, shared.forecast, member)
    env = Environment(field, frame, field_t0_s=shared.start_time_s + member["delay_s"],
                      water_depth_m=shared.water_depth_m)
    sx, sy = _start_xy(member, shared)
    mission = parse_mission_text(shared.mission_mi, shared.mission_ma, name=f"ens_{shared.name}"[:64])
    settings = [("u_use_current_correction", 1.0 if member["current_correction"] else 0.0, "ensemble member")]
    if DR_AOA_KEY in member["vehicle"]:
        settings.append(("u_angle_of_attack", math.radians(member["vehicle"][DR_AOA_KEY]), "ensemble member"))
    res = fly(mission, vehicle=_vehicle(member, shared), environment=env, start=StartState(x_m=sx, y_m=sy),
              record=shared.record_every, settings=settings, max_mission_s=shared.max_mission_s)
    s = res.summary()
    a = res.arrays
    ex, ey = frame.to_xy(s["end_true"]["lat"], s["end_true"]["lon"])
    dx, dy = frame.to_xy(s["end_dr"]["lat"], s["end_dr"]["lon"])
    out = {"end_x_m": float(ex), "end_y_m": float(ey), "end_dr_x_m": float(dx), "end_dr_y_m": float(dy),
           "dr_error_m": float(s["dr_error_m"]), "end_t_s": float(s["end_t_s"]),
           "surfacings": float(s["surfacings"]), "mission_hours": float(s["mission_hours"])}
    last = len(shared.xy_dr) - 2  # the last goto_list waypoint (the start row is not in the list)
    t_last = next((float(t) for t, kind, d in reversed(res.events)
                   if kind == "waypoint" and int(d.get("index", -1)) == last), None)
    if t_last is not None and len(a["t_s"]):
        ts = a["t_s"]
        lat = float(np.interp(t_last, ts, _deg(a["xs_lat"])))
        lon = float(np.interp(t_last, ts, _deg(a["xs_lon"])))
        ax, ay = frame.to_xy(lat, lon)
        out.update(arrival_t_s=t_last, arrival_x_m=float(ax), arrival_y_m=float(ay))
    return out


def _deg(ddmm: np.ndarray) -> np.ndarray:
    from simstack.geo import ddmm_to_deg

    return np.asarray(ddmm_to_deg(ddmm), dtype=float)


def _fly_simple(member: dict[str, Any], shared: SharedPlan) -> dict[str, Any]:
    """The Simple Simulator (Table III) on the DR list: the planner's vehicle in the member's truth."""
    from simstack.guidance.simple_sim import fly_dr_list

    field = perturbed_current(shared.current, shared.forecast, member)
    xy = member_dr_list(member, shared)
    sim = fly_dr_list(field, xy, shared.start_time_s + member["delay_s"], shared.v_dr_mps, shared.v_sim_mps,
                      shared.climb_to_m, shared.dive_to_m)
    return simple_result(sim.end_xy, shared.xy_dr[-1], sim.duration_s, len(xy) - 1)


def member_dr_list(member: dict[str, Any], shared: SharedPlan) -> np.ndarray:
    """The DR list as the member flies it: from its own start to the shared DR waypoints."""
    xy = shared.xy_dr.copy()
    xy[0] = _start_xy(member, shared)
    return xy


def simple_result(end_xy, end_dr_xy, duration_s: float, legs: int) -> dict[str, float]:
    """A Simple Simulator member's results: it arrives (and surfaces) at the end of the list."""
    ex, ey = float(end_xy[0]), float(end_xy[1])
    dx, dy = float(end_dr_xy[0]), float(end_dr_xy[1])
    return {"end_x_m": ex, "end_y_m": ey, "end_dr_x_m": dx, "end_dr_y_m": dy,
            "dr_error_m": math.hypot(ex - dx, ey - dy), "end_t_s": float(duration_s), "arrival_t_s": float(duration_s),
            "arrival_x_m": ex, "arrival_y_m": ey, "surfacings": 1.0, "mission_hours": float(duration_s) / 3600.0}


def run_batch(members: list[dict[str, Any]], shared: SharedPlan) -> list[dict[str, Any]]:
    """Simple Simulator members flown together by the vectorised path; the same records as :func:`run_member`.

    If the batch as a whole fails (one member's bad input), its members are
    flown one by one, so only the bad one is recorded as failed.
    """
    from .perturb import perturbed_current_batch
    from .simple_batch import fly_dr_lists

    t0, c0 = time.perf_counter(), time.process_time()
    try:
        field = perturbed_current_batch(shared.current, shared.forecast, members)
        xy = np.stack([member_dr_list(m, shared) for m in members])
        t_dep = np.array([shared.start_time_s + m["delay_s"] for m in members])
        b = fly_dr_lists(field, xy, t_dep, shared.v_dr_mps, shared.v_sim_mps, shared.climb_to_m, shared.dive_to_m)
    except Exception:
        return [run_member(m, shared) for m in members]
    wall = (time.perf_counter() - t0) / max(len(members), 1)
    cpu = (time.process_time() - c0) / max(len(members), 1)
    out = []
    g = shared.goal_xy
    for i, m in enumerate(members):
        r = {"member": int(m["member"]), **_nan_result(), "error": None}
        r.update(simple_result(b.end_xy[i], shared.xy_dr[-1], float(b.duration_s[i]), len(shared.xy_dr) - 1))
        r["goal_error_m"] = r["arrival_error_m"] = float(math.hypot(r["end_x_m"] - g[0], r["end_y_m"] - g[1]))
        r["wall_s"], r["cpu_s"] = wall, cpu
        out.append(r)
    return out


def run_one(members: list[dict[str, Any]], shared: SharedPlan) -> list[dict[str, Any]]:
    """A task of one member (the Glider Simulator's, or the scalar Simple Simulator's)."""
    return [run_member(m, shared) for m in members]
