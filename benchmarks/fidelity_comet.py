"""Does the Glider Simulator fly like comet? Sim vs real yo statistics, side by side.

Flies comet's own mission ``missions/comet/missions/nsb3.mi`` from where and
when comet really started the logged stretch (first GPS fix of its first
``.dbd`` file), over the water depth comet's altimeter measured along its
track, for as long as the real logs last; then runs comet's ``.dbd`` files
(read with ``dbdreader``, nothing converted by hand) and the simulator's
own ``.dbd`` files (written by ``simstack.dinkum``, read back the same way)
through the same statistics (``simstack.dinkum.profile_stats``) and
prints medians, 10-90 % ranges and the relative difference.

    python benchmarks/fidelity_comet.py               # sim vs real
    python benchmarks/fidelity_comet.py --real-only   # comet's column only
    python benchmarks/fidelity_comet.py --out logs/fidelity_comet.txt

The table is also written to ``--out`` (default ``logs/fidelity_comet.txt``)
so the vehicle-model tuning can read it. Needs ``dbdreader`` (test extra).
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

from simstack.dinkum.profile_stats import ProfileStats, compare_stats, format_table, profile_stats  # noqa: E402

COMET_LOGS = REPO / "data" / "comet" / "from-glider"
COMET_CAC = REPO / "data" / "comet" / "cac"
#: comet's nsb3 .dbd files (segments 154-156 of mission 2 on day 222, 2019).
COMET_PATTERN = "comet-2019-222-02-15*.dbd"
MISSION = REPO / "missions" / "comet" / "missions" / "nsb3.mi"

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


def comet_command_latency_s(files: tuple[str, ...] | list[str]) -> tuple[float, float, float]:
    """Seconds from the reading that decided an inflection to comet's pump starting: (all, top, bottom) medians.

    Measured on comet's own .dbd files, like the cycle overrun: at each flip of
    c_ballast_pumped, the pump has already moved ``d`` cc by the first logged
    cycle of the new command, at the speed ``r`` (cc/s) it keeps over the next
    cycle, so it started ``d / r`` before that cycle's reading; the latency
    counts from the previous cycle's reading (the one below c_target_depth or
    d_target_altitude, where the runner's flight software decides). comet:
    4.3 s at the top (its inflecting cycles are 4.8 s long), 3.5 s at the
    bottom (4.5 s cycles): the motors act ~0.5-1 s before the next reading.
    """
    dbdreader = _dbdreader()
    paths = [str(COMET_LOGS / f) if not Path(f).is_absolute() else f for f in files]
    m = dbdreader.MultiDBD(filenames=paths, cacheDir=str(COMET_CAC))
    (tc, c), (tm, mb) = m.get("c_ballast_pumped", "m_ballast_pumped")
    m.close()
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
        raise SystemExit("fidelity_comet: no inflection in comet's logs to measure its command latency on")
    return float(np.median(top + bottom)), float(np.median(top)), float(np.median(bottom))


#: The flight model the table is flown with: inflections are transients, and the dynamic model's
#: inertia carries the glider through them as comet's does (the steady one turns 0.6 m deeper at
#: the top and 0.9 m shallower at the bottom); ``--flight-model steady`` for the faster default.
FLIGHT_MODEL = "dynamic"


def fly_sim(rec: RealRecord, *, hours: float | None = None, dbd_dir: Path | None = None,
            cycle_overrun_s: float | None = None, command_latency_s: float = 0.0,
            flight_model: str = FLIGHT_MODEL):
    """Fly nsb3.mi from comet's start in comet's water depth; returns (arrays, summary, wall_s, dbd files).

    With ``dbd_dir`` the run is also logged there as .dbd files (a
    :class:`simstack.dinkum.observer.DinkumLogger`), which is what the table reads.
    ``cycle_overrun_s``, ``command_latency_s``: passed to the runner (None / 0: its defaults);
    ``flight_model``: comet's hull flown with the "dynamic" (default) or "steady" model.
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
        field=UniformCurrent(0.0, 0.0), frame=frame, field_t0_s=0.0, water_depth_m=water_depth_function(rec, frame)
    )
    # the LMC origin is comet's first fix, so the glider starts at (0, 0), at the surface
    start = StartState(time_s=rec.start_time_s, x_m=0.0, y_m=0.0, depth_m=0.0)
    mission = load_mission(MISSION)
    duration = float(rec.t_s[-1] - rec.start_time_s) if hours is None else hours * 3600.0
    observers = []
    if dbd_dir is not None:
        from simstack.dinkum.observer import DinkumLogger

        observers.append(DinkumLogger(dbd_dir=dbd_dir, glider="comet_sim"))
    t0 = time.perf_counter()
    result = fly(mission, vehicle=comet().with_(flight_model=flight_model), environment=env, start=start, max_mission_s=duration, observers=observers,
                 cycle_overrun_s=cycle_overrun_s, command_latency_s=command_latency_s)
    wall = time.perf_counter() - t0
    if result.observer_errors:
        raise SystemExit(f"fidelity_comet: the dbd logger failed: {result.observer_errors}")
    files = [str(w.path) for w in observers[0].written] if observers else []
    return result.arrays, result.summary(), wall, files


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--real-only", action="store_true", help="print comet's statistics only (no simulation)")
    ap.add_argument("--hours", type=float, default=None, help="simulated hours (default: as long as comet's logs)")
    ap.add_argument("--out", type=Path, default=REPO / "logs" / "fidelity_comet.txt", help="also write the table here")
    ap.add_argument("--cycle-overrun-ms", type=float, default=None,
                    help="the glider computer's overrun per cycle (default: measured on comet's logs; "
                    "-1: the runner's own default)")
    ap.add_argument("--command-latency", type=float, default=None, metavar="S",
                    help="seconds from a reading to its commands reaching the motors (default: measured on "
                    "comet's logs; 0: commands act at once)")
    ap.add_argument("--flight-model", choices=("dynamic", "steady"), default=FLIGHT_MODEL,
                    help=f"comet's flight model (default {FLIGHT_MODEL}: the turns are transients)")
    ap.add_argument("--dbd", type=Path, default=REPO / "logs" / "fidelity_comet_dbd",
                    help="where the simulated run's .dbd files go (the table reads them back with dbdreader)")
    args = ap.parse_args(argv)

    rec = load_comet()
    real = real_stats(rec)
    span_h = (rec.t_s[-1] - rec.t_s[0]) / 3600
    lines = [
        f"comet: {', '.join(rec.files)} ({span_h:.2f} h, {real.n_dives} dives, {real.n_climbs} climbs, "
        f"{real.n_surfacings} surfacing(s)); start {rec.start_lat_deg:.5f} N {rec.start_lon_deg:.5f} E at "
        f"{time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime(rec.start_time_s))} UTC; "
        f"water depth {np.min(rec.water_depth_m):.1f}-{np.max(rec.water_depth_m):.1f} m"
    ]
    sim = None
    if not args.real_only:
        import shutil
        import tempfile

        dbd_dir = Path(tempfile.mkdtemp(prefix="fidelity_comet_", dir=args.dbd.parent if args.dbd.parent.is_dir() else None))
        from simstack.control.mission_file import load_mission

        if args.command_latency is None:
            latency, lat_top, lat_bottom = comet_command_latency_s(rec.files)
            latency_note = f"{latency:.2f} s (comet's, from its logs: top {lat_top:.2f}, bottom {lat_bottom:.2f})"
        else:
            latency = args.command_latency
            latency_note = f"{latency:g} s"
        if args.cycle_overrun_ms is None:
            overrun = comet_cycle_overrun_s(rec, load_mission(MISSION))
        else:
            overrun = None if args.cycle_overrun_ms < 0 else args.cycle_overrun_ms / 1000.0
        try:
            arrays, summary, wall, files = fly_sim(rec, hours=args.hours, dbd_dir=dbd_dir, cycle_overrun_s=overrun,
                                                   command_latency_s=latency, flight_model=args.flight_model)
        except ImportError as e:
            lines.append(f"simulation not available yet ({e}); printing comet's column only")
        else:
            # the simulator's column is read from its own .dbd files, exactly as comet's
            sim = stats_of(*read_profile(files, dbd_dir / "cache"))
            if args.dbd.exists():
                shutil.rmtree(args.dbd)
            dbd_dir.rename(args.dbd)
            lines.append(
                f"sim: nsb3.mi, {summary.get('mission_hours', float('nan')):.2f} h simulated in {wall:.1f} s wall "
                f"({len(files)} .dbd segments in {args.dbd}), {sim.n_dives} dives, {sim.n_climbs} climbs, "
                f"{sim.n_surfacings} surfacing(s); abort: {summary.get('abort')}; cycle overrun "
                + ("runner default" if overrun is None else f"{1000 * overrun:.0f} ms (comet's, from its logs)")
                + f", command latency {latency_note}, {args.flight_model} flight model"
            )
        finally:
            if dbd_dir.exists():
                shutil.rmtree(dbd_dir)
    lines.append(format_table(compare_stats(sim, real), sim_label="sim", real_label="comet"))
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")
        print(f"(written to {args.out})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
