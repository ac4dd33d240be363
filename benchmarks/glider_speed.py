"""Glider Simulator speed and step study: mission-hours per wall-minute, and the driver's sub-step.

Prints, on this machine, one core:

1. comet's ``nsb3.mi`` (comet, 45 m of water, from its real start) for a few
   mission days, with and without per-cycle records;
2. the paper's Table XI mission: the A*TVE plan of ``missions/table11.toml``,
   its OPT DR waypoint list built with the tactical data this simulator
   measures (``simstack tactical``), flown through the 3-D jet; plus where it
   ends against the goal, next to the Simple Simulator's end;
3. the step study: each mission for one day at the driver's default sub-steps
   and at 4x finer ones (every sub-step / tolerance argument of ``SimDriver``
   divided by 4); the difference of the end positions (true and DR), how many
   inflections happen a cycle apart and the true depth difference at the
   sensing instants before the first of them;
4. with ``--memory``: 30 mission days of nsb3 with ``record=False`` and
   ``record=15`` (every 15th cycle) and ``record=True``, each in a fresh
   process: its peak resident set size.

Goal: >= 1000 mission-hours per wall-minute (the paper's simulator: 30;
glidersim, the closest Python peer: about 25). 1000 h/min is 15 000 cycles of
4 s per wall second: ~65 us per cycle, driver included.

5. with ``--checks``: the dead-reckoning figures -- still water (DR vs true
   heading, DR/true distance vs the tactical speed ratio) and a uniform
   current with current correction off (true - DR against current x time).

6. with ``--rates N``: nsb3 for 24 mission hours, N interleaved repeats of
   logging off / MCAP log / Dinkum dbd files, each also with the Python
   reference path (``SIMSTACK_NO_NUMBA=1``, in a child process): mission-h per
   CPU-minute (one core; CPU time, so other processes on the machine matter
   less than for wall time; "mcap+sidecar" also counts the telemetry sidecar
   process that writes the MCAP), min / median / max, and each variant's
   ratio to "off". Issue 14's goal: >= 10 000 mission-h/min per core with logging off.

7. with ``--compile``: the compiled engine's first-run cost: two fresh processes fly nsb3 for 6 h
   with ``engine="compiled"`` on one new, empty numba cache (``NUMBA_CACHE_DIR``): the first compiles
   the kernels and stores them, the second loads them; their CPU times and the difference.

Run: ``python benchmarks/glider_speed.py [--days 5] [--memory] [--checks] [--quick] [--rates 3 [--rates-only]] [--compile]``.
"""

from __future__ import annotations

import argparse
import inspect
import math
import resource
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from drivers.environment import Environment  # noqa: E402
from drivers.simdrvr import SimDriver  # noqa: E402
from drivers.state import StartState  # noqa: E402
from drivers.vehicle import comet, paper_glider  # noqa: E402
from simstack.control.mission_file import load_mission, parse_mission_text  # noqa: E402
from simstack.geo import LocalFrame  # noqa: E402
from simstack.glidersim.runner import fly  # noqa: E402
from simstack.ocean import UniformCurrent  # noqa: E402

NSB3 = ROOT / "missions/comet/missions/nsb3.mi"
COMET_START = (54.31612, 7.40984)
FINER = 4.0


def rate(summary: dict) -> float:
    return summary["mission_hours"] * 60.0 / summary["wall_s"]


def nsb3_env() -> Environment:
    return Environment(UniformCurrent(0.0, 0.0), LocalFrame(*COMET_START), water_depth_m=45.0)


def finer_driver(vehicle, env, start, factor: float) -> SimDriver:
    """A SimDriver with every step / tolerance keyword divided by ``factor`` (and point counts multiplied)."""
    kw = {}
    for name, p in inspect.signature(SimDriver.__init__).parameters.items():
        if p.kind is not p.KEYWORD_ONLY or name == "noise" or not isinstance(p.default, (int, float)):
            continue
        kw[name] = p.default * factor if name.endswith("_points") else p.default / factor
        if isinstance(p.default, int):
            kw[name] = int(round(kw[name]))
    return SimDriver(vehicle, env, start, **kw), kw


def bench_nsb3(days: float) -> None:
    m = load_mission(NSB3)
    print(f"\n1. nsb3.mi, comet, 45 m water, {days:g} mission days")
    for rec in (False, True):
        c0 = time.process_time()
        s = fly(m, vehicle=comet(), environment=nsb3_env(), max_mission_s=days * 86400.0, record=rec).summary()
        cpu = time.process_time() - c0
        print(f"   record={rec!s:5}: {s['mission_hours']:.0f} mission h in {s['wall_s']:.2f} s wall = "
              f"{rate(s):7.0f} mission-h/wall-min ({s['cycles']} cycles, "
              f"{s['wall_s'] / s['cycles'] * 1e6:.1f} us/cycle; CPU {cpu:.2f} s = "
              f"{s['mission_hours'] * 60 / cpu:.0f} mission-h/CPU-min), {s['surfacings']} surfacings")


def table11_mission():
    """(mission, environment, goal xy, Simple Simulator end error, tactics) for Table XI (OPT, unsmoothed)."""
    from simstack.control.mission_writer import dr_list_mission
    from simstack.glidersim.tactical import tactical_data
    from simstack.guidance.lists import create_dr_list
    from simstack.guidance.simple_sim import fly_dr_list
    from simstack.planner import load_scenario, plan_scenario
    from simstack.tactics import Tactics

    scn = load_scenario(ROOT / "missions/table11.toml")
    plan = plan_scenario(scn)
    path = plan.to_planned_path("unsmoothed")
    tr = tactical_data(paper_glider(), hours=8.0)
    tac = Tactics(v_sim_mps=tr.v_true_mps, v_dr_mps=tr.v_dr_mps, climb_to_m=tr.climb_to_m, dive_to_m=tr.dive_to_m)
    field = scn.make_field()
    dr = create_dr_list(field, path, tac, "OPT", origin=scn.origin)
    goal = path.xy_m[-1]
    sim = fly_dr_list(field, dr.xy_dr, path.t_s[0], tac.v_dr_mps, tac.v_sim_mps, dr.climb_to_m, dr.dive_to_m)
    simple_err = float(np.hypot(*(sim.end_xy - goal)))
    mi, ma = dr_list_mission(dr.xy_dr[1:], scn.origin, name="table11_opt")
    env = Environment(scn.make_field(), scn.origin, field_t0_s=scn.start_time_s, water_depth_m=4000.0)
    return parse_mission_text(mi, ma, name="table11_opt"), env, goal, simple_err, tac, path


def bench_table11(quick: bool):
    print("\n2. Table XI: A*TVE plan -> OPT DR list (measured tactics) -> Glider Simulator in the 3-D jet")
    t0 = time.perf_counter()
    m, env, goal, simple_err, tac, path = table11_mission()
    print(f"   plan + tactics + DR list: {time.perf_counter() - t0:.1f} s; tactics: climb/dive to "
          f"{tac.climb_to_m:.2f}/{tac.dive_to_m:.2f} m, DR {tac.v_dr_mps:.3f} m/s, true {tac.v_sim_mps:.3f} m/s")
    c0 = time.process_time()
    res = fly(m, vehicle=paper_glider(), environment=env, record=False,
              max_mission_s=(6 * 3600.0 if quick else None))
    cpu = time.process_time() - c0
    s = res.summary()
    print(f"   {s['mission_hours']:.1f} mission h in {s['wall_s']:.2f} s wall = {rate(s):.0f} mission-h/wall-min "
          f"({s['wall_s'] / s['cycles'] * 1e6:.1f} us/cycle; {s['mission_hours'] * 60 / cpu:.0f} mission-h/CPU-min; "
          f"{s['current_calls']} current-model calls)")
    if not quick:
        end = np.array([s["end_true"]["x_m"], s["end_true"]["y_m"]])
        err = float(np.hypot(*(end - goal)))
        print(f"   ends (surfacing) {err:.0f} m from the goal [{goal[0]:.0f}, {goal[1]:.0f}] m; Simple Simulator: "
              f"{simple_err:.0f} m   (paper, OPT unsmoothed: Glider 844.51 m, Simple 26.14 m)")
        print(f"   surfaced after {s['end_t_s'] / 3600:.2f} h; planned travel {path.travel_time_s / 3600:.2f} h; "
              f"DR error at the surface {s['dr_error_m'] / 1000:.1f} km (current correction off, no fix for 2.5 d)")
    return m, env


def inflection_shifts(a: dict, b: dict) -> str:
    """How many inflections (pump command changes) two runs make at different cycles, and how far
    their true depths were apart at the sensing instants before the first such shift: a threshold
    decision flips when the truth differs by that much near the threshold."""
    pk = "c_de_oil_vol"
    ia = np.flatnonzero(np.diff(np.asarray(a[pk])) != 0) + 1
    ib = np.flatnonzero(np.diff(np.asarray(b[pk])) != 0) + 1
    n = min(len(ia), len(ib))
    shifted = np.flatnonzero(ia[:n] != ib[:n])
    m = min(len(a["t_s"]), len(b["t_s"]))
    first = int(min(ia[shifted[0]], ib[shifted[0]])) if len(shifted) else m
    dz = np.abs(np.asarray(a["xs_depth"][:first]) - np.asarray(b["xs_depth"][:first]))
    when = f"the first after {a['t_s'][first] / 3600:.2f} h" if len(shifted) else "none"
    return (f"pump command changes {len(ia)} vs {len(ib)}, {len(shifted)} of the first {n} at a different cycle "
            f"({when}); max |true depth difference| before it {dz.max():.1e} m")


def step_study(table11, days: float = 1.0) -> None:
    print(f"\n3. step study: driver defaults vs {FINER:g}x finer sub-steps/tolerances, {days:g} mission day")
    cases = [("nsb3.mi (comet, still water)", load_mission(NSB3), comet, nsb3_env(), StartState())]
    if table11 is not None:
        cases.append(("Table XI (paper glider, 3-D jet)", table11[0], paper_glider, table11[1], StartState()))
    for label, m, veh, env, start in cases:
        ends, arrays = [], []
        for factor in (1.0, FINER):
            drv, kw = finer_driver(veh(), env, start, factor)
            r = fly(m, driver=drv, max_mission_s=days * 86400.0, record=True)
            ends.append(r.summary())
            arrays.append(r.arrays)
            if factor != 1.0:
                print(f"   finer driver: {', '.join(f'{k}={v:g}' for k, v in kw.items())}")
        a, b = ends
        print("   " + inflection_shifts(*arrays))
        dt = math.hypot(a["final_true"]["x_m"] - b["final_true"]["x_m"], a["final_true"]["y_m"] - b["final_true"]["y_m"])
        dd = math.hypot(a["final_dr"]["x_m"] - b["final_dr"]["x_m"], a["final_dr"]["y_m"] - b["final_dr"]["y_m"])
        print(f"   {label}: end moves by {dt:.2f} m (true) / {dd:.2f} m (DR) over {days * 24:.0f} h; "
              f"wall {a['wall_s']:.1f} s vs {b['wall_s']:.1f} s ({rate(a):.0f} vs {rate(b):.0f} mission-h/min, recording)")


def dr_checks() -> None:
    """Dead-reckoning figures: still water (heading, DR/true distance vs tactical) and uniform current."""
    from simstack.control.mission_writer import dr_list_mission
    from simstack.geo import PAPER_ORIGIN
    from simstack.glidersim.tactical import straight_mission, tactical_data

    print("\n5. dead reckoning (paper glider, [5, 100] m yos)")
    still = Environment(UniformCurrent(0.0, 0.0), PAPER_ORIGIN, water_depth_m=1000.0)
    r = fly(straight_mission(heading_deg=30.0), vehicle=paper_glider(), environment=still, max_mission_s=8 * 3600.0)
    a = r.arrays
    u = np.flatnonzero(a["x_dr_state"] == 1)
    i0, i1 = u[0], u[-1]
    dxd, dyd = a["m_x_lmc"][i1] - a["m_x_lmc"][i0], a["m_y_lmc"][i1] - a["m_y_lmc"][i0]
    dxt, dyt = a["xs_x_lmc"][i1] - a["xs_x_lmc"][i0], a["xs_y_lmc"][i1] - a["xs_y_lmc"][i0]
    tr = tactical_data(paper_glider(), hours=8.0)
    print(f"   still water, 30 deg course, 8 h: DR heading {math.degrees(math.atan2(dxd, dyd)):.4f} deg, true "
          f"{math.degrees(math.atan2(dxt, dyt)):.4f} deg; DR/true distance {math.hypot(dxd, dyd) / math.hypot(dxt, dyt):.5f}"
          f", tactical DR/true speed {tr.v_dr_mps / tr.v_true_mps:.5f}")
    c = (0.10, 0.05)
    mi, ma = dr_list_mission([[20000.0, 0.0], [20000.0, -15000.0]], PAPER_ORIGIN, name="uni", list_when_wpt_dist_m=50)
    for aoa in (0.0, tr.true_aoa_rad):
        err = {}
        for lab, (cu, cv) in (("still", (0.0, 0.0)), ("current", c)):
            env = Environment(UniformCurrent(cu, cv), PAPER_ORIGIN, water_depth_m=1000.0)
            res = fly(parse_mission_text(mi, ma, name="uni"), vehicle=paper_glider(), environment=env,
                      settings=[("u_angle_of_attack", aoa, "benchmark")])
            b, sm = res.arrays, res.summary()
            i_dive = int(np.flatnonzero(b["x_dr_state"] == 1)[0])
            i_fix = int(np.flatnonzero(b["m_gps_status"][:i_dive] == 0)[-1])
            t = sm["end_t_s"] - b["t_s"][i_fix]
            err[lab] = (sm["end_true"]["x_m"] - sm["end_dr"]["x_m"], sm["end_true"]["y_m"] - sm["end_dr"]["y_m"], t)
        ex, ey, t = err["current"]
        sx, sy, _ = err["still"]
        ct = math.hypot(c[0] * t, c[1] * t)
        print(f"   uniform current {c} m/s, current correction off, {t / 3600:.1f} h without a fix, "
              f"u_angle_of_attack {aoa:.4f}: |true - DR - c t| / |c t| = {math.hypot(ex - c[0] * t, ey - c[1] * t) / ct:.4f}"
              f"; minus the still-water run's own DR error: {math.hypot(ex - sx - c[0] * t, ey - sy - c[1] * t) / ct:.2e}")


def _memory_child(days: float, record: bool | int) -> None:
    m = load_mission(NSB3)
    s = fly(m, vehicle=comet(), environment=nsb3_env(), max_mission_s=days * 86400.0, record=record).summary()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"   record={record!s:5}: {s['cycles']} cycles ({s['mission_hours'] / 24:.0f} d) in {s['wall_s']:.0f} s, "
          f"max RSS {rss:.0f} MB", flush=True)



def memory(days: float = 30.0) -> None:
    """Peak resident memory of a fresh process per case (tracemalloc would slow the float-heavy loop ~10x)."""
    import subprocess

    print(f"\n4. memory: nsb3.mi for {days:g} mission days, one fresh process each")
    base = subprocess.run([sys.executable, "-c", "import resource, sys; sys.path.insert(0, %r); "
                           "import glider_speed; "
                           "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)"
                           % str(Path(__file__).resolve().parent)],
                          capture_output=True, text=True, check=True)
    print(f"   after imports only: max RSS {float(base.stdout.split()[-1]):.0f} MB")
    for rec in (0, 15, 1):  # record=False, every 15th cycle (~1 min), every cycle
        subprocess.run([sys.executable, __file__, "--memory-child", str(days), str(rec)], check=True)


RATE_VARIANTS = ("off", "mcap", "dbd")


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _rate_once(variant: str, hours: float = 24.0) -> tuple[float, float]:
    """(mission-h per CPU-minute of the flight process, the same counting the telemetry sidecar process
    too) of nsb3 for ``hours`` with logging ``variant`` (off, mcap, dbd)."""
    import tempfile

    from simstack.dinkum.observer import DinkumLogger
    from simstack.telemetry.observer import telemetry_observers

    m = load_mission(NSB3)
    with tempfile.TemporaryDirectory() as tmp:
        k0 = _children_cpu()
        c0 = time.process_time()
        if variant == "mcap":
            with telemetry_observers(glider="bench", mcap_path=Path(tmp) / "run.mcap", zenoh=False) as obs:
                s = fly(m, vehicle=comet(), environment=nsb3_env(), max_mission_s=hours * 3600.0, record=False,
                        observers=list(obs)).summary()
        else:
            obs = [DinkumLogger(dbd_dir=Path(tmp) / "dbd", glider="bench")] if variant == "dbd" else []
            s = fly(m, vehicle=comet(), environment=nsb3_env(), max_mission_s=hours * 3600.0, record=False,
                    observers=obs).summary()
        cpu = time.process_time() - c0
        side = _children_cpu() - k0  # the sidecar has exited (closed with the observers)
    return s["mission_hours"] * 60.0 / cpu, s["mission_hours"] * 60.0 / (cpu + side)


def rates(repeats: int) -> None:
    """Interleaved: each repeat runs every variant on the default path and in a child process on the
    Python reference path (SIMSTACK_NO_NUMBA=1)."""
    import os
    import statistics
    import subprocess

    print(f"\n6. nsb3 24 mission h, mission-h per CPU-minute (one core), {repeats} interleaved repeats; {load()}")
    # the compiled engine's one-off start (importing numba, loading its cached machine code: ~0.5 s CPU,
    # section 7) is paid here, before the timed flights: these are the loops' running rates
    fly(load_mission(NSB3), vehicle=comet(), environment=nsb3_env(), max_mission_s=3600.0, record=False,
        engine="compiled")
    got: dict[tuple[str, str], list[float]] = {}
    env = {**os.environ, "SIMSTACK_NO_NUMBA": "1"}
    for _ in range(repeats):
        for v in RATE_VARIANTS:
            flight, total = _rate_once(v)
            got.setdefault(("default", v), []).append(flight)
            got.setdefault(("default", v + "+sidecar"), []).append(total)
            out = subprocess.run([sys.executable, __file__, "--rate-child", v], capture_output=True, text=True,
                                 check=True, env=env)
            flight, total = (float(x) for x in out.stdout.split()[-2:])
            got.setdefault(("SIMSTACK_NO_NUMBA=1", v), []).append(flight)
            got.setdefault(("SIMSTACK_NO_NUMBA=1", v + "+sidecar"), []).append(total)
    for path in ("default", "SIMSTACK_NO_NUMBA=1"):
        off = statistics.median(got[(path, "off")])
        for v in (*RATE_VARIANTS, "mcap+sidecar"):
            r = got[(path, v)]
            print(f"   {path:20} {v:12}: min {min(r):6.0f}  median {statistics.median(r):6.0f}  max {max(r):6.0f}"
                  f"  (ratio to off {statistics.median(r) / off:.2f})")
    print("   goal (issue 14): >= 10000 mission-h/min per core with logging off")


def _compile_child() -> None:
    """A whole process's CPU (with its compile child's, if any) and peak RSS for 6 h of nsb3 compiled
    (imports, compile or cache load, the flight)."""
    s = fly(load_mission(NSB3), vehicle=comet(), environment=nsb3_env(), max_mission_s=6 * 3600.0, record=False,
            engine="compiled")
    r = resource.getrusage(resource.RUSAGE_SELF)
    c = resource.getrusage(resource.RUSAGE_CHILDREN)  # a cold cache compiles in a child (kernel_cache)
    print("%.3f %.0f %s" % (r.ru_utime + r.ru_stime + c.ru_utime + c.ru_stime, max(r.ru_maxrss, c.ru_maxrss) / 1024,
                            s.meta["engine"]))


def compile_cost() -> None:
    """First run (compile into an empty cache) against the second (load it), each a fresh process."""
    import os
    import subprocess
    import tempfile

    print(f"\n7. compiled engine, first run vs cached, nsb3 6 h, whole-process CPU s; {load()}")
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        got = []
        for label in ("first run (compiles, fills the cache)", "second run (loads the cache)"):
            out = subprocess.run([sys.executable, __file__, "--compile-child"], capture_output=True, text=True,
                                 check=True, env=env)
            cpu, rss, engine = out.stdout.split()[-3:]
            got.append(float(cpu))
            print(f"   {label:40}: {float(cpu):6.2f} s, peak {rss} MiB  (engine {engine})")
        print(f"   compile time: {got[0] - got[1]:.2f} s CPU, paid once per machine (cache on disk)")


def load() -> str:
    try:
        return "load average %.2f %.2f %.2f" % __import__("os").getloadavg()
    except OSError:
        return "load average unknown"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--days", type=float, default=5.0, help="mission days of nsb3 for the speed figure")
    ap.add_argument("--memory", action="store_true", help="also the 30-day memory run (about 2 x 1-2 min)")
    ap.add_argument("--quick", action="store_true", help="6 h of Table XI, no step study of it")
    ap.add_argument("--checks", action="store_true", help="also the dead-reckoning figures (still water, uniform current)")
    ap.add_argument("--rates", type=int, default=0, metavar="N",
                    help="also N interleaved repeats of nsb3 24 h: logging off / MCAP / dbd, default and Python path")
    ap.add_argument("--rates-only", action="store_true", help="only the --rates section")
    ap.add_argument("--memory-child", nargs=2, metavar=("DAYS", "RECORD"), help=argparse.SUPPRESS)
    ap.add_argument("--rate-child", help=argparse.SUPPRESS)
    ap.add_argument("--compile", action="store_true", help="also the compiled engine's first-run compile time")
    ap.add_argument("--compile-child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.compile_child:
        _compile_child()
        return 0
    if args.rate_child:
        print("%.3f %.3f" % _rate_once(args.rate_child))
        return 0
    if args.rates_only:
        rates(max(args.rates, 1))
        if args.compile:
            compile_cost()
        return 0
    if args.memory_child:
        r = int(args.memory_child[1])
        _memory_child(float(args.memory_child[0]), r if r > 1 else bool(r))
        return 0
    print(f"glider_speed on {__import__('os').cpu_count()} cores, {load()} (other processes slow the wall figures)")
    bench_nsb3(args.days)
    t11 = bench_table11(args.quick)
    step_study(None if args.quick else t11)
    if args.checks:
        dr_checks()
    if args.memory:
        memory()
    if args.rates:
        rates(args.rates)
    if args.compile:
        compile_cost()
    return 0


if __name__ == "__main__":
    sys.exit(main())
