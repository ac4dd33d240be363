"""Does the Glider Simulator fly like comet? Fitted on one mission, checked on another.

comet flew two missions whose logs we have: ``nsb3`` (2019-222, a straight
yo transect) and ``spiral`` (2019-218, the same yo with the fin held at
0.2 rad, so it circles). Every number of comet's vehicle that was fitted on
data was fitted on nsb3 (or on an older, third trim data set) -- listed in
ONE table (:data:`FITTED`, printed first) with the data it came from; the
nsb3 table then only shows that the fit holds (a calibration, not a check).
The spiral table is the claim: the same vehicle, nothing refitted, flown
through the spiral mission from where and when comet started it, over the
water depth comet's altimeter measured on that track and in the water
density comet's CTD measured there, through the same statistics.

Each flight starts at the first GPS fix of the record's first ``.dbd``
file; comet's ``.dbd`` files (read with ``dbdreader``, nothing converted by
hand) and the simulator's own ``.dbd`` files (written by ``simstack.dinkum``,
read back the same way) go through the same statistics
(``simstack.dinkum.profile_stats``): medians, 10-90 % ranges and the
relative difference.

    python benchmarks/fidelity_comet.py                   # fit table, nsb3 (calibration), spiral (validation)
    python benchmarks/fidelity_comet.py --record spiral   # the held-out mission only
    python benchmarks/fidelity_comet.py --real-only       # comet's columns only
    python benchmarks/fidelity_comet.py --fit-latency     # re-fit the command latency on nsb3 (27 flights)
    python benchmarks/fidelity_comet.py --fit-mass-drag   # re-fit mass and Cd0 on nsb3 (full simulator)

The tables are also written to ``--out`` (default ``logs/fidelity_comet.txt``).
Needs ``dbdreader`` and ``gsw`` (test extra).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from simstack.dinkum.profile_stats import (  # noqa: E402
    ProfileStats, compare_stats, format_table, profile_stats, stats_from_arrays)

COMET_LOGS = REPO / "data" / "comet" / "from-glider"
COMET_CAC = REPO / "data" / "comet" / "cac"
#: comet's nsb3 .dbd files (segments 154-156 of mission 2 on day 222, 2019): the fitting data.
COMET_PATTERN = "comet-2019-222-02-15*.dbd"
MISSION = REPO / "missions" / "comet" / "missions" / "nsb3.mi"
#: comet's spiral .dbd file (segment 34 of mission 0 on day 218, 2019; mission SPIRAL.MI): held out.
SPIRAL_PATTERN = "comet-2019-218-00-034.dbd"
SPIRAL_MISSION = REPO / "missions" / "comet" / "spiral" / "missions" / "spiral.mi"
#: spiral.mi as today's mission parser accepts it (see its header): flown only while spiral.mi is refused.
SPIRAL_MISSION_FLOWN = REPO / "missions" / "comet" / "spiral" / "missions" / "spiral_simstack.mi"

SENSORS = ("m_depth", "m_pitch", "m_battpos", "m_ballast_pumped", "x_inflecting")


@dataclass(frozen=True)
class RealRecord:
    """comet's logged stretch: arrays on the m_depth time base, and where/when it started."""

    t_s: np.ndarray
    arrays: dict[str, np.ndarray]
    cycle_t_s: np.ndarray
    start_time_s: float
    start_lat_deg: float
    start_lon_deg: float
    #: valid altimeter water depth (m) and where (decimal degrees) it was measured
    water_depth_m: np.ndarray
    water_depth_lat_deg: np.ndarray
    water_depth_lon_deg: np.ndarray
    files: tuple[str, ...]


def _dbdreader():
    try:
        import dbdreader
    except ImportError as e:  # pragma: no cover - the test extra has it
        raise SystemExit("fidelity_comet: needs the 'dbdreader' package (pip install dbdreader)") from e
    return dbdreader


def read_profile(files: list[str], cache_dir: Path) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The yo sensors of a set of .dbd files, on the m_depth time base, and every cycle's time.

    The one reading path for comet's logs and for the simulator's: both
    columns of the table go through dbdreader and :func:`profile_stats` alike.
    """
    dbdreader = _dbdreader()
    m = dbdreader.MultiDBD(filenames=list(files), cacheDir=str(cache_dir))
    t, *vals = m.get_sync(*SENSORS)
    cycle_t, _ = m.get("m_present_time")
    m.close()
    return {"m_present_time": t, **dict(zip(SENSORS, vals))}, cycle_t


def stats_of(arrays: dict[str, np.ndarray], cycle_t: np.ndarray) -> ProfileStats:
    a = arrays
    return profile_stats(
        a["m_present_time"], a["m_depth"], a["m_pitch"], a["m_battpos"], a["m_ballast_pumped"],
        inflecting=a["x_inflecting"], cycle_t_s=cycle_t,
    )


def load_comet(pattern: str = COMET_PATTERN) -> RealRecord:
    """Read comet's .dbd files with dbdreader (lat/lon converted to decimal degrees by dbdreader)."""
    dbdreader = _dbdreader()
    files = sorted(str(p) for p in COMET_LOGS.glob(pattern))
    if not files:
        raise SystemExit(f"fidelity_comet: no comet logs match {COMET_LOGS / pattern}")
    arrays, cycle_t = read_profile(files, COMET_CAC)
    t = arrays["m_present_time"]
    m = dbdreader.MultiDBD(filenames=files, cacheDir=str(COMET_CAC))
    (t_lat, gps_lat), (t_lon, gps_lon) = m.get("m_gps_lat", "m_gps_lon")
    if len(t_lat) == 0:
        raise SystemExit("fidelity_comet: comet's logs hold no GPS fix to start from")
    start_time = float(t_lat[0])
    wd_t, wd = m.get("m_water_depth")
    ok = np.isfinite(wd) & (wd > 1.0)
    wd_t, wd = wd_t[ok], wd[ok]
    # where each water-depth reading was taken: the glider's own position estimate at that time
    (lt, lat), (lnt, lon) = m.get("m_lat", "m_lon")
    wd_lat = np.interp(wd_t, lt, lat)
    wd_lon = np.interp(wd_t, lnt, lon)
    m.close()
    return RealRecord(
        t_s=t,
        arrays=arrays,
        cycle_t_s=cycle_t,
        start_time_s=start_time,
        start_lat_deg=float(gps_lat[0]),
        start_lon_deg=float(gps_lon[0]),
        water_depth_m=wd,
        water_depth_lat_deg=wd_lat,
        water_depth_lon_deg=wd_lon,
        files=tuple(Path(f).name for f in files),
    )


def real_stats(rec: RealRecord) -> ProfileStats:
    return stats_of(rec.arrays, rec.cycle_t_s)


def water_depth_function(rec: RealRecord, frame):
    """water_depth(x_m, y_m): comet's altimeter depth at the nearest point of its track (LMC of ``frame``).

    The simulated glider does not follow comet's track exactly (no tidal
    current in the simulation), so the nearest measured point is the
    honest guess; beyond the track the nearest edge value holds.
    """
    from scipy.spatial import cKDTree

    x, y = frame.to_xy(rec.water_depth_lat_deg, rec.water_depth_lon_deg)
    tree = cKDTree(np.column_stack([x, y]))
    depth = np.asarray(rec.water_depth_m, dtype=float)

    def water_depth(x_m: float, y_m: float) -> float:
        _, i = tree.query([float(x_m), float(y_m)])
        return float(depth[i])

    return water_depth


def comet_cycle_overrun_s(rec: RealRecord, mission) -> float:
    """How long comet's computer ran past ``u_cycle_time`` each cycle: its median cycle minus the mission's setting.

    An input of the run like the start position, measured on comet's own
    logs (4.47 s cycles for u_cycle_time 4 s): the table's cycle time then
    tells whether the runner applies it, and the timing rows compare like with like.
    """
    from simstack.control.sensors import SENSORS

    setting = mission.sensors.get("u_cycle_time")
    u = float(setting.value) if setting is not None else float(SENSORS["u_cycle_time"].default)
    cyc = np.diff(np.sort(rec.cycle_t_s))
    return max(0.0, float(np.median(cyc[(cyc > 0) & (cyc < 60)])) - u)


def comet_pump_log_delay_s(files: tuple[str, ...] | list[str]) -> tuple[float, float, float]:
    """Seconds from the reading that decided an inflection to comet's LOGGED pump moving: (all, top, bottom).

    At each flip of c_ballast_pumped the logged pump position has already
    moved ``d`` cc by the first logged cycle of the new command, at the speed
    ``r`` (cc/s) it keeps over the next cycle: read at the row's time stamp, it
    started ``d / r`` before it. Counted from the previous cycle's reading (the
    one below c_target_depth or d_target_altitude). comet: 4.3 s at the top,
    3.5 s at the bottom, 3.88 s median. This is a lower bound of the command
    latency, not the latency: :func:`pump_lag_study` shows the glider's
    vertical motion answering 4-5 s after this logged pump position.
    """
    (tc, c), (tm, mb) = _comet_series(files, "c_ballast_pumped", "m_ballast_pumped")
    top, bottom = [], []
    for j in range(1, len(c)):
        if c[j] == 0.0 or np.sign(c[j]) == np.sign(c[j - 1]):
            continue
        i = int(np.searchsorted(tm, tc[j]))
        if i < 1 or i + 1 >= len(tm) or tm[i] != tc[j]:
            continue  # no pump reading in the flip's own cycle
        moved = abs(mb[i] - mb[i - 1])
        rate = abs(mb[i + 1] - mb[i]) / (tm[i + 1] - tm[i])
        if moved <= 0.0 or rate <= 0.0:
            continue
        (top if c[j] < 0 else bottom).append(tc[j] - moved / rate - tm[i - 1])
    if not top or not bottom:
        raise SystemExit("fidelity_comet: no inflection in comet's logs to measure its pump delay on")
    return float(np.median(top + bottom)), float(np.median(top)), float(np.median(bottom))


def _paths(files) -> list[str]:
    return [str(COMET_LOGS / f) if not Path(f).is_absolute() else str(f) for f in files]


def _comet_series(files, *sensors: str, science: bool = False) -> list[tuple[np.ndarray, np.ndarray]]:
    """(time, value) of each sensor in comet's .dbd files (and their .ebd science files if ``science``)."""
    dbdreader = _dbdreader()
    paths = _paths(files)
    if science:
        paths += [f.replace(".dbd", ".ebd") for f in paths]
    m = dbdreader.MultiDBD(filenames=paths, cacheDir=str(COMET_CAC))
    try:
        return list(m.get(*sensors)) if len(sensors) > 1 else [m.get(*sensors)]
    finally:
        m.close()


#: the CTD clock lags tried (s)
CTD_LAGS_S = np.arange(0.0, 4.01, 0.1)


def ctd_clock_lag_s(files, lags_s=CTD_LAGS_S) -> float:
    """How late comet's CTD time stamps its pressure against the flight computer's m_pressure (s).

    The science computer's clock and sampling lag the flight computer's: the
    lag that best lines up sci_water_pressure (1 Hz) with m_pressure (rms).
    comet 2019-222: 1.6 s.
    """
    (tq, q), (tp, p) = _comet_series(files, "sci_water_pressure", "m_pressure", science=True)
    return _best_lag(tq, q, tp, p, lags_s)


def _best_lag(tq, q, tp, p, lags_s) -> float:
    """The lag (s) of the series (tq, q) that lines it up best (rms) with (tp, p)."""
    ok = (tp > tq[0] + 10) & (tp < tq[-1] - 10)
    tp, p = tp[ok], p[ok]
    rms = []
    for lag in lags_s:
        d = p - np.interp(tp + lag, tq, q)
        rms.append(np.sqrt(np.mean((d - np.median(d)) ** 2)))
    return float(lags_s[int(np.argmin(rms))])


def pump_lag_study(files, lags_s=(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0), turn: str = "bottom", dt_s: float = 0.5):
    """rms (m/s) of comet's vertical speed through its turns against the dynamic flight model fed its own
    logged pitch and pump, the pump delayed by each of ``lags_s``: [(lag, rms)].

    An independent look at when comet's buoyancy really changes: the
    reference implementation of Merckelbach et al.'s dynamic model
    (``gliderflight.DynamicGliderModel``, comet's hull and its published
    added masses) integrates the logged m_pitch and m_ballast_pumped, and is
    compared with dh/dt of the 1 Hz CTD pressure (clock lag corrected,
    :func:`ctd_clock_lag_s`) from 10 s before to 30 s after each command flip
    at the bottom (default; the top turns also carry comet's faster last 3 m
    of climb); ``dt_s``: the model's integration step. comet 2019-222: the
    rms falls from 0.0222 m/s (lag 0) to 0.0194 m/s at 4 s and rises again
    (0.0200 at 6 s); away from the turns it is ~0.017 m/s.
    """
    import gliderflight

    from drivers.vehicle import comet

    (tq, q), (tb, mb), (tpi, pit), (tc, c), (tp, p) = _comet_series(
        files, "sci_water_pressure", "m_ballast_pumped", "m_pitch", "c_ballast_pumped", "m_pressure", science=True)
    tq = tq - _best_lag(tq, q, tp, p, CTD_LAGS_S)  # ctd_clock_lag_s on the series read here
    tq, i = np.unique(tq, return_index=True)
    q = q[i]
    flip = np.flatnonzero(np.sign(c[1:]) != np.sign(c[:-1])) + 1
    flips = tc[flip][(c[flip] > 0) if turn == "bottom" else (c[flip] < 0)]
    v = comet()
    out = []
    for lag in lags_s:
        ok = (tq > max(tb[0] + lag, tpi[0])) & (tq < min(tb[-1] + lag, tpi[-1]))
        t, pr = tq[ok], q[ok]
        dm = gliderflight.DynamicGliderModel(dt=dt_s, k1=v.added_mass_k1, k2=v.added_mass_k2, rho0=1025.0)
        dm.define(mg=v.mass_kg, Vg=v.volume_m3, eps=v.compressibility_per_pa, Cd0=v.cd0, ah=v.ah)
        data = dict(time=t, pressure=pr, pitch=np.interp(t, tpi, pit),
                    buoyancy_change=np.interp(t - lag, tb, mb), density=np.full_like(t, 1025.0))
        w_model = dm.solve(data).w
        w_meas = np.convolve(data["dhdt"], np.ones(5) / 5, mode="same")  # 5 s mean: the CTD's 1 cm steps
        near = np.zeros(len(t), bool)
        for t0 in flips:
            near |= (t > t0 - 10.0) & (t < t0 + 30.0)
        out.append((float(lag), float(np.sqrt(np.mean((w_meas - w_model)[near] ** 2)))))
    return out


def fit_command_latency(rec: RealRecord, overrun_s: float, grid_s=np.arange(3.5, 10.01, 0.25),
                        flight_model: str | None = None):
    """The command latency (s) whose simulated median dive and climb inflection depths are comet's.

    Least squares of the two relative differences over ``grid_s`` (each a
    full 5.8 h flight); returns (best, [(latency, dive rel, climb rel, time
    between inflections rel)]). One parameter for two rows, on nsb3 only; the
    third row and :func:`pump_lag_study` are consistency checks on the same
    record, the held-out check is the spiral table.
    """
    real = real_stats(rec)
    rows = []
    for lat in grid_s:
        arrays, _, _, _ = fly_sim(rec, cycle_overrun_s=overrun_s, command_latency_s=float(lat),
                                  flight_model=flight_model or FLIGHT_MODEL)
        got = {r.name: r.rel_diff for r in compare_stats(stats_from_arrays(arrays), real)}
        rows.append((float(lat), got["dive_inflection_depth_m"], got["climb_inflection_depth_m"],
                     got["inflection_interval_s"]))
    best = min(rows, key=lambda r: r[1] ** 2 + r[2] ** 2)
    return best[0], rows


def fit_mass_drag(rec: RealRecord, overrun_s: float | None, density_kg_m3: float = 1025.0,
                  flight_model: str | None = None, tol_rel: float = 0.002, max_iter: int = 6):
    """Mass (kg) and Cd0 whose simulated median dive and climb vertical speeds are comet's, on ``rec``.

    Two numbers for two rows, solved by Newton's method with a finite-difference
    Jacobian, each evaluation a full flight of the record with the full
    simulator (flight software, latency, dynamic model), starting from the
    preset. Returns (mass_kg, cd0, [(mass, cd0, dive rel, climb rel)]). Run on
    nsb3 only: the spiral is never fitted on.
    """
    from drivers.vehicle import comet

    real = real_stats(rec)
    target = np.array([np.median(real.dive_w_m_s), np.median(real.climb_w_m_s)])

    def speeds(m: float, cd: float) -> np.ndarray:
        arrays, _, _, _ = fly_sim(rec, cycle_overrun_s=overrun_s, flight_model=flight_model or FLIGHT_MODEL,
                                  density_kg_m3=density_kg_m3, vehicle_changes=dict(mass_kg=m, cd0=cd))
        st = stats_from_arrays(arrays)
        return np.array([np.median(st.dive_w_m_s), np.median(st.climb_w_m_s)])

    v = comet()
    x = np.array([v.mass_kg, v.cd0])
    steps = np.array([0.01, 0.005])
    trace = []
    for _ in range(max_iter):
        f = speeds(*x) - target
        trace.append((float(x[0]), float(x[1]), *(f / np.abs(target))))
        if np.all(np.abs(f / target) < tol_rel):
            break
        J = np.column_stack([(speeds(*(x + np.eye(2)[k] * steps[k])) - target - f) / steps[k] for k in range(2)])
        x = x - np.linalg.solve(J, f)
    return float(x[0]), float(x[1]), trace


#: The flight model the table is flown with: inflections are transients, and the dynamic model's
#: inertia carries the glider through them as comet's does (the steady one turns 0.6 m deeper at
#: the top and 0.9 m shallower at the bottom); ``--flight-model steady`` for the faster default.
FLIGHT_MODEL = "dynamic"


def fly_sim(rec: RealRecord, *, hours: float | None = None, dbd_dir: Path | None = None,
            cycle_overrun_s: float | None = None, command_latency_s: float | None = None,
            flight_model: str = FLIGHT_MODEL, mission_path: Path = MISSION, density_kg_m3: float = 1025.0,
            vehicle_changes: dict | None = None):
    """Fly a comet mission from the record's start in its water depth; returns (arrays, summary, wall_s, dbd files).

    With ``dbd_dir`` the run is also logged there as .dbd files (a
    :class:`simstack.dinkum.observer.DinkumLogger`), which is what the table reads.
    ``cycle_overrun_s``, ``command_latency_s``: passed to the runner (None: comet's preset's);
    ``flight_model``: comet's hull flown with the "dynamic" (default) or "steady" model;
    ``mission_path``: nsb3.mi (default) or the spiral; ``density_kg_m3``: the sea water's;
    ``vehicle_changes``: comet's preset with these fields changed (e.g. a refitted mass).
    """
    from drivers.environment import Environment
    from drivers.state import StartState
    from drivers.vehicle import comet
    from simstack.control.mission_file import load_mission
    from simstack.geo import LocalFrame
    from simstack.glidersim.runner import fly
    from simstack.ocean import UniformCurrent

    frame = LocalFrame(rec.start_lat_deg, rec.start_lon_deg)
    env = Environment(
        field=UniformCurrent(0.0, 0.0), frame=frame, field_t0_s=0.0, water_depth_m=water_depth_function(rec, frame),
        density_kg_m3=density_kg_m3,
    )
    # the LMC origin is comet's first fix, so the glider starts at (0, 0), at the surface
    start = StartState(time_s=rec.start_time_s, x_m=0.0, y_m=0.0, depth_m=0.0)
    mission = load_mission(mission_path)
    duration = float(rec.t_s[-1] - rec.start_time_s) if hours is None else hours * 3600.0
    observers = []
    if dbd_dir is not None:
        from simstack.dinkum.observer import DinkumLogger

        observers.append(DinkumLogger(dbd_dir=dbd_dir, glider="comet_sim"))
    t0 = time.perf_counter()
    vehicle = comet().with_(flight_model=flight_model, **(vehicle_changes or {}))
    result = fly(mission, vehicle=vehicle, environment=env, start=start,
                 max_mission_s=duration, observers=observers,
                 cycle_overrun_s=cycle_overrun_s, command_latency_s=command_latency_s)
    wall = time.perf_counter() - t0
    if result.observer_errors:
        raise SystemExit(f"fidelity_comet: the dbd logger failed: {result.observer_errors}")
    files = [str(w.path) for w in observers[0].written] if observers else []
    return result.arrays, result.summary(), wall, files


def ctd_density_kg_m3(rec: RealRecord, depth_range_m: tuple[float, float] = (5.0, 38.0)) -> float:
    """Median in-situ sea water density (kg/m^3) comet's CTD measured between 5 and 38 m (TEOS-10, ``gsw``).

    An input of a flight like its start and water depth -- the water, not the
    vehicle: buoyancy is rho V_g - m_g, so 1 kg/m^3 denser water lifts comet
    by 72 g. From sci_water_cond (S/m), sci_water_temp (deg C) and
    sci_water_pressure (bar) of the record's .ebd files. comet: nsb3
    1024.02, spiral 1024.89 kg/m^3.
    """
    import gsw

    (tc, c), (tt, temp), (tp, p_bar) = _comet_series(rec.files, "sci_water_cond", "sci_water_temp",
                                                     "sci_water_pressure", science=True)
    temp = np.interp(tc, tt, temp)
    p_dbar = 10.0 * np.interp(tc, tp, p_bar)
    ok = (c > 0.5) & (p_dbar > depth_range_m[0]) & (p_dbar < depth_range_m[1])
    if not ok.any():
        raise SystemExit(f"fidelity_comet: no CTD data between {depth_range_m} m in {rec.files}")
    sp = gsw.SP_from_C(10.0 * c[ok], temp[ok], p_dbar[ok])
    sa = gsw.SA_from_SP(sp, p_dbar[ok], rec.start_lon_deg, rec.start_lat_deg)
    ct = gsw.CT_from_t(sa, temp[ok], p_dbar[ok])
    return float(np.median(gsw.rho(sa, ct, p_dbar[ok])))


@dataclass(frozen=True)
class FitRow:
    """One fitted number of comet's vehicle: its value (read from the preset), and what it was fitted on."""

    name: str
    value: str
    fitted_on: str
    how: str


def fitted_numbers() -> list[FitRow]:
    """Every number of comet's vehicle that was fitted on data, with that data (values from ``comet()``).

    Nothing here was fitted on the spiral record (2019-218): the nsb3 record
    (2019-222) or an older trim data set (2019-203), or published.
    """
    import math

    from drivers.vehicle import comet

    v = comet()
    nsb3 = "nsb3 2019-222 (.dbd 154-156)"
    pump = v.pump
    return [
        FitRow("mass m_g", f"{v.mass_kg:.3f} kg", nsb3,
               "median dive / climb vertical speed 5-38 m (2 rows, 2 numbers), nsb3's water taken as "
               "1025 kg/m^3 (its CTD: 1024.02): what is fitted is the buoyancy rho V_g - m_g"),
        FitRow("parasitic drag Cd0", f"{v.cd0:.3f}", nsb3, "the same two rows"),
        FitRow("command latency", f"{v.command_latency_s:g} s", nsb3,
               "median dive / climb inflection depth (--fit-latency; 6.75-8.0 s keep both within 10 %)"),
        FitRow("cycle overrun", f"{1000 * v.cycle_overrun_s:.0f} ms", nsb3,
               "median cycle (m_present_time steps) minus u_cycle_time 4 s"),
        FitRow("pitch oscillator w_n, zeta", f"{v.pitch_wn_rad_s:g} rad/s, {v.pitch_zeta:g}", nsb3,
               "m_pitch against the trim pitch of the logged pump and battery"),
        FitRow("pump rates out / in, stop short", f"{pump.rate:g} / {pump.rate_minus:g} cc/s, {pump.stop_distance:g} cc",
               nsb3, "m_ballast_pumped_vel; m_ballast_pumped at +-233 cc commanded"),
        FitRow("battery rate", f"{v.battpos.rate:g} in/s", nsb3, "m_battpos_vel"),
        FitRow("heel, fin / heel turn gains", f"{math.degrees(v.roll_offset_rad):.1f} deg, {v.turn_gain_per_m:g} /m, "
               f"{v.roll_turn_gain_per_m:g} /m", nsb3, "m_roll median; heading rate regressed on U fin and heel"),
        FitRow("V_g, compressibility, T1, T2, T3", f"{v.volume_m3:g} m^3, {v.compressibility_per_pa:g} /Pa, "
               f"{v.T1:.1f}, {v.T2:.2f}, {v.T3:.3f}", "trim 2019-203 (15 dives)",
               "glidertrim (data/comet/spiral/trim/trim_results.txt): neither record flown here"),
        FitRow("added masses k1, k2", f"{v.added_mass_k1:g}, {v.added_mass_k2:g}", "published",
               "Merckelbach et al. (2019), not fitted here"),
    ]


def format_fitted(rows: list[FitRow]) -> str:
    w = max(len(r.name) for r in rows)
    wv = max(len(r.value) for r in rows)
    wf = max(len(r.fitted_on) for r in rows)
    out = [f"{'fitted number':{w}s} | {'value':{wv}s} | {'fitted on':{wf}s} | how"]
    out.append("-" * len(out[0]) + "------")
    out += [f"{r.name:{w}s} | {r.value:{wv}s} | {r.fitted_on:{wf}s} | {r.how}" for r in rows]
    return "\n".join(out)


def heading_rates(files, cache_dir: Path) -> tuple[float, float]:
    """Median heading rate (rad/s, + clockwise) on the dives and on the climbs between 5 and 30 m.

    The spiral's own check of the turn model: its fin is held at 0.2 rad, so
    the rate is the vehicle's answer to a fixed fin and its heel (the gains
    were fitted on nsb3, where the autopilot kept the rate near 0). Read from
    m_heading (unwrapped) and m_depth of the .dbd files, real or simulated.
    """
    dbdreader = _dbdreader()
    m = dbdreader.MultiDBD(filenames=list(files), cacheDir=str(cache_dir))
    t, z, h = m.get_sync("m_depth", "m_heading")
    m.close()
    w = np.gradient(z, t)
    rate = np.gradient(np.unwrap(h), t)
    mid = (z > 5.0) & (z < 30.0)
    return float(np.median(rate[mid & (w > 0.05)])), float(np.median(rate[mid & (w < -0.05)]))


def format_heading_rates(sim: tuple[float, float] | None, real: tuple[float, float], real_label: str) -> str:
    out = [f"heading rate (rad/s)     sim       {real_label}   rel diff"]
    for k, name in enumerate(("dives", "climbs")):
        s = float("nan") if sim is None else sim[k]
        out.append(f"  {name:7s}          {s:+.4f}   {real[k]:+.4f}        {(s - real[k]) / abs(real[k]):+6.1%}")
    return "\n".join(out)


def spiral_mission() -> tuple[Path, str]:
    """(mission to fly, note): comet's own spiral.mi if simstack's parser accepts it, else its equivalent."""
    from simstack.control.mission_file import load_mission
    from simstack.errors import UserError

    try:
        load_mission(SPIRAL_MISSION)
    except (UserError, ValueError) as e:
        return SPIRAL_MISSION_FLOWN, (f"spiral.mi refused ({str(e).split(': ', 1)[-1][:90]}...), flown as "
                                      f"{SPIRAL_MISSION_FLOWN.name} (same yo, same fin)")
    return SPIRAL_MISSION, "spiral.mi as comet flew it"


def sim_table(rec: RealRecord, real: ProfileStats, dbd_dir: Path, **fly_kw):
    """(rows, summary, wall_s, sim stats) of one flight, the sim's column read back from its own .dbd files."""
    arrays, summary, wall, files = fly_sim(rec, dbd_dir=dbd_dir, **fly_kw)
    sim = stats_of(*read_profile(files, dbd_dir / "cache"))
    return compare_stats(sim, real), summary, wall, sim, files


def _header(name: str, rec: RealRecord, real: ProfileStats, density: float) -> str:
    span_h = (rec.t_s[-1] - rec.t_s[0]) / 3600
    return (f"comet {name}: {', '.join(rec.files)} ({span_h:.2f} h, {real.n_dives} dives, {real.n_climbs} climbs, "
            f"{real.n_surfacings} surfacing(s)); start {rec.start_lat_deg:.5f} N {rec.start_lon_deg:.5f} E at "
            f"{time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime(rec.start_time_s))} UTC; water depth "
            f"{np.min(rec.water_depth_m):.1f}-{np.max(rec.water_depth_m):.1f} m; CTD density {density:.2f} kg/m^3")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--record", choices=("nsb3", "spiral", "both"), default="both",
                    help="nsb3 (the fitting data: a calibration table), spiral (held out: the validation) "
                    "or both (default)")
    ap.add_argument("--real-only", action="store_true", help="print comet's statistics only (no simulation)")
    ap.add_argument("--hours", type=float, default=None, help="simulated hours (default: as long as comet's logs)")
    ap.add_argument("--out", type=Path, default=REPO / "logs" / "fidelity_comet.txt", help="also write the tables here")
    ap.add_argument("--cycle-overrun-ms", type=float, default=None,
                    help="the glider computer's overrun per cycle (default: measured on comet's nsb3 logs, for "
                    "both flights; -1: the runner's own default)")
    ap.add_argument("--command-latency", type=float, default=None, metavar="S",
                    help="seconds from a reading to its commands reaching the motors (default: comet's preset, "
                    "fitted on nsb3 with --fit-latency; 0: commands act at once)")
    ap.add_argument("--fit-latency", action="store_true",
                    help="fit the command latency on comet's nsb3 inflection depths (27 flights) and print the scan")
    ap.add_argument("--fit-mass-drag", action="store_true",
                    help="re-fit mass and Cd0 on comet's nsb3 vertical speeds with the full simulator (~20 flights)")
    ap.add_argument("--pump-lag-study", action="store_true",
                    help="when does comet's buoyancy change? gliderflight's dynamic model vs its nsb3 CTD, pump delayed")
    ap.add_argument("--flight-model", choices=("dynamic", "steady"), default=FLIGHT_MODEL,
                    help=f"comet's flight model (default {FLIGHT_MODEL}: the turns are transients)")
    ap.add_argument("--dbd", type=Path, default=REPO / "logs" / "fidelity_comet_dbd",
                    help="where the simulated runs' .dbd files go, one folder per record (read back with dbdreader)")
    args = ap.parse_args(argv)

    import shutil
    import tempfile

    from drivers.vehicle import comet
    from simstack.control.mission_file import load_mission

    nsb3 = load_comet()
    rho_nsb3 = ctd_density_kg_m3(nsb3)
    records = [] if args.record == "spiral" else [("nsb3", nsb3, rho_nsb3)]
    if args.record != "nsb3":
        spiral = load_comet(SPIRAL_PATTERN)
        records.append(("spiral", spiral, ctd_density_kg_m3(spiral)))
    lines = ["Every fitted number of comet's vehicle and the data it was fitted on (none on the spiral):",
             format_fitted(fitted_numbers()), ""]
    latency = comet().command_latency_s if args.command_latency is None else args.command_latency
    latency_note = f"{latency:g} s ({'comet preset, fitted on nsb3' if args.command_latency is None else 'given'})"
    if args.cycle_overrun_ms is None:
        overrun = comet_cycle_overrun_s(nsb3, load_mission(MISSION))
    else:
        overrun = None if args.cycle_overrun_ms < 0 else args.cycle_overrun_ms / 1000.0
    if not args.real_only:
        log_delay, log_top, log_bottom = comet_pump_log_delay_s(nsb3.files)
        lines.append(f"nsb3: comet's logged pump moves {log_delay:.2f} s after the deciding reading "
                     f"(top {log_top:.2f}, bottom {log_bottom:.2f}): a lower bound of the latency")
        if args.pump_lag_study:
            lines.append(f"pump lag study (CTD clock lag {ctd_clock_lag_s(nsb3.files):.1f} s): rms of dh/dt near the "
                         "bottom turns vs gliderflight's dynamic model fed comet's pitch and its pump delayed by")
            lines += [f"  {lag:4.1f} s: {rms:.4f} m/s" for lag, rms in pump_lag_study(nsb3.files)]
        if args.fit_mass_drag:
            m, cd, trace = fit_mass_drag(nsb3, overrun, flight_model=args.flight_model)
            lines.append(f"mass / drag fit on nsb3 (full simulator, {args.flight_model} model, nsb3's water as 1025): "
                         f"m_g {m:.3f} kg, Cd0 {cd:.4f} (preset {comet().mass_kg:.3f} kg, {comet().cd0:.3f}); "
                         "rel. diff of dive / climb vertical speed per iteration:")
            lines += [f"  m_g {a:.3f} kg, Cd0 {b:.4f}: {d:+6.2%} {c:+6.2%}" for a, b, d, c in trace]
        if args.fit_latency:
            best, scan = fit_command_latency(nsb3, overrun, flight_model=args.flight_model)
            lines.append("latency fit on nsb3 (rel. diff of dive / climb inflection depth, time between inflections):")
            lines += [f"  {lat:5.2f} s: {d:+6.1%} {c:+6.1%} {p:+6.1%}" + ("  <- best" if lat == best else "")
                      for lat, d, c, p in scan]
            latency = best
            latency_note = f"{best:g} s (fitted now, on nsb3)"
    for name, rec, rho in records:
        real = real_stats(rec)
        lines.append("")
        lines.append(_header(name, rec, real, rho))
        role = ("CALIBRATION: the data the vehicle was fitted on; agreement here is by construction"
                if name == "nsb3" else "VALIDATION: held out, nothing fitted on it; this table is the claim")
        lines.append(role)
        sim = None
        if not args.real_only:
            if name == "nsb3":
                mission, mission_note, density = MISSION, "nsb3.mi", 1025.0
            else:
                mission, mission_note = spiral_mission()
                density = 1025.0 + (rho - rho_nsb3)  # the mass was fitted with nsb3's water taken as 1025
            dbd_dir = Path(tempfile.mkdtemp(prefix=f"fidelity_{name}_"))
            try:
                rows, summary, wall, sim, files = sim_table(
                    rec, real, dbd_dir, hours=args.hours, cycle_overrun_s=overrun, command_latency_s=latency,
                    flight_model=args.flight_model, mission_path=mission, density_kg_m3=density)
                out_dir = args.dbd / name
                if out_dir.exists():
                    shutil.rmtree(out_dir)
                out_dir.parent.mkdir(parents=True, exist_ok=True)
                shutil.move(str(dbd_dir), str(out_dir))
                files = [str(out_dir / Path(f).name) for f in files]
            finally:
                if dbd_dir.exists():
                    shutil.rmtree(dbd_dir)
            lines.append(
                f"sim: {mission_note}, {summary.get('mission_hours', float('nan')):.2f} h simulated in {wall:.1f} s "
                f"wall ({len(files)} .dbd segments in {args.dbd / name}), {sim.n_dives} dives, {sim.n_climbs} climbs, "
                f"{sim.n_surfacings} surfacing(s); abort: {summary.get('abort')}; cycle overrun "
                + ("runner default" if overrun is None else f"{1000 * overrun:.0f} ms (nsb3's)")
                + f", command latency {latency_note}, {args.flight_model} flight model, water "
                + f"{density:.2f} kg/m^3" + ("" if name == "nsb3" else
                                             f" (1025 + the CTD's {rho - rho_nsb3:+.2f} against nsb3)"))
        lines.append(format_table(compare_stats(sim, real), sim_label="sim", real_label=f"comet {name}"))
        if name == "spiral":
            sim_rates = None if sim is None else heading_rates(files, args.dbd / name / "cache")
            lines.append(format_heading_rates(sim_rates, heading_rates(_paths(rec.files), COMET_CAC), "comet"))
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")
        print(f"(written to {args.out})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
