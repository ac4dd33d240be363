"""What a campaign leaves for people: a Markdown report, a figure, one MCAP for Foxglove.

All three are made from the campaign folder's leg files (not from memory), so
a resumed campaign's report is the whole campaign's.

MCAP topics (JSON, simulation time since 1970 as log time):

* ``simstack/campaign/<strategy>/fix/true`` and ``.../fix/dr`` --
  ``foxglove.LocationFix``: the true track and the glider's dead-reckoned one;
* ``simstack/campaign/<strategy>/plan`` -- ``foxglove.GeoJSON``, one message
  per leg at its start: the planned path (LineString), the list's waypoints
  (MultiPoint), the fix it was planned from and the goal (Points).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from simstack.campaign.loop import EPOCH_S, CampaignResult
from simstack.telemetry.mcaplog import ChunkedWriter
from simstack.telemetry.schema import LOCATION_FIX_SCHEMA

DAY_S = 86_400.0
GEOJSON_SCHEMA = {"title": "foxglove.GeoJSON", "type": "object",
                  "properties": {"geojson": {"type": "string", "description": "GeoJSON text"}},
                  "required": ["geojson"]}
COLOURS = ["tab:green", "tab:red", "tab:blue", "tab:purple", "tab:orange", "tab:brown", "tab:pink"]
FIX_RGBA = [(0.1, 0.6, 0.1), (0.85, 0.1, 0.1), (0.1, 0.3, 0.9), (0.5, 0.2, 0.7), (0.9, 0.5, 0.1)]


def _legs(out: Path, slug: str) -> list[Path]:
    return sorted(d for d in (out / slug).glob("leg[0-9]*") if (d / "leg.json").is_file())


def _track(out: Path, slug: str) -> dict[str, np.ndarray]:
    parts = [np.load(d / "flight.npz") for d in _legs(out, slug)]
    keys = ("t_s", "true_x_m", "true_y_m", "dr_x_m", "dr_y_m")
    if not parts:
        return {k: np.zeros(0) for k in keys}
    return {k: np.concatenate([p[k] for p in parts]) for k in keys}


def _plan_xy(leg_dir: Path) -> np.ndarray | None:
    f = leg_dir / "plan.csv"
    if not f.is_file():
        return None
    from simstack.path import PlannedPath

    return PlannedPath.read(f).xy_m


def write_markdown(result: CampaignResult, path: Path, figure: Path | None) -> Path:
    cfg = result.config
    lines = [f"# Campaign {cfg.name}", "", cfg.description, "",
             f"- scenario: {cfg.scenario.name} (truth: "
             + (f"{len(cfg.truth_files)} current files from `{Path(cfg.truth_files[0]).name}`" if cfg.truth_files
                else f"`{cfg.scenario.current['model']}`") + "), "
             f"start ({cfg.scenario.start_m[0] / 1000:g}, {cfg.scenario.start_m[1] / 1000:g}) km, goal "
             f"({cfg.scenario.goal_m[0] / 1000:g}, {cfg.scenario.goal_m[1] / 1000:g}) km, departure field day "
             f"{cfg.departure_s / DAY_S:g}",
             f"- forecast: {result.forecast}",
             f"- vehicle {cfg.vehicle}, tactics {cfg.tactics}; surfacing every {cfg.surface_every_s / 3600:g} h "
             f"(re-planned strategies); arrival radius {cfg.arrival_radius_m / 1000:g} km; max {cfg.max_s / DAY_S:g} d",
             "", "| strategy | arrived | arrival error (m) | travel time (d) | surfacings | re-plans | distance (km) "
             "| planning (s) | lists (s) | flying (s) | end |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for s in result.strategies:
        lines.append(f"| {s.name} | {'yes' if s.arrived else 'no'} | {s.arrival_error_m:.0f} | {s.travel_time_d:.3f} | "
                     f"{s.surfacings} | {s.replans} | {s.distance_km:.1f} | {s.planning_s:.1f} | {s.listing_s:.1f} | "
                     f"{s.flying_s:.1f} | {s.end_reason} |")
    if figure is not None:
        lines += ["", f"![tracks over the truth's current]({figure.name})"]
    for s in result.strategies:
        lines += ["", f"## {s.name}", "", "| leg | start (d) | leg (h) | forecast | fix to goal (m) | "
                  "m_water_vx, vy (m/s) | mission |", "|---:|---:|---:|---|---:|---|---|"]
        for leg in s.legs:
            lines.append(f"| {leg['leg']} | {leg['start_t_s'] / DAY_S:.3f} | {leg['leg_time_s'] / 3600:.1f} | "
                         f"{leg.get('forecast', '-')} | {leg['fix_to_goal_m']:.0f} | "
                         f"{leg['m_water_vx']:.3f}, {leg['m_water_vy']:.3f} | `{leg['mission']}` |")
    lines += ["", f"Wall time {result.wall_s:.1f} s. Every leg's plan, list, mission files, records (`flight.npz`) "
              f"and events are in `{result.out}/<strategy>/legNN/`.", ""]
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


def write_figure(result: CampaignResult, path: Path) -> Path:
    """Every strategy's true track (and its first plan) over the truth's current at departure, mid depth."""
    from simstack.experiments.figures import Layer, plot_tracks

    cfg, out = result.config, result.out
    sc = cfg.scenario
    layers = []
    pts = [np.array([sc.start_m, sc.goal_m])]
    for i, s in enumerate(result.strategies):
        slug = cfg.strategies[i].slug
        tr = _track(out, slug)
        xy = np.column_stack([tr["true_x_m"], tr["true_y_m"]])
        col = COLOURS[i % len(COLOURS)]
        layers.append(Layer(xy, f"{s.name} (true)", "line", dict(color=col, lw=1.3)))
        for j, d in enumerate(_legs(out, slug)):
            p = _plan_xy(d)
            if p is not None:
                layers.append(Layer(p, f"{s.name}: plans", "line", dict(color=col, lw=0.7, ls=":")))
        pts.append(xy)
    allp = np.concatenate([p for p in pts if len(p)])
    pad = 15_000.0
    extent = (float(np.nanmin(allp[:, 0])) - pad, float(np.nanmax(allp[:, 0])) + pad,
              float(np.nanmin(allp[:, 1])) - pad, float(np.nanmax(allp[:, 1])) + pad)
    from simstack.campaign.loop import truth_factory

    plot_tracks(path, truth_factory(cfg)(), extent=extent, t_field=cfg.departure_s, z_field=50.0, layers=layers,
                title=f"campaign {cfg.name}: true tracks over the truth's current (day {cfg.departure_s / DAY_S:g}, 50 m)",
                unit_scale=1000.0, unit_label="(km)", field_label="truth current speed (m/s)",
                marks=[(sc.start_m[0], sc.start_m[1], "start"), (sc.goal_m[0], sc.goal_m[1], "goal")])
    return path


def _ns(t_s: float) -> int:
    return int(round((EPOCH_S + t_s) * 1e9))


def write_mcap(result: CampaignResult, path: Path) -> Path:
    """One MCAP for the whole campaign: both tracks of every strategy and every leg's plan as GeoJSON."""
    cfg, out = result.config, result.out
    frame = cfg.scenario.origin
    tmp = path.with_suffix(".mcap.tmp")
    with open(tmp, "wb") as f:
        w = ChunkedWriter(f)
        fix_sid = w.register_schema("foxglove.LocationFix", "jsonschema", json.dumps(LOCATION_FIX_SCHEMA).encode())
        geo_sid = w.register_schema("foxglove.GeoJSON", "jsonschema", json.dumps(GEOJSON_SCHEMA).encode())
        msgs: list[tuple[int, int, bytes]] = []
        for i, st in enumerate(cfg.strategies):
            base = f"simstack/campaign/{st.slug}"
            r, g, b = FIX_RGBA[i % len(FIX_RGBA)]
            tr = _track(out, st.slug)
            for which, xk, yk, a in (("true", "true_x_m", "true_y_m", 1.0), ("dr", "dr_x_m", "dr_y_m", 0.5)):
                cid = w.register_channel(f"{base}/fix/{which}", "json", fix_sid)
                lat, lon = frame.to_latlon(tr[xk], tr[yk])
                for t, la, lo in zip(tr["t_s"], np.atleast_1d(lat), np.atleast_1d(lon)):
                    if not (math.isfinite(la) and math.isfinite(lo)):
                        continue
                    ns = _ns(float(t))
                    msgs.append((ns, cid, json.dumps({
                        "timestamp": {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000},
                        "frame_id": which, "latitude": float(la), "longitude": float(lo), "altitude": 0.0,
                        "position_covariance": [0.0] * 9, "position_covariance_type": 0,
                        "color": {"r": r, "g": g, "b": b, "a": a}}).encode()))
            pid = w.register_channel(f"{base}/plan", "json", geo_sid)
            for d in _legs(out, st.slug):
                leg = json.loads((d / "leg.json").read_text(encoding="utf-8"))
                feats = []
                p = _plan_xy(d)
                if p is not None:
                    la, lo = frame.to_latlon(p[:, 0], p[:, 1])
                    feats.append(_feature("LineString", [[float(x), float(y)] for x, y in zip(lo, la)],
                                          {"name": f"leg {leg['leg']} plan", "strategy": st.name}))
                fx, fy = leg["start_fix_m"]
                la, lo = frame.to_latlon(fx, fy)
                feats.append(_feature("Point", [float(lo), float(la)], {"name": f"leg {leg['leg']} fix"}))
                la, lo = frame.to_latlon(*cfg.scenario.goal_m)
                feats.append(_feature("Point", [float(lo), float(la)], {"name": "goal"}))
                msgs.append((_ns(leg["start_t_s"]), pid, json.dumps({"geojson": json.dumps(
                    {"type": "FeatureCollection", "features": feats})}).encode()))
        msgs.sort(key=lambda m: m[0])
        for ns, cid, data in msgs:
            w.add_message(cid, ns, data, ns)
        w.add_metadata("campaign", {"name": cfg.name, "strategies": json.dumps([s.name for s in cfg.strategies])})
        w.add_attachment(0, 0, "campaign.toml", "text/plain", cfg.text.encode())
        w.finish()
    tmp.replace(path)
    return path


def _feature(kind: str, coords, props: dict) -> dict:
    return {"type": "Feature", "geometry": {"type": kind, "coordinates": coords}, "properties": props}
