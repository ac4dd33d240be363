"""The run summary a pilot reads: where did it go, when, how well did it know, what did it cost.

A pilot after a flight asks: which waypoints were reached and when; at each
surfacing, where the GPS put the glider, how far the dead reckoning was off,
and how the glider's own depth-averaged current estimate (``m_water_vx/vy``)
compares with the water it really flew through; how far the true end is from
the goal; how much battery it used and how many days are left; and where the
logs went.

Why an observer: ``simstack run`` records no per-cycle arrays (a multi-day
run would hold hundreds of MB), so :class:`PilotLog` gathers, as the run
flies, the few aggregates the summary needs (the true water velocity
averaged over each dead-reckoned segment, the end position).
:func:`pilot_summary` turns it, the run's events, the environment and the
driver's battery (its coulomb counter, ``SimDriver.battery``: the pack the
sensors ``m_coulomb_amphr_total`` / ``m_battery`` read, not a second
integration of it) into the summary; a run recorded with ``record=True`` can
be replayed through a fresh :class:`PilotLog` (:func:`log_from_arrays`) instead.

Units: s since mission start, decimal degrees, m, m/s, Wh.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from simstack.observer import NullObserver

__all__ = ["PilotLog", "PilotSummary", "pilot_summary", "log_from_arrays", "format_summary", "goal_latlon",
           "run_failure"]


class PilotLog(NullObserver):
    """Per-cycle aggregates for :func:`pilot_summary`, fed by the runner like any observer.

    Between two GPS fixes the glider dead-reckons; the current it estimates
    at the next fix is the mean water velocity over that span, so the truth
    to compare it with is the mean of ``xs_water_vx/vy`` over the same cycles.
    """

    def __init__(self) -> None:
        self._sx = self._sy = 0.0
        self._n = 0
        self.fixes: list[dict[str, Any]] = []
        self.waypoints: list[dict[str, Any]] = []
        self.end_true_xy: tuple[float, float] | None = None
        self.end_t_s = 0.0
        self.cycles = 0

    def on_cycle(self, t_s: float, state: Mapping[str, Any]) -> None:
        self.cycles += 1
        vx, vy = state["xs_water_vx"], state["xs_water_vy"]
        if vx == vx and vy == vy:  # not NaN
            self._sx += vx
            self._sy += vy
            self._n += 1
        self.end_true_xy = (state["xs_x_lmc"], state["xs_y_lmc"])
        self.end_t_s = t_s

    def on_event(self, t_s: float, kind: str, detail: Mapping[str, Any]) -> None:
        if kind == "waypoint":
            self.waypoints.append({"index": int(detail.get("index", -1)), "time_s": float(t_s)})
        elif kind == "gps_fix" and detail.get("valid", True):
            true = (self._sx / self._n, self._sy / self._n) if self._n else (math.nan, math.nan)
            self.fixes.append({"t_s": float(t_s), "detail": dict(detail), "true_v": true})
            self._sx = self._sy = 0.0
            self._n = 0


def log_from_arrays(arrays: Mapping[str, Any], events: Sequence[tuple[float, str, Mapping[str, Any]]]) -> PilotLog:
    """A :class:`PilotLog` rebuilt from a recorded run (``fly(..., record=True)``): cycles and events
    fed in time order (an event at time t after the cycles up to t, as the runner does)."""
    import numpy as np

    log = PilotLog()
    t = np.asarray(arrays["t_s"])
    names = list(arrays.keys())
    ev = sorted(events, key=lambda e: e[0])
    j = 0
    for i in range(len(t)):
        while j < len(ev) and ev[j][0] < t[i]:
            log.on_event(*ev[j])
            j += 1
        log.on_cycle(float(t[i]), {k: arrays[k][i] for k in names})
    for e in ev[j:]:
        log.on_event(*e)
    return log


@dataclass
class PilotSummary:
    """What :func:`pilot_summary` found; :meth:`as_dict` gives the ``--json`` keys."""

    waypoints_reached: list[dict[str, Any]]
    surfacing_log: list[dict[str, Any]]
    distance_to_goal_m: float | None
    goal: dict[str, float] | None
    energy_used_wh: float | None
    energy_left_wh: float | None
    endurance_days: float | None
    files: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"waypoints_reached": self.waypoints_reached, "surfacing_log": self.surfacing_log,
                "distance_to_goal_m": self.distance_to_goal_m, "goal": self.goal,
                "energy_used_wh": self.energy_used_wh, "energy_left_wh": self.energy_left_wh,
                "endurance_days": self.endurance_days, "files": self.files}


def goal_latlon(mission: Any) -> tuple[float, float] | None:
    """The last waypoint (lat, lon, decimal degrees) of the mission's last ``goto_list``, if it has one."""
    from simstack.geo import ddmm_to_deg

    for b in reversed(getattr(mission, "behaviors", ())):
        rows = b.blocks.get("waypoints") if getattr(b, "name", "") == "goto_list" else None
        if rows:
            lon, lat = rows[-1]
            return float(ddmm_to_deg(lat)), float(ddmm_to_deg(lon))
    return None


def run_failure(summary: Mapping[str, Any], events: Sequence[tuple[float, str, Mapping[str, Any]]], *,
                time_limit_chosen: bool) -> str | None:
    """Why a run failed -- it ended because the world could not go on (the glider left the current
    field's grid or time span, or beached) or at the runner's time limit the pilot did not choose --
    or None for a run that ended as its mission or the pilot's ``--max-hours`` said.

    Why not the abort: a mission abort is the glider's own safe ending, reported as such."""
    for _t, kind, detail in events:
        if kind == "environment_limit":
            return str(detail.get("reason", "the environment ended the run"))
    reason = str(summary.get("end_reason") or "")
    if reason.startswith("max_mission_s") and not time_limit_chosen:
        return (f"the mission did not finish within the run's time limit ({reason}); give --max-hours to "
                "fly longer, or to stop there on purpose")
    return None


def _nan_none(v: float) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def pilot_summary(log: PilotLog, environment: Any, *, goal: tuple[float, float] | None = None,
                  files: Sequence[str] = (), battery: Any = None) -> PilotSummary:
    """The pilot's summary of a run from its :class:`PilotLog` and the environment it flew in.

    ``goal``: (lat, lon) decimal degrees to measure the true end against (e.g.
    :func:`goal_latlon` of the mission: its last waypoint). ``files``: the
    logs the run wrote. ``battery``: the driver's pack (``SimDriver.battery``, a
    ``drivers.energy.EnergyIntegrator``) for the energy lines. The surfacing table has one row per valid GPS fix
    after a dead-reckoned segment: the fix (lat, lon), the DR error at the
    fix (m), the glider's current estimate and the true mean current of the
    segment (speed, m/s; components as ``*_vx/vy``).
    """
    from simstack.geo import ddmm_to_deg

    frame = environment.frame
    rows = []
    for f in log.fixes:
        d = f["detail"]
        ex, ey = d.get("m_water_vx", math.nan), d.get("m_water_vy", math.nan)
        tx, ty = f["true_v"]
        if "dr_error_m" not in d:  # a fix with no dead-reckoned segment before it (the start)
            continue
        rows.append({
            "time_s": f["t_s"], "lat": float(ddmm_to_deg(d["lat"])), "lon": float(ddmm_to_deg(d["lon"])),
            "dr_error_m": _nan_none(d["dr_error_m"]),
            "current_est_mps": _nan_none(math.hypot(ex, ey)), "current_true_mps": _nan_none(math.hypot(tx, ty)),
            "current_est_vx": _nan_none(ex), "current_est_vy": _nan_none(ey),
            "current_true_vx": _nan_none(tx), "current_true_vy": _nan_none(ty),
        })
    dist = goal_d = None
    if goal is not None and log.end_true_xy is not None:
        gx, gy = frame.to_xy(goal[0], goal[1])
        dist = float(math.hypot(log.end_true_xy[0] - float(gx), log.end_true_xy[1] - float(gy)))
        goal_d = {"lat": goal[0], "lon": goal[1]}
    e = battery
    used = left = days = None
    if e is not None:
        used, left = float(e.used_wh), float(e.remaining_wh)
        days = _nan_none(e.endurance_days())
    return PilotSummary(list(log.waypoints), rows, dist, goal_d, used, left, days, [str(p) for p in files])


def observer_files(observers: Sequence[Any]) -> list[str]:
    """The files the run's observers wrote: the MCAP log, the Dinkum ``.dbd`` / ``.sbd`` / ``.dba`` files."""
    out: list[str] = []
    for o in observers:
        cfg = getattr(o, "config", None)
        if cfg is not None and getattr(cfg, "mcap_path", None):
            out.append(str(cfg.mcap_path))
        for w in getattr(o, "written", ()) or ():
            out.append(str(getattr(w, "path", w)))
        out.extend(str(p) for p in getattr(o, "written_dba", ()) or ())
    return out


def format_summary(s: PilotSummary, max_rows: int = 20) -> list[str]:
    """The summary as text lines (the surfacing table capped at ``max_rows`` rows, the last ones kept)."""
    lines = []
    if s.waypoints_reached:
        wp = ", ".join(f"{w['index']} at {w['time_s'] / 3600:.2f} h" for w in s.waypoints_reached[:max_rows])
        more = f" (+{len(s.waypoints_reached) - max_rows} more)" if len(s.waypoints_reached) > max_rows else ""
        lines.append(f"  waypoints reached: {wp}{more}")
    else:
        lines.append("  waypoints reached: none")
    if s.surfacing_log:
        lines.append("  surfacings      time h   GPS fix lat, lon        DR error m   current est / true m/s")
        rows = s.surfacing_log[-max_rows:]
        if len(s.surfacing_log) > max_rows:
            lines.append(f"    ... {len(s.surfacing_log) - max_rows} earlier surfacings")
        for r in rows:
            def f(v: float | None, fmt: str) -> str:
                return "-" if v is None else format(v, fmt)
            lines.append(f"    {r['time_s'] / 3600:17.2f}   {r['lat']:9.5f}, {r['lon']:10.5f}   {f(r['dr_error_m'], '10.0f')}"
                         f"   {f(r['current_est_mps'], '.3f')} / {f(r['current_true_mps'], '.3f')}")
    if s.distance_to_goal_m is not None:
        lines.append(f"  true end to the goal (last waypoint {s.goal['lat']:.5f}, {s.goal['lon']:.5f}): "
                     f"{s.distance_to_goal_m:.0f} m")
    if s.energy_used_wh is not None:
        days = "-" if s.endurance_days is None else f"{s.endurance_days:.1f}"
        lines.append(f"  energy: {s.energy_used_wh:.1f} Wh used, {s.energy_left_wh:.0f} Wh left, "
                     f"endurance {days} days at this mission's mean power")
    if len(s.files) > 4:  # a Dinkum log is a file per segment: name the folders
        import os
        dirs = sorted({os.path.dirname(f) or "." for f in s.files})
        lines.append(f"  files: {len(s.files)} in {', '.join(dirs)}")
    else:
        lines.append("  files: " + (", ".join(s.files) if s.files else "none"))
    return lines

