"""Tables XI and XII and their figures from a :class:`simstack.experiments.table12.Table12Run`: the rows
beside the paper's, the notes and findings that explain the differences, the track figures.

Apart from the runs (``table12.py``) so that a run and its report each read alone.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from simstack.experiments import paper_values as pv
from simstack.experiments.figures import Layer, plot_current_depth_time, plot_tracks, style
from simstack.experiments.table12 import (
    DAY_S,
    FIGURE_DEPTH_M,
    PATHS,
    ListRun,
    Table12Config,
    Table12Run,
)
from simstack.experiments.tables import TableResult, diff, fmt, rel_diff


# ---------------------------------------------------------------------------
# Table XI
# ---------------------------------------------------------------------------

def table11(run12: Table12Run) -> TableResult:
    p = run12.plan_paper
    P = pv.TABLE11
    u, s = p.unsmoothed, p.smoothed
    ours_per = p.current_model_calls / max(p.cost_function_calls, 1)
    paper_per = P["current_model_calls"] / P["cost_function_calls"]
    rows = [
        ("No. of vertices", p.vertices, P["n_vertices"], "0f", ""),
        ("No. of edges", p.edges, P["n_edges"], "0f", ""),
        ("No. of cost function calls", p.cost_function_calls, P["cost_function_calls"], "0f",
         "edges costed before the goal is closed: set by our A*TVE's admissible heuristic and lazy edge evaluation"),
        ("No. of current model calls", p.current_model_calls, P["current_model_calls"], "0f",
         f"{ours_per:.1f} current evaluations per costed edge vs the paper's {paper_per:.1f}: our TRAVELTIME "
         "flies an edge as one adaptive dive of >= 4 sub-segments"),
        ("Computing time (s)", p.computing_time_s, P["computing_time_s"], "3f",
         "the search alone; numba-compiled edge kernel on a shared 2-core machine vs the paper's i7-4900MQ"),
        ("Length unsmoothed path (km)", u.length_m / 1000, P["length_unsmoothed_km"], "3f", ""),
        ("Length smoothed path (km)", s.length_m / 1000 if s else None, P["length_smoothed_km"], "3f", ""),
        ("No. of waypoints unsmoothed", u.n_legs, P["waypoints_unsmoothed"], "0f", ""),
        ("No. of waypoints smoothed", s.n_legs if s else None, P["waypoints_smoothed"], "0f", ""),
        ("Travel time unsmoothed (d)", u.travel_time_s / DAY_S, P["travel_time_unsmoothed_d"], "4f", ""),
        ("Travel time smoothed (d)", s.travel_time_s / DAY_S if s else None, P["travel_time_smoothed_d"], "4f", ""),
    ]
    res = TableResult("table11", "Table XI: path planning (dimensional 3-D jet, A*TVE)",
                      ["quantity", "ours", "paper", "diff", "rel. diff", "note"])
    for name, ours, paper, f, note in rows:
        d = diff(ours, paper)
        rd = rel_diff(ours, paper)
        digits = int(f[0])
        if not note and rd is not None and abs(rd) >= 0.0005:
            note = _table11_note(name, rd)
        if not note and rd is not None and abs(rd) < 0.0005:
            note = "as the paper"
        res.rows.append([name, fmt(ours, digits) if ours is not None else "-", fmt(paper, digits), fmt(d, digits),
                         "-" if rd is None else f"{100 * rd:+.2f} %", note])
        res.records.append(dict(quantity=name, ours=ours, paper=paper, diff=d))
    sc = run12.scenario
    t = sc.tactics
    res.params = {
        "scenario": f"missions/{sc.path.name}",
        "area": f"x {tuple(v / 1000 for v in sc.x_range_m)} km, y {tuple(v / 1000 for v in sc.y_range_m)} km, "
                f"grid {sc.grid_m / 1000:g} km, {p.sectors}-sector",
        "tactical data (paper)": f"v_sim {t.v_sim_mps} m/s, v_dr {t.v_dr_mps} m/s, climb-to {t.climb_to_m} m, "
                                 f"dive-to {t.dive_to_m} m",
        "start": f"{tuple(v / 1000 for v in sc.start_m)} km at {sc.start_time_s / DAY_S:g} d; "
                 f"goal {tuple(v / 1000 for v in sc.goal_m)} km",
        "planner accuracy": ", ".join(f"{k}={v:g}" for k, v in sc.accuracy.items()) +
                            f", {sc.n_segments} dive(s) per edge",
    }
    return res


def _table11_note(name: str, rd: float) -> str:
    if name.startswith("Travel time"):
        minutes = rd * pv.TABLE11["travel_time_unsmoothed_d"] * 24 * 60
        return (f"same path, {minutes:+.0f} min longer: our planner's TRAVELTIME is slower than both simulators "
                "on it (see the Table XII findings on time delays)")
    if name.startswith("Length"):
        return "the same grid, a slightly different optimum among near-equal paths"
    if name.startswith("No. of waypoints"):
        return "the smoothing keeps fewer/more corners of a slightly different path"
    return ""


# ---------------------------------------------------------------------------
# Table XII
# ---------------------------------------------------------------------------

def _note12(run12: Table12Run, r: ListRun) -> str:
    paper = pv.TABLE12[r.path][r.method][r.simulator]
    if not r.ok:
        return r.message
    pe, pd = paper
    rel = (r.position_error_m - pe) / pe
    dg = run12.diagnostics
    if r.simulator == "simple" and r.tactics == "paper":
        if abs(rel) <= 0.10:
            txt = "position error as the paper (within 10 %)"
        elif r.method == "SIM":
            sl = dg.get(f"sim_samples_{r.path}")
            txt = ("SIM with the length-weighted mean of its heading sequence"
                   + (f" (the plain mean, which over-weights the short sub-segments of the wind layer: "
                      f"{sl[0]:.0f} m)" if isinstance(sl, tuple) else ""))
        elif r.method == "OPT":
            txt = ("OPT: one heading for the fixed element time cannot end exactly on the waypoint; "
                   + ("smaller" if rel < 0 else "larger") + " than the paper's")
        else:
            txt = "CALC: one mean current per element; " + ("smaller" if rel < 0 else "larger") + " than the paper's"
        if r.time_delay_min < pd - 5:
            txt += "; earlier than the paper (see the findings on time delays)"
        return txt
    if r.simulator == "simple":
        return "Simple Simulator on the lists built from our glider's tactical data (its prediction of the glider)"
    sr = run12.get(r.path, r.method, "simple", "measured")
    txt = "under 1 km" if r.position_error_m < 1000 else "over 1 km"
    txt += " and " + ("under 15 min" if abs(r.time_delay_min) < 15 else "over 15 min")
    if sr is not None and sr.ok:
        gap = r.position_error_m - sr.position_error_m
        txt += (f"; {gap:+.0f} m / {r.time_delay_min - sr.time_delay_min:+.1f} min from the Simple Simulator on the "
                "same list")
        if r.method == "CALC":
            txt += ("; CALC's error depends on each element's single mean current, and our elements differ with "
                    "our tactical data")
        elif r.position_error_m < pe:
            txt += ("; closer than the paper's glider because our lists use tactical data measured on this very "
                    "vehicle")
        elif r.method == "SIM":
            txt += "; farther than the paper: the Simple Simulator's SIM error carries over"
        else:
            txt += "; farther than the paper: the Simple Simulator's error on this list carries over"
    if r.time_delay_min < pd - 5:
        txt += "; earlier than the paper: the plan is slower than the flight (see findings)"
    return txt


def table12(run12: Table12Run, cfg: Table12Config) -> TableResult:
    cols = ["path", "method", "simulator", "tactics", "pos. error m", "paper m", "diff m", "delay min",
            "paper min", "diff min", "note"]
    res = TableResult("table12", "Table XII: DR lists flown by the Simple and the Glider Simulator", cols)
    order = {("simple", "paper"): 0, ("glider", "measured"): 1, ("simple", "measured"): 2}
    runs = sorted(run12.runs, key=lambda r: (PATHS.index(r.path), pv.METHODS.index(r.method),
                                              order[(r.simulator, r.tactics)]))
    for r in runs:
        pe, pd = pv.TABLE12[r.path][r.method][r.simulator]
        res.rows.append([r.path, r.method, r.simulator, r.tactics, fmt(r.position_error_m, 1), fmt(pe, 2),
                         fmt(diff(r.position_error_m, pe), 1), fmt(r.time_delay_min, 2), fmt(pd, 2),
                         fmt(diff(r.time_delay_min, pd), 2), _note12(run12, r)])
        rec = dict(path=r.path, method=r.method, simulator=r.simulator, tactics=r.tactics,
                   position_error_m=r.position_error_m, time_delay_min=r.time_delay_min,
                   paper_position_error_m=pe, paper_time_delay_min=pd, reached=r.ok, message=r.message)
        tac = run12.scenario.tactics if r.tactics == "paper" else run12.tactics_measured
        if tac is not None:
            rec["tactics_values"] = dict(v_sim_mps=tac.v_sim_mps, v_dr_mps=tac.v_dr_mps,
                                         climb_to_m=tac.climb_to_m, dive_to_m=tac.dive_to_m)
        if r.mission_file:
            rec["mission_file"] = r.mission_file
        if r.surfaced_time_delay_min is not None:
            rec["surfaced_position_error_m"] = r.surfaced_position_error_m
            rec["surfaced_time_delay_min"] = r.surfaced_time_delay_min
        res.records.append(rec)
    compact = []
    for which in PATHS:
        for m in pv.METHODS:
            sp = run12.get(which, m, "simple", "paper")
            gl = run12.get(which, m, "glider", "measured")
            if sp is None and gl is None:
                continue
            ps, pg = pv.TABLE12[which][m]["simple"], pv.TABLE12[which][m]["glider"]

            def pair(r, paper, i, digits):
                v = None if r is None else (r.position_error_m if i == 0 else r.time_delay_min)
                return f"{fmt(v, digits)} / {fmt(paper[i], 2)}"

            compact.append([which, m, pair(sp, ps, 0, 1), pair(sp, ps, 1, 2), pair(gl, pg, 0, 1), pair(gl, pg, 1, 2)])
    res.extra.append(("In the paper's layout (ours / paper; Simple Simulator with the paper's tactical data, Glider "
                      "Simulator with ours)",
                      ["path", "method", "Simple: position error m", "Simple: time delay min",
                       "Glider: position error m", "Glider: time delay min"], compact))
    res.params = _params12(run12, cfg)
    res.notes += _findings12(run12)
    res.missing += run12.missing
    return res


def _params12(run12: Table12Run, cfg: Table12Config) -> dict[str, Any]:
    t = run12.scenario.tactics
    p: dict[str, Any] = {
        "paper tactics (Table XI)": f"v_sim {t.v_sim_mps} m/s, v_dr {t.v_dr_mps} m/s, band [{t.climb_to_m}, "
                                    f"{t.dive_to_m}] m",
    }
    if run12.tactics_measured is not None:
        m = run12.tactics_measured
        p["our tactics (measured)"] = (f"v_sim (true) {m.v_sim_mps:.4f} m/s, v_dr {m.v_dr_mps:.4f} m/s, band "
                                       f"[{m.climb_to_m:.2f}, {m.dive_to_m:.2f}] m")
        p["measured by"] = run12.tactical_source
        if run12.plan_measured is not None:
            u = run12.plan_measured.unsmoothed
            s = run12.plan_measured.smoothed
            p["plan with our tactics"] = (f"unsmoothed {u.n_legs} legs, {u.travel_time_s / DAY_S:.4f} d; smoothed "
                                          f"{s.n_legs if s else '-'} legs, "
                                          f"{(s.travel_time_s / DAY_S) if s else float('nan'):.4f} d")
    p["Glider Simulator"] = (f"paper_glider vehicle, commanded band {pv.COMMANDED_BAND_M} m, paper_3d_jet with "
                             f"field_t0 = {run12.scenario.start_time_s / DAY_S:g} d, water depth "
                             f"{cfg.water_depth_m:g} m, u_use_current_correction 0, no GPS until the end")
    p["heading search tolerance xtol (rad)"] = cfg.xtol_rad
    c = cfg.control
    p["Simple Simulator step control"] = (f"h0={c.h0}, h_min={c.h_min}, h_max={c.h_max}, eps={c.eps} m/s, "
                                          f"tau={c.tau}, {c.n_intervals} intervals")
    return p


def _findings12(run12: Table12Run) -> list[str]:
    """What Table XII shows, sentence by sentence, with the numbers of this run."""
    out: list[str] = []
    _findings_errors(run12, out)
    _findings_glider_vs_simple(run12, out)
    out.append(_finding_delays(run12))
    _findings_against_paper_times(run12, out)
    return out


def _findings_errors(run12: Table12Run, out: list[str]) -> None:
    """The position errors against the paper's: CALC largest, OPT small, the glider's SIM and OPT."""
    c = run12.get("unsmoothed", "CALC", "simple", "paper")
    o = run12.get("unsmoothed", "OPT", "simple", "paper")
    if c and c.ok:
        rel = (c.position_error_m - 1807.15) / 1807.15
        out.append(f"Simple Simulator, unsmoothed, CALC: {c.position_error_m:.0f} m vs the paper's 1807 m "
                   f"({100 * rel:+.1f} %); CALC has the largest errors, as in the paper: one average current "
                   "vector per element where the current varies in time and space.")
    if o and o.ok:
        out.append(f"Simple Simulator, unsmoothed, OPT: {o.position_error_m:.1f} m (paper 26.1 m; target <= 100 m).")
    g = [r for r in run12.runs if r.simulator == "glider" and r.method in ("SIM", "OPT")]
    if g:
        ok = [r for r in g if r.ok and r.position_error_m < 1000 and abs(r.time_delay_min) < 15]
        out.append(f"Glider Simulator, SIM and OPT: {len(ok)} of {len(g)} runs under 1 km and under 15 min "
                   "(paper: 'less than 1 km and approximately 10 min').")


def _findings_glider_vs_simple(run12: Table12Run, out: list[str]) -> None:
    """The Glider Simulator on the same list as the Simple Simulator, and why our tactics differ."""
    pairs = [(r, run12.get(r.path, r.method, "simple", "measured")) for r in run12.runs
             if r.simulator == "glider" and r.ok]
    pairs = [(g, s) for g, s in pairs if s is not None and s.ok]
    if pairs:
        dp = max(abs(g.position_error_m - s.position_error_m) for g, s in pairs)
        dt = max(abs(g.time_delay_min - s.time_delay_min) for g, s in pairs)
        out.append(f"On the same DR list the Glider Simulator ends within {dp:.0f} m and {dt:.1f} min of the Simple "
                   "Simulator (all rows), so the glider rows inherit the Simple Simulator's pattern: SIM's error "
                   "comes from how it averages its heading sequence (see the weighted mean below), the delays from "
                   "the plan's travel time. The paper's glider was further from its Simple Simulator (its 'Glider "
                   "Simulator estimated parameters ... can be interpreted as uncertainties'); ours measures the "
                   "tactical data on the very vehicle it then flies.")
    if run12.tactics_measured is not None:
        m = run12.tactics_measured
        t = run12.scenario.tactics
        out.append(
            f"Our glider's tactical data differ from the paper's: true speed {m.v_sim_mps:.3f} m/s "
            f"(paper {t.v_sim_mps}), DR speed {m.v_dr_mps:.3f} m/s (paper {t.v_dr_mps}). "
            + ("Our DR is faster than the truth: dead reckoning takes the pitch for the glide angle and the "
               "glide path is steeper than the pitch (angle of attack), so it overestimates the horizontal "
               "speed; the paper reports the opposite sign."
               if m.v_dr_mps > m.v_sim_mps else
               "As in the paper the DR speed is below the true speed.")
            + " The Glider Simulator rows therefore use a plan and lists built with our numbers, as the paper "
              "built its lists with its simulator's numbers; the Simple Simulator rows with the paper's numbers "
              "compare like for like with the paper's Simple Simulator column.")


def _finding_delays(run12: Table12Run) -> str:
    """Why our time delays are earlier than the paper's: the plan's length, the dive model, the wind layer."""
    u = run12.plan_paper.unsmoothed
    dt_min = (u.travel_time_s / DAY_S - pv.TABLE11["travel_time_unsmoothed_d"]) * DAY_S / 60
    dd = [r.time_delay_min - pv.TABLE12[r.path][r.method][r.simulator][1] for r in run12.runs if r.ok]
    span = f"{-max(dd):.0f} to {-min(dd):.0f} min" if dd else "some minutes"
    txt = (f"Time delays: ours are {span} earlier than the paper's. (1) Our plan of the same scenario is "
           f"{dt_min:+.0f} min longer than the paper's (Table XI); a delay is counted against the plan.")
    dg = run12.diagnostics
    if "retime_time_min" in dg:
        prof = run12.scenario.depth_profile
        txt += (f" (2) Re-timing the plan's path independently (solve_ivp, track held) gives "
                f"{dg['retime_time_min']:+.1f} min with the depth linear in time (how the simulators dive; the "
                f"planner's profile here: {prof}) and {dg['retime_distance_min']:+.1f} min with it linear in "
                "distance (the paper's Fig. 3 reading): the dive model decides how long the glider stays in the "
                "15 m tail-wind layer. (The rest: each element of a DR list is timed from where the glider really "
                "ended the previous one, a little ahead along the track, so the list's elements start early.)")
    if "nowind_opt" in dg:
        e, dl = dg["nowind_opt"]
        txt += (f" (3) Without the wind layer (W0 = 0) the OPT list's delay is {dl:+.1f} min "
                f"(with it: {run12.get('unsmoothed', 'OPT', 'simple', 'paper').time_delay_min:+.1f} min), so most "
                "of the early arrival comes from the wind layer."
                if run12.get("unsmoothed", "OPT", "simple", "paper") else "")
    return txt


def _findings_against_paper_times(run12: Table12Run, out: list[str]) -> None:
    """The delays against the paper's planned times, and SIM's heading mean."""
    u, dg = run12.plan_paper.unsmoothed, run12.diagnostics
    off = {"unsmoothed": (u.travel_time_s / DAY_S - pv.TABLE11["travel_time_unsmoothed_d"]) * DAY_S / 60}
    if run12.plan_paper.smoothed is not None:
        off["smoothed"] = (run12.plan_paper.smoothed.travel_time_s / DAY_S
                           - pv.TABLE11["travel_time_smoothed_d"]) * DAY_S / 60
    parts = []
    for r in run12.runs:
        if r.simulator == "simple" and r.tactics == "paper" and r.ok and r.path in off:
            parts.append(f"{r.path} {r.method} {r.time_delay_min + off[r.path]:+.1f} "
                         f"(paper {pv.TABLE12[r.path][r.method]['simple'][1]:+.2f})")
    if parts:
        out.append("Measured against the paper's planned travel times (2.459 d / 2.456 d) instead of ours, the "
                   "Simple Simulator's flight durations give delays of " + ", ".join(parts) + " min: the flights "
                   "themselves take about as long as the paper's; the difference in the delay column lies in the "
                   "plan's travel time.")
    if any(k.startswith("sim_samples_") for k in dg):
        parts = [f"{k[len('sim_samples_'):]} {v[0]:.0f} m / {v[1]:+.1f} min" for k, v in dg.items()
                 if k.startswith("sim_samples_") and isinstance(v, tuple)]
        out.append("SIM averages its heading sequence weighted by sub-segment length (the mean heading along the "
                   "element); with the plain mean over the sequence (Simple Simulator, paper tactics): "
                   + ", ".join(parts) + ". The paper's SIM errors lie between the two; Table VI says only "
                   "mean(phi), and with step-size control the sub-segments are not equal.")


# ---------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------

def figures(run12: Table12Run, out_dir: Path) -> list[tuple[str, str]]:
    figs: list[tuple[str, str]] = []
    scn = run12.scenario
    plan = run12.plan_measured or run12.plan_paper
    tactic_tag = "measured" if run12.plan_measured is not None else "paper"
    for which, num in (("unsmoothed", 5), ("smoothed", 6)):
        try:
            path = plan.to_planned_path(which)
        except ValueError:
            continue
        simple = run12.get(which, "OPT", "simple", tactic_tag)
        glider = run12.get(which, "OPT", "glider", "measured")
        layers = [Layer(path.xy_m, "planned path (A*TVE)", style=style("planned"))]
        if simple and simple.dr is not None:
            layers.append(Layer(simple.dr.xy_dr, "DR waypoints (OPT)", kind="points", style=style("dr", ls="none")))
        # the glider under the Simple Simulator: where they coincide both stay visible
        if glider and glider.track_xy is not None:
            layers.append(Layer(glider.track_xy, "Glider Simulator, true", style=style("glider_true", lw=2.6)))
            layers.append(Layer(glider.dr_track_xy, "Glider Simulator, dead reckoned", style=style("glider_dr")))
        if simple and simple.track_xy is not None:
            layers.append(Layer(simple.track_xy, "Simple Simulator", style=style("simple", lw=1.0)))
        if len(layers) == 1:
            continue
        pts = np.vstack([np.asarray(l.xy).reshape(-1, 2) for l in layers])
        pad = 12_000.0
        x0, y0 = pts.min(axis=0) - pad
        x1, y1 = pts.max(axis=0) + pad
        out = out_dir / f"fig{num}_table12_{which}.png"
        plot_tracks(out, scn.make_field(), extent=(x0, x1, y0, y1), t_field=scn.start_time_s, z_field=FIGURE_DEPTH_M,
                    layers=layers, unit_scale=1000.0, unit_label="(km)", field_label="current speed (m/s)",
                    marks=[(scn.start_m[0], scn.start_m[1], "start"), (scn.goal_m[0], scn.goal_m[1], "goal")],
                    title=f"Fig. {num}: {which} path, OPT DR list ({tactic_tag} tactics); current at "
                          f"{FIGURE_DEPTH_M:g} m, t = {scn.start_time_s / DAY_S:g} d")
        figs.append((str(out), f"Fig. {num}: the {which} path, its OPT DR waypoints, the Simple Simulator track and "
                               "the Glider Simulator's true and dead-reckoned tracks."))
    g = run12.get("unsmoothed", "OPT", "glider", "measured")
    if g and g.arrays is not None and len(g.arrays["t_s"]) > 2:
        a = g.arrays
        for num, q in ((7, "direction"), (8, "speed")):
            out = out_dir / f"fig{num}_current_{q}.png"
            plot_current_depth_time(out, a["t_s"], a["m_depth"], a["xs_water_vx"], a["xs_water_vy"], quantity=q,
                                    title=f"Fig. {num}: ocean current {q} met by the glider (unsmoothed path, OPT)")
            figs.append((str(out), f"Fig. {num}: the current {q} the Glider Simulator met, by depth (m_depth) and "
                                   "mission time, from its per-cycle truth xs_water_vx / xs_water_vy."))
    return figs
