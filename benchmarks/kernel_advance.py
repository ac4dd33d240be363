"""The compiled driver's ``send`` + ``advance`` per 4.9-s cycle against SimDriver's ``actuate`` + ``advance``.

Why: issue 14's budget is 7.45 us for a whole nsb3 cycle (flight software, sensing, driver, runner);
the Python driver's advance alone is ~34 us. This flies nsb3 (comet, 45 m of still water, as
benchmarks/glider_speed.py) with the Python runner, timing each ``actuate`` + ``advance`` of the Python
driver, and records every cycle's packed driver (after its sense) with the commands it took; then
replays those cycles through the kernel's ``send`` / ``advance`` (:mod:`drivers.kernel.advance_k`):

* ``kernel, called from Python``: one ``send`` (when commands changed) and one ``advance`` call per
  cycle from a Python loop (numba's dispatch of seven array arguments included);
* ``kernel, in a compiled loop``: every cycle's send / advance from one compiled loop, as the compiled
  cycle (``fly_cycles``) will call them.

CPU time (process_time) per cycle; each figure is min / median / max over the repeats, interleaved.

    PYTHONPATH=. python benchmarks/kernel_advance.py [hours=6] [repeats=5]
"""

from __future__ import annotations

import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from drivers.environment import Environment
from drivers.kernel import layout as L
from drivers.kernel.advance_k import advance, send
from drivers.kernel.pack import pack
from drivers.simdrvr import SimDriver
from drivers.state import StartState
from drivers.vehicle import comet
from drivers.protocol import COMMANDS, C_SIZE
from simstack.control.mission_file import load_mission
from simstack.geo import LocalFrame
from simstack.glidersim.runner import fly
from simstack.jit import njit, numba_enabled
from simstack.ocean import UniformCurrent

NSB3 = Path(__file__).resolve().parents[1] / "missions/comet/missions/nsb3.mi"


class Recorder:
    """The Python driver's sense / actuate / advance wrapped: each cycle's pack after its sense, the
    commands and step it took, and the CPU time its actuate + advance took."""

    def __init__(self, drv: SimDriver, keep: bool) -> None:
        self.drv, self.keep = drv, keep
        self.states: list = []
        self.C: list[np.ndarray] = []
        self.changed: list[np.ndarray] = []
        self.dt: list[float] = []
        self.python_s = 0.0
        self.cycles = 0
        self._sense, self._actuate, self._advance = drv.sense, drv.actuate, drv.advance
        drv.sense, drv.actuate, drv.advance = self.sense, self.actuate, self.advance

    def sense(self):
        s = self._sense()
        if self.keep:
            self.states.append(pack(self.drv))
            self.C.append(np.full(C_SIZE, math.nan))
            self.changed.append(np.zeros(C_SIZE, dtype=np.bool_))
        return s

    def actuate(self, commands) -> None:
        if self.keep:
            for k, v in commands.items():
                self.C[-1][COMMANDS.index(k)], self.changed[-1][COMMANDS.index(k)] = v, True
        t0 = time.process_time()
        self._actuate(commands)
        self.python_s += time.process_time() - t0

    def advance(self, dt: float) -> None:
        t0 = time.process_time()
        self._advance(dt)
        self.python_s += time.process_time() - t0
        self.cycles += 1
        if self.keep:
            self.dt.append(dt)


def fly_nsb3(hours: float, keep: bool) -> Recorder:
    """nsb3 for ``hours`` with the runner, record off; the driver's calls recorded / timed."""
    env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
    drv = SimDriver(comet(), env, StartState(battpos_in=1.21))
    rec = Recorder(drv, keep)
    fly(load_mission(NSB3), driver=drv, max_mission_s=hours * 3600.0, record=False)
    return rec


@njit
def replay(Ds: np.ndarray, P: np.ndarray, TA: np.ndarray, TF: np.ndarray, PLANs: np.ndarray, Qs: np.ndarray,
           Cs: np.ndarray, changed: np.ndarray, dts: np.ndarray) -> int:
    """Every recorded cycle's send (when something changed) and advance, in one compiled loop; WAKEs."""
    wakes = 0
    for i in range(Ds.shape[0]):
        any_changed = False
        for k in range(changed.shape[1]):
            any_changed = any_changed or changed[i, k]
        if any_changed:
            wakes += send(Ds[i], P, Qs[i], Cs[i], changed[i])
        wakes += advance(Ds[i], P, TA, TF, PLANs[i], Qs[i], dts[i])
    return wakes


def kernel_from_python(rec: Recorder) -> float:
    """CPU s of the kernel's send / advance called once per cycle from Python (fresh copies)."""
    work = [(a.D.copy(), a.PLAN.copy(), a.Q.copy()) for a in rec.states]
    P, TA, TF = rec.states[0].P, rec.states[0].TA, rec.states[0].TF
    t0 = time.process_time()
    for (D, PLAN, Q), C, ch, dt in zip(work, rec.C, rec.changed, rec.dt):
        if ch.any():
            send(D, P, Q, C, ch)
        advance(D, P, TA, TF, PLAN, Q, dt)
    return time.process_time() - t0


def kernel_compiled_loop(rec: Recorder) -> tuple[float, int]:
    """CPU s of the kernel's send / advance from one compiled loop over every cycle; WAKEs."""
    n = len(rec.dt)
    Ds = np.stack([a.D for a in rec.states[:n]])
    PLANs = np.stack([a.PLAN for a in rec.states[:n]])
    Qs = np.stack([a.Q for a in rec.states[:n]])
    a0 = rec.states[0]
    Cs, ch, dts = np.stack(rec.C[:n]), np.stack(rec.changed[:n]), np.array(rec.dt)
    t0 = time.process_time()
    wakes = replay(Ds, a0.P, a0.TA, a0.TF, PLANs, Qs, Cs, ch, dts)
    return time.process_time() - t0, wakes


def spread(us: list[float]) -> str:
    return f"{min(us):6.2f} / {statistics.median(us):6.2f} / {max(us):6.2f} us"


def main() -> None:
    hours = float(sys.argv[1]) if len(sys.argv) > 1 else 6.0
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    rec = fly_nsb3(hours, keep=True)
    n = len(rec.dt)
    kernel_compiled_loop(rec)  # compile (or load the cache) and warm up
    kernel_from_python(rec)
    py, kp, kl = [], [], []
    wakes = 0
    for _ in range(repeats):
        r = fly_nsb3(hours, keep=False)
        py.append(r.python_s / r.cycles * 1e6)
        kp.append(kernel_from_python(rec) / n * 1e6)
        s, wakes = kernel_compiled_loop(rec)
        kl.append(s / n * 1e6)
    print(f"nsb3 {hours:g} h: {n} cycles, numba {'on' if numba_enabled() else 'OFF'}, load "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores, {repeats} repeats (min / median / max per cycle)")
    print(f"  Python actuate + advance        {spread(py)}")
    print(f"  kernel, called from Python      {spread(kp)}   ({statistics.median(py) / statistics.median(kp):.1f}x)")
    print(f"  kernel, in a compiled loop      {spread(kl)}   ({statistics.median(py) / statistics.median(kl):.1f}x)"
          f", {wakes} wakes")
    assert wakes == 0 and rec.states[0].D.shape == (L.D_SIZE,)


if __name__ == "__main__":
    main()
