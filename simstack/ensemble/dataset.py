"""The ensemble as an xarray Dataset: per member its inputs and results, plus the summary.

Dimension ``member``. Inputs: ``perturbation_seed``, ``phase_offset_rad``,
``amplitude_factor``, ``delay_s``, ``start_dx_m`` / ``start_dy_m``,
``current_correction``, ``vehicle_<parameter>``. Results (NaN for a member
that failed): ``end_x_m`` / ``end_y_m`` (true position at the final
surfacing, scenario frame), ``end_dr_x_m`` / ``end_dr_y_m`` (what the dead
reckoning believed there), ``dr_error_m``, ``end_t_s``, ``arrival_t_s``
(the dead reckoning reaching the last DR waypoint), ``arrival_x_m`` /
``arrival_y_m`` (the true position then), ``goal_error_m`` /
``arrival_error_m``, ``surfacings``, ``mission_hours``, ``wall_s``, ``cpu_s``;
``error`` (text, empty if the member flew) and ``completed``. The arrival
probability map is ``arrival_probability(y, x)``: the fraction of
completed members whose arrival position falls in each cell. Summary
statistics are the Dataset's attributes (``summary_*``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from simstack.errors import UserError

from .members import RESULT_FIELDS, SharedPlan

_UNITS = {"phase_offset_rad": "rad", "amplitude_factor": "1", "delay_s": "s", "start_dx_m": "m", "start_dy_m": "m",
          "end_x_m": "m", "end_y_m": "m", "end_dr_x_m": "m", "end_dr_y_m": "m", "dr_error_m": "m", "end_t_s": "s",
          "arrival_t_s": "s", "arrival_x_m": "m", "arrival_y_m": "m", "goal_error_m": "m", "arrival_error_m": "m",
          "surfacings": "1", "mission_hours": "h", "wall_s": "s", "cpu_s": "s"}
_LONG = {
    "perturbation_seed": "seed of the member's forecast perturbation (eddy noise)",
    "phase_offset_rad": "jet phase theta of the truth minus the forecast's (eq 14)",
    "amplitude_factor": "meander amplitude B0 of the truth over the forecast's",
    "delay_s": "departure after the planned start",
    "start_dx_m": "true start east of the planned start", "start_dy_m": "true start north of the planned start",
    "current_correction": "u_use_current_correction of the member (1 on, 0 off)",
    "end_x_m": "true position east at the final surfacing (scenario frame)",
    "end_y_m": "true position north at the final surfacing (scenario frame)",
    "end_dr_x_m": "dead-reckoned position east at the final surfacing",
    "end_dr_y_m": "dead-reckoned position north at the final surfacing",
    "dr_error_m": "distance between dead-reckoned and true position at the final surfacing",
    "end_t_s": "time of the final surfacing since the member's departure",
    "arrival_t_s": "time the dead reckoning reached the last DR waypoint, since departure",
    "arrival_x_m": "true position east when the dead reckoning reached the last DR waypoint",
    "arrival_y_m": "true position north when the dead reckoning reached the last DR waypoint",
    "goal_error_m": "distance from the goal at the final surfacing",
    "arrival_error_m": "distance from the goal when the dead reckoning reached the last DR waypoint",
    "surfacings": "surfacings during the mission", "mission_hours": "mission time flown",
    "wall_s": "wall-clock time the member took on its worker",
    "cpu_s": "CPU time the member took on its worker (process time)",
}


def build_dataset(records: Sequence[dict[str, Any]], shared: SharedPlan, *, spec_text: str = "",
                  arrival_radius_m: float = 5000.0, grid_cells: int | None = None, attrs: dict[str, Any] | None = None):
    """``records`` ({"inputs", "result"} per member, in member order) -> ``xarray.Dataset``."""
    import xarray as xr

    ins = [r["inputs"] for r in records]
    res = [r["result"] for r in records]
    member = np.array([int(i["member"]) for i in ins], dtype=np.int64)
    data: dict[str, Any] = {}

    def num(vals: list[Any], dtype=float) -> np.ndarray:
        return np.array([math.nan if v is None else v for v in vals], dtype=dtype)

    data["perturbation_seed"] = ("member", np.array([int(i["perturbation_seed"]) for i in ins], dtype=np.int64))
    for k in ("phase_offset_rad", "amplitude_factor", "delay_s", "start_dx_m", "start_dy_m"):
        data[k] = ("member", num([i[k] for i in ins]))
    data["current_correction"] = ("member", np.array([int(bool(i["current_correction"])) for i in ins], dtype=np.int8))
    vkeys = sorted({k for i in ins for k in i.get("vehicle", {})})
    for k in vkeys:
        data[f"vehicle_{k}"] = ("member", num([i.get("vehicle", {}).get(k) for i in ins]))
    for k in RESULT_FIELDS:
        data[k] = ("member", num([r.get(k) for r in res]))
    errors = [r.get("error") or "" for r in res]
    data["error"] = ("member", np.array(errors, dtype=object))
    ok = np.array([e == "" for e in errors], dtype=bool)
    data["completed"] = ("member", ok.astype(np.int8))

    summary = summarise(data, ok, shared, arrival_radius_m)
    if grid_cells is None:  # about 2 sqrt(n) cells a side: a few members per occupied cell, 10 to 40 cells
        grid_cells = int(np.clip(round(2.0 * math.sqrt(max(int(ok.sum()), 1))), 10, 40))
    xc, yc, prob = arrival_map(num([r.get("arrival_x_m") for r in res])[ok], num([r.get("arrival_y_m") for r in res])[ok],
                               shared.goal_xy, arrival_radius_m, grid_cells)
    ds = xr.Dataset(data, coords={"member": member, "x": ("x", xc), "y": ("y", yc)})
    ds["arrival_probability"] = (("y", "x"), prob)
    ds["arrival_probability"].attrs.update(
        units="1", long_name="fraction of completed members whose arrival position falls in the cell")
    ds["x"].attrs.update(units="m", long_name="cell centre east (scenario frame)")
    ds["y"].attrs.update(units="m", long_name="cell centre north (scenario frame)")
    for k, v in _UNITS.items():
        if k in ds:
            ds[k].attrs["units"] = v
    for k, v in _LONG.items():
        if k in ds:
            ds[k].attrs["long_name"] = v
    for k in vkeys:
        ds[f"vehicle_{k}"].attrs["long_name"] = f"vehicle parameter {k} of the member ({shared.preset} preset)"
    ds["error"].attrs["long_name"] = "why the member failed (empty: it flew)"
    ds.attrs.update({
        "title": f"simstack ensemble {shared.name}", "simulator": shared.simulator, "preset": shared.preset,
        "goal_x_m": float(shared.goal_xy[0]), "goal_y_m": float(shared.goal_xy[1]),
        "start_x_m": float(shared.xy_dr[0, 0]), "start_y_m": float(shared.xy_dr[0, 1]),
        "planned_travel_time_s": shared.travel_time_s, "planned_start_field_time_s": shared.start_time_s,
        "origin_lat_deg": shared.origin_lat, "origin_lon_deg": shared.origin_lon,
        "arrival_radius_m": float(arrival_radius_m), "dr_list_legs": int(len(shared.xy_dr) - 1),
        "forecast_phase_sd_rad": shared.forecast.phase_sd_rad, "forecast_amplitude_sd": shared.forecast.amplitude_sd,
        "forecast_noise_mps": shared.forecast.noise_mps, "spec": spec_text,
        **{f"summary_{k}": v for k, v in summary.items()}, **(attrs or {}),
    })
    return ds


def summarise(data: dict[str, Any], ok: np.ndarray, shared: SharedPlan, radius_m: float) -> dict[str, float]:
    """Counts, means, spreads and the arrival probability of the completed members."""
    def col(k: str) -> np.ndarray:
        return np.asarray(data[k][1], dtype=float)[ok]

    ex, ey = col("end_x_m"), col("end_y_m")
    n_ok = int(ok.sum())
    out: dict[str, float] = {"members": int(len(ok)), "completed": n_ok, "failed": int(len(ok) - n_ok)}
    if n_ok == 0:
        return out
    ae = col("arrival_error_m")
    arrived = np.isfinite(ae) & (ae <= radius_m)
    out.update({
        "end_x_mean_m": float(np.mean(ex)), "end_y_mean_m": float(np.mean(ey)),
        "end_spread_m": end_spread(ex, ey),
        "goal_error_mean_m": float(np.mean(col("goal_error_m"))),
        "goal_error_p90_m": float(np.percentile(col("goal_error_m"), 90)),
        "dr_error_mean_m": float(np.mean(col("dr_error_m"))),
        "arrival_probability": float(np.mean(arrived)),
        "reached_last_waypoint": float(np.mean(np.isfinite(col("arrival_t_s")))),
        "glider_hours": float(np.sum(col("mission_hours"))),
    })
    at = col("arrival_t_s")
    at = at[np.isfinite(at)]
    if len(at):
        out.update({"arrival_t_median_s": float(np.median(at)), "arrival_t_p10_s": float(np.percentile(at, 10)),
                    "arrival_t_p90_s": float(np.percentile(at, 90)),
                    "arrival_delay_median_min": float((np.median(at) - shared.travel_time_s) / 60.0)})
    return out


def end_spread(x: np.ndarray, y: np.ndarray) -> float:
    """rms distance of the end positions from their mean (m): the ensemble's spread."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if len(x) == 0:
        return math.nan
    return float(np.sqrt(np.mean((x - x.mean()) ** 2 + (y - y.mean()) ** 2)))


def arrival_map(x: np.ndarray, y: np.ndarray, goal_xy: np.ndarray, radius_m: float,
                cells: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cell centres and the fraction of members per cell, on a square about the goal and the members."""
    fin = np.isfinite(x) & np.isfinite(y)
    x, y = x[fin], y[fin]
    half = 2.0 * radius_m
    if len(x):
        half = max(half, 1.1 * float(np.max(np.abs(np.concatenate([x - goal_xy[0], y - goal_xy[1]])))))
    xe = np.linspace(goal_xy[0] - half, goal_xy[0] + half, cells + 1)
    ye = np.linspace(goal_xy[1] - half, goal_xy[1] + half, cells + 1)
    h, _, _ = np.histogram2d(y, x, bins=[ye, xe])
    prob = h / max(len(x), 1)
    return 0.5 * (xe[1:] + xe[:-1]), 0.5 * (ye[1:] + ye[:-1]), prob


def write_dataset(ds, path: str | Path) -> Path:
    """NetCDF (``.nc``) or Zarr (``.zarr``, needs the zarr package); returns the path written."""
    path = Path(path)
    if path.suffix == ".zarr":
        try:
            import zarr  # noqa: F401
        except ImportError:
            raise UserError(f"{path}: writing Zarr needs the zarr package (pip install zarr); "
                            "or write NetCDF (--format netcdf)") from None
        ds.to_zarr(path, mode="w")
        return path
    # made in memory, then written whole (temp file, fsync, rename): a full disk is named with the OS's reason
    # (the NetCDF library writing a file itself says only "HDF error") and never leaves half a Dataset
    from simstack.outfiles import atomic_write_bytes

    return atomic_write_bytes(path, bytes(ds.to_netcdf(engine="netcdf4")))
