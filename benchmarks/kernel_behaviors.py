"""The compiled behaviours step against the Python one: microseconds per nsb3 cycle.

Why: issue 14's budget is 7.45 us for a whole 4.47-s cycle (driver, flight software, runner); the
behaviours are one part of the flight software's share. This flies nsb3 (comet, 45 m of water,
``StartState(battpos_in=1.21)``) with the Python runner, keeps the packed arrays of every cycle's
behaviours step (F, BK, BS, BD) and the time the Python ``FlightSoftware._behaviors_step`` took, then
runs :func:`simstack.control.kernel.behaviors_k.behaviors_step` on copies of the same arrays, N
interleaved repeats. Printed: us per cycle for both (min / median / max over the repeats, CPU time)
and the ratio, and the share of cycles the kernel wakes on.

Run: ``python benchmarks/kernel_behaviors.py [--hours 6] [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from drivers.environment import Environment  # noqa: E402
from drivers.state import StartState  # noqa: E402
from drivers.vehicle import comet  # noqa: E402
from simstack.control.flight import FlightSoftware  # noqa: E402
from simstack.control.kernel.behaviors_k import WAKE, behaviors_step  # noqa: E402
from simstack.control.kernel.pack_fs import new_event_buffer, pack_fs  # noqa: E402
from simstack.control.mission_file import load_mission  # noqa: E402
from simstack.geo import LocalFrame  # noqa: E402
from simstack.glidersim.runner import fly  # noqa: E402
from simstack.jit import njit  # noqa: E402
from simstack.ocean import UniformCurrent  # noqa: E402


def _record(hours: float) -> tuple[list, list[float]]:
    """Fly nsb3: every cycle's packed arrays before its behaviours step, and each Python step's CPU s."""
    cases, py_s = [], []
    python_step = FlightSoftware._behaviors_step

    def timed(fs: FlightSoftware) -> None:
        a = pack_fs(fs)
        cases.append((a.F.copy(), a.BK, a.BS, a.BD))  # (a.F is fs.F, which flies on)
        t0 = time.process_time()
        python_step(fs)
        py_s.append(time.process_time() - t0)

    FlightSoftware._behaviors_step = timed  # type: ignore[method-assign]
    try:
        env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
        fly(load_mission(str(ROOT / "missions/comet/missions/nsb3.mi")), vehicle=comet(), environment=env,
            start=StartState(battpos_in=1.21), max_mission_s=hours * 3600.0, record=False)
    finally:
        FlightSoftware._behaviors_step = python_step  # type: ignore[method-assign]
    return cases, py_s


def _kernel_us(cases: list) -> tuple[float, int]:
    """us per call of the kernel over fresh copies of every cycle's arrays (the copies are not timed)."""
    work = [(F.copy(), BK, BS.copy(), BD) for F, BK, BS, BD in cases]
    EV = new_event_buffer()  # (each F copy counts its own events from 0)
    t0 = time.process_time()
    wakes = 0
    for F, BK, BS, BD in work:
        wakes += behaviors_step(F, BK, BS, BD, EV) == WAKE
    return (time.process_time() - t0) / len(work) * 1e6, wakes


@njit
def _loop(FS: np.ndarray, BK: np.ndarray, BSS: np.ndarray, BD: np.ndarray, EV: np.ndarray) -> int:
    """behaviors_step on every row of FS / BSS inside compiled code (no dispatch per call): the cost
    as the compiled cycle pays it."""
    wakes = 0
    for i in range(FS.shape[0]):
        wakes += behaviors_step(FS[i], BK, BSS[i], BD, EV)
    return wakes


@njit
def _hot(FS: np.ndarray, BK: np.ndarray, BSS: np.ndarray, BD: np.ndarray, EV: np.ndarray, k: int) -> int:
    """behaviors_step ``k`` times on each cycle's arrays in one working copy (in cache, as in the
    compiled cycle; a call on arrays a call already stepped takes the same path, the clock not having
    moved)."""
    wakes = 0
    F = FS[0].copy()
    BS = BSS[0].copy()
    for i in range(FS.shape[0]):
        F[:] = FS[i]
        BS[:] = BSS[i]
        for _ in range(k):
            wakes += behaviors_step(F, BK, BS, BD, EV)
    return wakes


def _hot_us(cases: list, k: int = 50) -> float:
    FS = np.stack([c[0] for c in cases])
    BSS = np.stack([c[2] for c in cases])
    t0 = time.process_time()
    _hot(FS, cases[-1][1], BSS, cases[-1][3], new_event_buffer(), k)
    return (time.process_time() - t0) / (len(cases) * k) * 1e6


def _in_kernel_us(cases: list) -> float:
    """us per cycle of :func:`_loop` over copies of every cycle's F and BS (BK, BD: the last cycle's;
    the behaviours only read BD, and the waypoints are in it from the first cycle on)."""
    FS = np.stack([c[0] for c in cases])
    BSS = np.stack([c[2] for c in cases])
    t0 = time.process_time()
    _loop(FS, cases[-1][1], BSS, cases[-1][3], new_event_buffer())
    return (time.process_time() - t0) / len(cases) * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hours", type=float, default=6.0, help="mission hours of nsb3 (default 6)")
    ap.add_argument("--repeats", type=int, default=5, help="interleaved repeats (default 5)")
    a = ap.parse_args()
    cases, py_s = _record(a.hours)
    _kernel_us(cases[:10])  # compile (or load the cache) outside the timing
    n = len(cases)
    _in_kernel_us(cases[:10])
    _hot_us(cases[:10])
    ks, ps, ins, hot = [], [], [], []
    for _ in range(a.repeats):
        k, wakes = _kernel_us(cases)
        ks.append(k)
        ins.append(_in_kernel_us(cases))
        hot.append(_hot_us(cases))
        ps.append(sum(py_s) / n * 1e6)  # the Python step timed in flight (one sample; shown for the ratio)
    fmt = lambda v: f"{min(v):.3f} / {statistics.median(v):.3f} / {max(v):.3f}"  # noqa: E731
    print(f"nsb3 {a.hours:g} h: {n} cycles, the kernel wakes on {wakes} ({100.0 * wakes / n:.2f} %)")
    print(f"behaviours step, us per cycle (min / median / max of {a.repeats}, CPU time):")
    print(f"  Python  {fmt(ps)}")
    print(f"  kernel  {fmt(ks)}   called from Python (numba; SIMSTACK_NO_NUMBA=1: uncompiled)")
    print(f"  kernel  {fmt(ins)}   called in a compiled loop over every cycle's arrays (memory cold)")
    print(f"  kernel  {fmt(hot)}   called in a compiled loop, arrays in cache (as in the compiled cycle)")
    print(f"  ratio   {statistics.median(ps) / statistics.median(ks):.1f}x from Python, "
          f"{statistics.median(ps) / statistics.median(ins):.1f}x in the loop")


if __name__ == "__main__":
    main()
