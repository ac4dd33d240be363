"""A deterministic stand-in glider for exercising telemetry without the flight software.

Tests and the overhead benchmark need a producer whose every value is known in
advance, so that what a listener receives or a log holds can be checked
against what was sent. :func:`synthetic_state` gives the state of cycle ``k``
as a pure function (a glider yo-ing between 5 and 100 m on a straight track
east with a sinusoidal DR error), with every key of the runner's contract;
:func:`fly_synthetic` drives observers with it exactly as
``simstack.glidersim.runner.fly`` does (on_start, on_cycle per cycle,
on_event, on_end), optionally paced to real time x ``speed``.

This is not a glider model: it is a signal generator with glider names.
"""

from __future__ import annotations

import math
import time
from typing import Any, Mapping, Sequence

from ..geo import PAPER_ORIGIN, deg_to_ddmm

#: 2026-01-01 00:00:00 UTC, the synthetic mission's start date
START_EPOCH_S = 1767225600.0


def synthetic_state(k: int, dt_s: float = 4.0, start_epoch_s: float = START_EPOCH_S) -> tuple[float, dict[str, Any]]:
    """(t_s, state) of cycle ``k`` (0-based): pure function of its arguments."""
    t = k * dt_s
    phase = (t / 600.0) % 2.0  # 600 s down, 600 s up
    depth = 5.0 + 95.0 * (phase if phase < 1.0 else 2.0 - phase)
    x_true = 0.38 * t
    y_true = 50.0 * math.sin(t / 3000.0)
    x_dr = 0.34 * t
    y_dr = 0.0
    frame = PAPER_ORIGIN
    lat_t, lon_t = frame.to_latlon(x_true, y_true)
    lat_d, lon_d = frame.to_latlon(x_dr, y_dr)
    leg = int(t // 7200.0)
    behavior = "surface" if k % 900 < 10 else "goto_list"
    state = {
        "m_present_time": start_epoch_s + t,
        "m_lat": deg_to_ddmm(float(lat_d)), "m_lon": deg_to_ddmm(float(lon_d)),
        "m_x_lmc": x_dr, "m_y_lmc": y_dr,
        "m_depth": depth, "m_altitude": -1.0 if depth < 80 else 200.0 - depth, "m_water_depth": 300.0,
        "m_pitch": math.radians(-26.0 if phase < 1.0 else 26.0), "m_roll": 0.01 * math.sin(t),
        "m_heading": math.pi / 2 + 0.02 * math.sin(t / 50.0), "c_heading": math.pi / 2,
        "m_fin": 0.0, "c_fin": 0.0,
        "m_battpos": 0.9 if phase < 1.0 else -0.9, "c_battpos": 0.9 if phase < 1.0 else -0.9,
        "m_de_oil_vol": -260.0 if phase < 1.0 else 260.0, "c_de_oil_vol": -260.0 if phase < 1.0 else 260.0,
        "m_ballast_pumped": -260.0 if phase < 1.0 else 260.0, "m_battery": 15.0 - t * 1e-6, "m_coulomb_amphr_total": t * 1e-5,
        "m_lithium_battery_relative_charge": 100.0 - t * 1e-6,
        "m_water_vx": 0.0, "m_water_vy": 0.0,
        "m_gps_lat": deg_to_ddmm(PAPER_ORIGIN.lat0_deg), "m_gps_lon": deg_to_ddmm(PAPER_ORIGIN.lon0_deg),
        "m_gps_status": 0 if behavior == "surface" else 1,
        "x_dr_state": 2, "x_behavior": behavior, "x_wpt_index": leg,
        "c_wpt_lat": deg_to_ddmm(float(frame.to_latlon(0.0, 2736.0 * (leg + 1))[0])),
        "c_wpt_lon": deg_to_ddmm(float(frame.to_latlon(2736.0 * (leg + 1), 0.0)[1])),
        "c_wpt_x_lmc": 2736.0 * (leg + 1), "c_wpt_y_lmc": 0.0,
        "m_dist_to_wpt": 2736.0 * (leg + 1) - x_dr, "m_speed": 0.34,
        "xs_lat": deg_to_ddmm(float(lat_t)), "xs_lon": deg_to_ddmm(float(lon_t)),
        "xs_x_lmc": x_true, "xs_y_lmc": y_true, "xs_depth": depth,
        "xs_water_vx": 0.04, "xs_water_vy": (50.0 / 3000.0) * math.cos(t / 3000.0), "xs_speed": 0.38,
        "xs_heading": math.pi / 2 + 0.01, "xs_w": (95.0 / 600.0) * (1.0 if phase < 1.0 else -1.0),
        "x_dr_error_m": math.hypot(x_true - x_dr, y_true - y_dr),
    }
    return t, state


def fly_synthetic(
    observers: Sequence[Any],
    n_cycles: int,
    *,
    dt_s: float = 4.0,
    speed: float | None = None,
    cancel: Any = None,
    meta: Mapping[str, Any] | None = None,
    precomputed: Sequence[tuple[float, Mapping[str, Any]]] | None = None,
) -> dict[str, Any]:
    """Drive ``observers`` through ``n_cycles`` synthetic cycles; return a summary.

    ``speed`` None = as fast as possible, else simulation seconds per wall
    second / ``dt_s`` paced (x real time). ``precomputed``: states from
    :func:`synthetic_state` made beforehand, so a benchmark times only the
    observers. Events: ``behavior`` when ``x_behavior`` changes, ``mission_end`` last.
    """
    m = {"mission": "synthetic", "start_epoch_s": START_EPOCH_S, "cycle_s": dt_s, "files": {}}
    m.update(meta or {})
    for o in observers:
        o.on_start(m)
    t0 = time.perf_counter()
    last_beh = None
    k = 0
    cancelled = False
    for k in range(n_cycles):
        if cancel is not None and cancel.is_set():
            cancelled = True
            break
        t_s, state = precomputed[k] if precomputed is not None else synthetic_state(k, dt_s)
        if speed:
            wait = t0 + t_s / speed - time.perf_counter()
            if wait > 0:
                time.sleep(wait)
        for o in observers:
            o.on_cycle(t_s, state)
        if state["x_behavior"] != last_beh:
            last_beh = state["x_behavior"]
            for o in observers:
                o.on_event(t_s, "behavior", {"name": last_beh})
    else:
        k = n_cycles
    t_end = (k if cancelled else n_cycles) * dt_s
    for o in observers:
        o.on_event(t_end, "mission_end", {"reason": "cancelled" if cancelled else "done"})
    summary = {"cycles": k, "wall_s": time.perf_counter() - t0, "mission_hours": t_end / 3600.0,
               "abort": "cancelled" if cancelled else None}
    for o in observers:
        o.on_end(summary)
    return summary


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m simstack.telemetry.synthetic``: fly the synthetic glider with telemetry
    (for tests and benchmarks that need a run in another process)."""
    import argparse

    from .observer import telemetry_observers

    p = argparse.ArgumentParser(prog="python -m simstack.telemetry.synthetic")
    p.add_argument("--glider", default="synthetic")
    p.add_argument("--cycles", type=int, default=1000)
    p.add_argument("--dt", type=float, default=4.0, help="cycle length, s")
    p.add_argument("--speed", type=float, default=None, help="x real time (default: as fast as possible)")
    p.add_argument("--mcap", default=None, help="MCAP path (default: no log)")
    p.add_argument("--no-zenoh", action="store_true")
    p.add_argument("--connect", action="append", default=[])
    p.add_argument("--listen", action="append", default=None)
    p.add_argument("--fix-every", type=float, default=20.0)
    a = p.parse_args(argv)
    with telemetry_observers(
        glider=a.glider, mcap_path=a.mcap or None, zenoh=not a.no_zenoh, connect=a.connect, listen=a.listen,
        fix_every_s=a.fix_every,
    ) as obs:
        print("synthetic: flying", flush=True)
        summary = fly_synthetic(obs, a.cycles, dt_s=a.dt, speed=a.speed)
    import json

    print(json.dumps({"summary": summary, "telemetry": obs.report}), flush=True)
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
