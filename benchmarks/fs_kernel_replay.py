"""The flight software alone on comet's nsb3: µs of CPU per cycle, Python cycle vs the compiled one.

Why: the compiled glider cycle (issue 14) has ~7.5 µs per cycle in all; this says what the flight
software's share costs each way, without the driver. nsb3 is flown once with the Python runner,
keeping every cycle's readings and the flight software packed before it (``pack_fs``). Then the
recorded readings are replayed (process_time, best of ``--reps``): through ``FlightSoftware.cycle``
on a fresh flight software, and through ``fs_cycle`` in one compiled loop that stops at a WAKE (the
Python cycle flies that one, untimed, and the loop goes on from the packed state after it). The
compiled replay's final ``F`` must equal the packed Python flight software's (printed: it does, or
the timing means nothing).

    python benchmarks/fs_kernel_replay.py --hours 24 --reps 3
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from typing import Any
from pathlib import Path

import numpy as np

from drivers.environment import Environment
from drivers.state import StartState
from drivers.vehicle import comet
from simstack.control.kernel.cycle_k import WAKE, fs_cycle
from drivers.protocol import C_SIZE, READINGS
from simstack.control.kernel import fs_layout as FL
from simstack.control.kernel.pack_fs import new_event_buffer, pack_fs
from simstack.control.mission_file import load_mission
from simstack.geo import LocalFrame
from simstack.glidersim.runner import _start_flight_software, fly, make_driver
from simstack.jit import njit
from simstack.ocean import UniformCurrent

REPO = Path(__file__).resolve().parents[1]


def _flight_software() -> tuple:
    """A driver and nsb3's flight software as the runner builds them (comet, 45 m of water, battery 1.21 in)."""
    env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
    drv = make_driver(comet(), env, StartState(battpos_in=1.21))
    return drv, _start_flight_software(load_mission(str(REPO / "missions/comet/missions/nsb3.mi")), (), drv)


def _snapshot(a: Any) -> Any:
    """The packed arrays with a copy of ``F`` (pack_fs gives the flight software's own, which flies on)."""
    return dataclasses.replace(a, F=a.F.copy())


def record(hours: float) -> tuple[list[dict], np.ndarray, list]:
    """Fly nsb3: the readings of every cycle (dicts and rows of R) and the packed fs before each cycle."""
    drv, fs = _flight_software()
    readings, packs = [], []
    py_cycle = fs.cycle

    def cycle(s):
        readings.append(dict(s))
        packs.append(_snapshot(pack_fs(fs)))
        return py_cycle(s)

    fs.cycle = cycle
    fly(fs, driver=drv, max_mission_s=hours * 3600.0, record=False)
    packs.append(_snapshot(pack_fs(fs)))
    return readings, np.array([[s[k] for k in READINGS] for s in readings]), packs


@njit
def fly_readings(F: np.ndarray, RS: np.ndarray, C: np.ndarray, BK: np.ndarray, BS: np.ndarray, BD: np.ndarray,
                 EV: np.ndarray, i0: int) -> int:
    """fs_cycle over the rows RS[i0:] until one wakes: its index (len(RS) when none did). The events the
    kernel flies (the yo's inflections) are dropped: only the cycle's cost is measured."""
    for i in range(i0, RS.shape[0]):
        if fs_cycle(F, RS[i], C, BK, BS, BD, EV) == WAKE:
            return i
        F[FL.EV_LEN] = 0.0
    return RS.shape[0]


def replay_kernel(RS: np.ndarray, packs: list) -> tuple[float, int, int, bool]:
    """(CPU s in the compiled loop, cycles it flew, wakes, final F equals Python's)."""
    C = np.zeros(C_SIZE)
    EV = new_event_buffer()
    i, cpu, flown, wakes = 0, 0.0, 0, 0
    a = packs[0]
    F, BS = a.F.copy(), a.BS.copy()
    while i < len(RS):
        t0 = time.process_time()
        j = fly_readings(F, RS, C, a.BK, BS, a.BD, EV, i)
        cpu += time.process_time() - t0
        flown += j - i
        if j < len(RS):  # the Python cycle flies row j; go on from the packed state after it
            wakes += 1
            a = packs[j + 1]
            F, BS = a.F.copy(), a.BS.copy()
        i = j + 1
    last = packs[-1].F
    same = bool(np.all((F == last) | (np.isnan(F) & np.isnan(last))))
    return cpu, flown, wakes, same


def replay_python(readings: list[dict]) -> float:
    """CPU s of FlightSoftware.cycle over the recorded readings, on a fresh flight software."""
    _, fs = _flight_software()
    cycle = fs.cycle
    t0 = time.process_time()
    for s in readings:
        cycle(s)
    return time.process_time() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=24.0)
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args()
    readings, RS, packs = record(args.hours)
    n = len(readings)
    replay_kernel(RS[:50], packs[:51])  # compile (or load the cache) outside the timing
    ks, ps = [], []
    for _ in range(args.reps):  # interleaved: the machine's load hits both alike
        cpu, flown, wakes, same = replay_kernel(RS, packs)
        ks.append(cpu / flown * 1e6)
        ps.append(replay_python(readings) / n * 1e6)
    print(f"nsb3 {args.hours:g} h: {n} cycles, {flown} flown compiled, {wakes} WAKEs ({100.0 * wakes / n:.2f} %), "
          f"final F equal to Python's: {same}")
    for name, v in (("Python FlightSoftware.cycle", ps), ("compiled fs_cycle", ks)):
        v = sorted(v)
        print(f"  {name:28s} min {v[0]:7.3f}  median {v[len(v) // 2]:7.3f}  max {v[-1]:7.3f} us/cycle")
    print(f"  ratio (median): {sorted(ps)[len(ps) // 2] / sorted(ks)[len(ks) // 2]:.1f}x")


if __name__ == "__main__":
    main()
