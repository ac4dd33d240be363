"""A synthetic run for the Dinkum writer tests (imported by test_dbd_writer / test_dba_writer): per-cycle states as the runner hands them to observers.

Closed-form yo (4.5 s cycles, 3..40 m), a glider moving north-east in DDMM.mmm,
GPS fixes only at the surface (NaN before), integer enums, a string
``x_behavior``, the truth ``xs_...`` beside the glider's view, and every other
sensor of the table at its default -- so the files hold new, same and
not-updated values of every byte size.
"""

from __future__ import annotations

import math

import numpy as np

from simstack.control.sensors import SENSORS
from simstack.cycle_schema import truth_dinkum_sensors
from simstack.geo import LocalFrame, deg_to_ddmm

T0 = 1566395739.0  # comet's first fix in segment 154 (2019-08-21 13:55:39 UTC)
LAT0, LON0 = 54.31612, 7.40984


def synthetic_states(n: int = 400, dt: float = 4.5, surface_every: int = 150) -> tuple[list[dict], list[tuple]]:
    """(states, events): ``states[i]`` is the state of cycle i; events are (cycle_index, kind)."""
    frame = LocalFrame(LAT0, LON0)
    states: list[dict] = []
    events: list[tuple[int, str]] = []
    rng = np.random.default_rng(7)
    for i in range(n):
        t = T0 + dt * i + rng.uniform(-0.05, 0.05)
        phase = i % surface_every
        at_surface = phase < 10
        fix = at_surface and phase > 3  # the GPS needs a few cycles for its first fix
        if phase == 0 and i > 0:
            events.append((i, "surfacing"))
        if phase == 10:
            events.append((i, "dive"))
        k = (phase - 10) % 60
        depth = 0.0 if at_surface else (3.0 + 37.0 * (k / 30.0 if k < 30 else (60 - k) / 30.0))
        x, y = 0.25 * dt * i, 0.15 * dt * i
        lat, lon = frame.to_latlon(x + 5.0 * math.sin(i / 20), y)
        tlat, tlon = frame.to_latlon(x, y)
        s: dict = {n: d.default for n, d in SENSORS.items()}
        s.update({n: 0.0 for n, _, _, _ in truth_dinkum_sensors()})  # the truth the files carry beside them
        s.update(
            m_present_time=t,
            m_present_secs_into_mission=round(t - T0),
            m_depth=depth,
            m_pressure=depth / 10.0,
            m_pitch=math.radians(-26.0 if k < 30 else 25.0) if not at_surface else 0.0,
            m_heading=(0.3 * i) % (2 * math.pi),
            c_heading=1.2,
            m_battpos=0.42 if k < 30 else 0.40,
            m_ballast_pumped=-230.0 if k < 30 else 230.0,
            m_lat=float(deg_to_ddmm(lat)),
            m_lon=float(deg_to_ddmm(lon)),
            m_x_lmc=x,
            m_y_lmc=y,
            m_gps_lat=float(deg_to_ddmm(tlat)) if fix else (states[-1]["m_gps_lat"] if states else math.nan),
            m_gps_lon=float(deg_to_ddmm(tlon)) if fix else (states[-1]["m_gps_lon"] if states else math.nan),
            m_gps_status=0 if fix else 1,
            m_altitude=-1.0 if depth < 20 else 45.0 - depth,
            x_dr_state=3 if at_surface else 1,
            x_behavior="surface" if at_surface else "yo",
            x_wpt_index=i // 200,
            m_tot_num_inflections=i // 30,
            m_cycle_number=i,
            c_gps_on=at_surface,
            xs_present_time=t,
            xs_lat=float(deg_to_ddmm(tlat)),
            xs_lon=float(deg_to_ddmm(tlon)),
            xs_x_lmc=x,
            xs_y_lmc=y,
            xs_depth=depth + 0.01,
            xs_water_vx=0.1,
            xs_water_vy=-0.05 * math.cos(i / 50),
            xs_speed=0.3,
            x_dr_error_m=5.0 * abs(math.sin(i / 20)),
        )
        # the runner may hand over numpy scalars and None for "no value yet"
        s["m_water_vx"] = np.float64(0.02 * (i // 150))
        s["c_wpt_lat"] = None if i < 5 else 5433.5
        states.append(s)
    return states, events


def drive(observer, states, events, meta=None) -> None:
    """Feed a run to an observer the way the runner does."""
    observer.on_start(meta or {"mission_name": "nsb3.mi", "glider": "comet_sim"})
    ev = {}
    for i, kind in events:
        ev.setdefault(i, []).append(kind)
    for i, s in enumerate(states):
        for kind in ev.get(i, []):
            observer.on_event(s["m_present_time"] - T0, kind, {})
        observer.on_cycle(s["m_present_time"] - T0, s)
    observer.on_end({})


def expected_arrays(states) -> dict[str, np.ndarray]:
    """Per-cycle arrays of every numeric key, NaN where the state holds None."""
    out: dict[str, list] = {}
    for s in states:
        for k, v in s.items():
            if isinstance(v, str):
                continue
            out.setdefault(k, []).append(math.nan if v is None else float(v))
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def test_synthetic_run_is_what_the_writer_tests_assume():
    states, events = synthetic_states()
    assert [k for _, k in events][:2] == ["dive", "surfacing"]
    a = expected_arrays(states)
    assert np.isnan(a["m_gps_lat"][0]) and np.isfinite(a["m_gps_lat"][-1])
    assert set(SENSORS) - {"x_behavior"} <= set(a)
