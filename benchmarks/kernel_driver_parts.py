"""What the compiled driver's parts cost per call, beside the Python driver's methods they mirror.

    python benchmarks/kernel_driver_parts.py [--calls N]

Why: the compiled cycle (docs/kernel.md) has ~7.45 us per 4.47-s cycle for everything; this prints,
from a real nsb3 state (comet, 45 m of water, 700 cycles in), the ns per call of the glide
(``flight``, ``steady_transient``), the current (``current_at``) and ``sense`` run in a compiled
loop, the same Python methods, and ``pack`` / ``unpack`` (paid on every cycle handed back to
Python). Each figure is min / median / max of 5 runs; the machine's load is printed with them.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from typing import Any, Callable

import numpy as np

from drivers.environment import Environment
from drivers.kernel import layout as L
from drivers.kernel.current_k import current_at
from drivers.kernel.glide_k import flight, steady_transient
from drivers.kernel.pack import pack, unpack
from drivers.kernel.sense_k import sense
from drivers.simdrvr import SimDriver
from drivers.state import StartState
from drivers.vehicle import comet
from simstack.control.mission_file import load_mission
from simstack.geo import LocalFrame
from simstack.glidersim.runner import _latency_and_overrun, _start_flight_software
from simstack.jit import njit
from simstack.ocean import UniformCurrent
from simstack.resources import REPO_ROOT


@njit
def _loop_flight(D: np.ndarray, P: np.ndarray, TA: np.ndarray, TF: np.ndarray, n: int) -> float:
    s, p = 0.0, D[L.PITCH]
    for k in range(n):
        flight(D, P, TA, TF, p + k * 1e-12, D[L.Z], D[L.PUMP_POS])
        s += D[L.W]
    return s


@njit
def _loop_transient(D: np.ndarray, P: np.ndarray, TA: np.ndarray, TF: np.ndarray, n: int) -> float:
    s, p = 0.0, D[L.PITCH]
    for k in range(n):
        s += steady_transient(D, P, TA, TF, 1.0, D[L.PUMP_POS] - 1.0, p, p + 1e-3 + k * 1e-12,
                              D[L.FIN_POS], D[L.FIN_POS])[0]
    return s


@njit
def _loop_current(D: np.ndarray, P: np.ndarray, PLAN: np.ndarray, n: int) -> float:
    s, t = 0.0, D[L.T]
    for _ in range(n):
        current_at(D, P, PLAN, t + 0.5, t, D[L.Z])
        s += D[L.UC]
    return s


@njit
def _loop_sense(D: np.ndarray, P: np.ndarray, R: np.ndarray, n: int) -> float:
    s = 0.0
    for _ in range(n):
        D[L.T] += 1.0
        sense(D, P, R)
        s += R[0]
    return s


def _nsb3_driver(cycles: int = 700) -> SimDriver:
    env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
    drv = SimDriver(comet(), env, StartState(battpos_in=1.21))
    _, overrun = _latency_and_overrun(drv, None, None)
    fs = _start_flight_software(load_mission(REPO_ROOT / "missions" / "comet" / "missions" / "nsb3.mi"), (), drv)
    sent: dict[str, float] = {}
    for _ in range(cycles):
        cmds = fs.cycle(drv.sense())
        changed = {k: v for k, v in cmds.items() if sent.get(k) != v}
        sent.update(changed)
        if changed:
            drv.actuate(changed)
        drv.advance(fs.u_cycle_time + overrun)
    return drv


def _ns(f: Callable[[], Any], n: int) -> tuple[float, float, float]:
    """(min, median, max) ns per call of ``f`` run ``n`` times, 5 runs."""
    runs = []
    for _ in range(5):
        t0 = time.perf_counter()
        f()
        runs.append((time.perf_counter() - t0) / n * 1e9)
    return min(runs), statistics.median(runs), max(runs)


def _py_loop(method: Callable[..., Any], args: tuple[Any, ...], n: int) -> Callable[[], None]:
    def run() -> None:
        for _ in range(n):
            method(*args)
    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=200_000, help="calls per compiled run (default 200000)")
    n = ap.parse_args().calls
    drv = _nsb3_driver()
    a = pack(drv)
    R = np.zeros(22)
    D, P, TA, TF, PLAN = a.D.copy(), a.P, a.TA, a.TF, a.PLAN.copy()
    p, fin, pos = drv.pitch, drv.fin.position, drv.pump.position
    npy = max(n // 20, 1000)
    rows: list[tuple[str, Callable[[int], Any], Callable[[], None]]] = [
        ("flight", lambda k: _loop_flight(D, P, TA, TF, k), _py_loop(drv._flight, (p, drv.z, pos), npy)),
        ("steady_transient", lambda k: _loop_transient(D, P, TA, TF, k),
         _py_loop(drv._steady_transient, (1.0, pos - 1.0, p, p + 1e-3, fin, fin), npy)),
        ("current_at", lambda k: _loop_current(D, P, PLAN, k), _py_loop(drv._current_at, (drv.t + 0.5, drv.t, drv.z), npy)),
        ("sense", lambda k: _loop_sense(D, P, R, k), _py_loop(drv.sense, (), npy)),
    ]
    for _, kernel, _ in rows:
        kernel(1)  # compiled (or loaded from numba's cache) before timing
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs; ns per call, min / median / max of 5")
    for name, kernel, python in rows:
        k = _ns(lambda: kernel(n), n)
        py = _ns(python, npy)
        print(f"{name:18s} kernel {k[0]:6.0f} / {k[1]:6.0f} / {k[2]:6.0f}   Python {py[0]:6.0f} / {py[1]:6.0f} / "
              f"{py[2]:6.0f}   x{py[1] / k[1]:.0f}")
    m = 2000
    for name, f in (("pack", lambda: [pack(drv) for _ in range(m)]),
                    ("pack into", lambda: [pack(drv, into=a) for _ in range(m)]),
                    ("unpack", lambda: [unpack(a, drv) for _ in range(m)])):
        r = _ns(f, m)
        print(f"{name:18s} {r[0] / 1e3:6.1f} / {r[1] / 1e3:6.1f} / {r[2] / 1e3:6.1f} us")


if __name__ == "__main__":
    main()
