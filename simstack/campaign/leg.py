"""One leg of a campaign strategy: plan and list it on the forecast, fly it in the truth, and account
for what the glider saw (its GPS fix, its own current estimate) in the strategy's state.

Split from :func:`simstack.campaign.loop.fly_strategy` so each step reads alone; the loop decides
when a strategy is done, these steps only do one leg.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from simstack.campaign.config import CampaignConfig, Strategy
from simstack.campaign.forecast import DAY_S, ForecastSource
from simstack.campaign.planning import plan_from_fix
from simstack.campaign.strategies import build_leg, leg_needs_plan
from simstack.geo import ddmm_to_deg
from simstack.logtargets import LogTargetError
from simstack.outfiles import OutputWriteError, writing

#: m_present_time of departure (s since 1970): the epoch the Glider Simulator's runs use by default
EPOCH_S = 1.5652224e9
RECORD_EVERY = 5  # cycles between recorded rows of a leg's flight (4 s cycles: 20 s)


def fix_after(res, frame) -> tuple[float, float] | None:
    """The last valid GPS fix of a flight, in the campaign frame (m), or None."""
    for _, kind, d in reversed(res.events):
        if kind == "gps_fix" and d.get("valid"):
            x, y = frame.to_xy(float(ddmm_to_deg(d["lat"])), float(ddmm_to_deg(d["lon"])))
            return float(x), float(y)
    return None


def save_flight(res, frame, t0_s: float, leg_dir: Path) -> None:
    """The leg's records (``flight.npz``, campaign frame m, campaign clock s) and events (``events.json``)."""
    a = res.arrays
    tx, ty = frame.to_xy(ddmm_to_deg(a["xs_lat"]), ddmm_to_deg(a["xs_lon"]))
    dx, dy = frame.to_xy(ddmm_to_deg(a["m_lat"]), ddmm_to_deg(a["m_lon"]))
    with writing(leg_dir / "flight.npz") as f:
        np.savez_compressed(f, t_s=a["t_s"] + t0_s, true_x_m=tx, true_y_m=ty, dr_x_m=dx, dr_y_m=dy,
                            depth_m=a["xs_depth"], m_water_vx=a["m_water_vx"], m_water_vy=a["m_water_vy"],
                            xs_water_vx=a["xs_water_vx"], xs_water_vy=a["xs_water_vy"])
    ev = [{"t_s": float(t) + t0_s, "kind": k, "detail": {kk: (vv if isinstance(vv, (int, float, str, bool))
                                                              or vv is None else str(vv)) for kk, vv in d.items()}}
          for t, k, d in res.events]
    with writing(leg_dir / "events.json") as f:
        f.write_text(json.dumps(ev) + "\n", encoding="utf-8")


def plan_and_list(cfg: CampaignConfig, strategy: Strategy, source: ForecastSource, st: dict, leg: int,
                  ldir: Path, memo: dict, tac, every: float, info: dict):
    """The leg's plan on the newest forecast (not for straight), its DR list and its mission files.

    Plans and lists are memoised by (forecast, fix, time[, method]): the planner and the list builder
    are deterministic, so strategies that share a plan make it once. Returns the leg's mission and the
    seconds spent planning and listing; a plan or list that cannot be made raises (the caller ends the
    strategy there).
    """
    from simstack.guidance.lists import create_dr_list

    scn, frame = cfg.scenario, cfg.scenario.origin
    now = cfg.departure_s + st["t_s"]
    fix = (st["fix_x_m"], st["fix_y_m"])
    path = fc_field = None
    plan_s = 0.0
    if leg_needs_plan(strategy):
        fc = source.at(now)
        fc.check_covers(now, now, f"leg {leg}")
        key = (id(fc.field), float(fix[0]), float(fix[1]), float(now), cfg.path_kind)
        t = time.perf_counter()
        if key not in memo:
            memo[key] = plan_from_fix(scn, fc.field, fix, now, cfg.path_kind)
        lp = memo[key]
        plan_s = time.perf_counter() - t
        fc.check_covers(now, float(lp.path.t_s[-1]), f"the plan of leg {leg}")
        path, fc_field = lp.path, fc.field
        with writing(ldir / "plan.csv") as f:
            path.write(f)
        st["plans"] += 1
        info |= {"forecast": fc.label, "forecast_issued_d": fc.issued_s / DAY_S,
                 "planned_travel_time_d": float(path.t_s[-1] - path.t_s[0]) / DAY_S,
                 "plan_waypoints": len(path.xy_m)}
    t = time.perf_counter()
    dr = None
    if path is not None:
        dkey = key + (strategy.method,)
        if dkey not in memo:
            memo[dkey] = create_dr_list(fc_field, path, tac, strategy.method, origin=frame)
        dr = memo[dkey]
    with writing(ldir / "mission"):
        lm = build_leg(strategy, leg=leg, out=ldir / "mission", frame=frame, goal_xy=np.asarray(scn.goal_m, float),
                       path=path, field=fc_field, tactics=tac, surface_every_s=every, dr=dr,
                       band_m=(cfg.climb_to_m, cfg.dive_to_m))
    return lm, plan_s, time.perf_counter() - t


def write_lists(strategy: Strategy, lm, ldir: Path) -> None:
    """The DR list (and for heading-list guidance the heading list) the pilot would send."""
    if lm.dr is not None:
        with writing(ldir / "drlist.csv") as f:
            lm.dr.write(f)
        if strategy.guidance == "heading-list":
            with writing(ldir / "heading_list.csv") as f:
                lm.dr.heading_list().write(f)


def fly_leg(cfg: CampaignConfig, strategy: Strategy, st: dict, leg: int, ldir: Path, lm, vehicle, truth,
            live: Any = None):
    """Fly the leg's mission in the truth from where the glider really is, logging Dinkum files as it
    would send them home; returns the flight result. A CurrentsError (the glider left the truth's
    files) passes to the caller; a failed Dinkum log raises OutputWriteError (the leg is not done)."""
    from drivers.environment import Environment
    from drivers.state import StartState
    from simstack.control.mission_file import load_mission
    from simstack.dinkum.observer import DinkumLogger
    from simstack.glidersim.runner import fly

    frame = cfg.scenario.origin
    env = Environment(truth(), frame, field_t0_s=cfg.departure_s + st["t_s"], water_depth_m=cfg.water_depth_m)
    start = StartState(time_s=EPOCH_S + st["t_s"], x_m=st["x_m"], y_m=st["y_m"])
    try:
        with writing(ldir / "dbd"):
            dinkum = DinkumLogger(dbd_dir=ldir / "dbd", glider="campaign", mission_number=leg, say_errors=False)
    except LogTargetError as e:
        raise OutputWriteError(ldir / "dbd", str(e)) from None
    mission = load_mission(lm.mission_path)
    observers: list[Any] = [dinkum]
    if live is not None:  # the Foxglove live view: this strategy's channels, this leg's waypoints
        from simstack.telemetry.foxglove import mission_waypoints

        live.use_glider(f"campaign/{strategy.slug}")
        live.set_waypoints(mission_waypoints(mission))
        observers.append(live)
    res = fly(mission, vehicle=vehicle, environment=env, start=start,
              record=RECORD_EVERY, max_mission_s=cfg.max_s - st["t_s"], observers=observers)
    lost = [e for e in res.observer_errors if e.startswith(type(dinkum).__name__)]
    lost += [dinkum.report["error"]] if dinkum.report.get("error") else []
    if lost:  # the glider's own logs of the leg are part of what the campaign leaves
        raise OutputWriteError(ldir / "dbd", f"the glider's Dinkum log failed: {lost[0]}")
    return res


def account(cfg: CampaignConfig, strategy: Strategy, st: dict, leg: int, res, info: dict, out: Path,
            lm, timings: dict[str, float]) -> float:
    """What the leg changed in the strategy's state (time, fix, the glider's current estimate) and
    whether the strategy is done; returns the leg's time (s) and writes ``leg.json``."""
    frame, goal = cfg.scenario.origin, np.asarray(cfg.scenario.goal_m, dtype=float)
    s = res.summary()
    leg_t = float(res.arrays["t_s"][-1]) if len(res.arrays["t_s"]) else 0.0
    leg_t = max(leg_t, s["mission_hours"] * 3600.0)
    end_x, end_y = frame.to_xy(s["final_true"]["lat"], s["final_true"]["lon"])
    gfix = fix_after(res, frame) if s["surfacings"] else None
    err = float(np.hypot(*(np.asarray(gfix) - goal))) if gfix is not None else math.nan
    water = next(((d["m_water_vx"], d["m_water_vy"]) for _, k, d in reversed(res.events)
                  if k == "gps_fix" and "m_water_vx" in d), (math.nan, math.nan))
    info |= {"mission": str(lm.mission_path.relative_to(out)), "end_reason": s["end_reason"],
             "leg_time_s": leg_t, "surfacings": s["surfacings"], "distance_true_m": s["distance_true_m"],
             "fix_m": list(gfix) if gfix else None, "fix_to_goal_m": err,
             "end_true_m": [float(end_x), float(end_y)], "m_water_vx": water[0], "m_water_vy": water[1],
             **timings, "wall_s_mission": s["wall_s"]}
    with writing(out / strategy.slug / f"leg{leg:02d}" / "leg.json") as f:
        f.write_text(json.dumps(info, indent=1) + "\n", encoding="utf-8")
    st["legs"].append(info)
    st["t_s"] += leg_t
    st["surfacings"] += int(s["surfacings"])
    st["distance_m"] += float(s["distance_true_m"])
    st["x_m"], st["y_m"] = float(end_x), float(end_y)
    if gfix is not None:
        st["fix_x_m"], st["fix_y_m"] = gfix
        st["m_water_vx"], st["m_water_vy"] = float(water[0]), float(water[1])
    st["arrival_error_m"] = err if gfix is not None else float(np.hypot(end_x - goal[0], end_y - goal[1]))
    _end_if_done(cfg, strategy, st, leg, s, gfix, err)
    return leg_t


def _end_if_done(cfg: CampaignConfig, strategy: Strategy, st: dict, leg: int, s: dict, gfix, err: float) -> None:
    """The strategy ends on arrival (a fix within the radius), out of time, on an abort, when the open
    loop's single list is done, or on a leg without a fix (there is nothing to re-plan from)."""
    if gfix is not None and err <= cfg.arrival_radius_m:
        st |= {"done": True, "arrived": True, "end_reason": f"arrived: fix {err:.0f} m from the goal"}
    elif st["t_s"] >= cfg.max_s - 1.0:
        st |= {"done": True, "end_reason": f"out of time ({cfg.max_s / DAY_S:g} d)"}
    elif s["abort"]:
        st |= {"done": True, "end_reason": f"mission aborted: {s['abort']}"}
    elif strategy.guidance != "straight" and not strategy.replan:
        st |= {"done": True, "end_reason": "open loop: the list is done"}
    elif gfix is None:
        st |= {"done": True, "end_reason": f"leg {leg} ended without a GPS fix ({s['end_reason']})"}
