"""The driver alone on comet's nsb3: µs of CPU per 4.47-s cycle, flight software taken out.

Why: the mission-h/min benchmark (``glider_speed.py``) times the flight software and the driver
together, and on a shared machine its noise (±2 µs per cycle) hides a driver change of a few
µs. This flies nsb3 once with a driver that records every call the flight software makes on
it (the command latency, ``actuate``, ``advance``), then replays exactly those calls on fresh
drivers and times only them (process_time, best of ``--reps``). The replayed truth is the
flown truth: it prints both end states' digest (they must match), so a speed change that moved
the physics shows at once.

    python benchmarks/driver_replay_nsb3.py --hours 24 --reps 3
"""

from __future__ import annotations

import argparse
import hashlib
import time
from pathlib import Path

from drivers.environment import Environment
from drivers.simdrvr import SimDriver
from drivers.state import StartState
from drivers.vehicle import comet
from simstack.control.mission_file import load_mission
from simstack.geo import LocalFrame
from simstack.glidersim.runner import fly
from simstack.ocean import UniformCurrent

REPO = Path(__file__).resolve().parents[1]


class RecordingDriver(SimDriver):
    """A SimDriver that notes the calls the runner makes on it, in order."""

    def __init__(self, *args, **kwargs) -> None:
        self.calls: list[tuple[str, object]] = []
        super().__init__(*args, **kwargs)

    def set_command_latency(self, latency_s: float) -> None:
        self.calls.append(("latency", latency_s))
        super().set_command_latency(latency_s)

    def actuate(self, commands) -> None:
        self.calls.append(("actuate", dict(commands)))
        super().actuate(commands)

    def advance(self, dt_s: float, schedule=()) -> None:
        self.calls.append(("advance", (dt_s, tuple(schedule))))
        super().advance(dt_s, schedule)


def truth_digest(drv: SimDriver) -> str:
    """The end state's bits (time, position, heading, pitch, speed) as a short hash."""
    state = (drv.t, drv.x, drv.y, drv.z, drv.psi, drv.pitch, drv.U, drv.pump.position, drv.fin.position)
    return hashlib.sha256("".join(float(v).hex() for v in state).encode()).hexdigest()[:12]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hours", type=float, default=24.0, help="mission hours flown and replayed (default 24)")
    ap.add_argument("--reps", type=int, default=3, help="replays; the best is printed (default 3)")
    args = ap.parse_args(argv)
    env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
    start = StartState(battpos_in=1.21)
    rec = RecordingDriver(comet(), env, start)
    fly(load_mission(REPO / "missions" / "comet" / "missions" / "nsb3.mi"), driver=rec,
        max_mission_s=args.hours * 3600.0, record=False)
    cycles = sum(1 for kind, _ in rec.calls if kind == "advance")
    best = float("inf")
    for _ in range(max(1, args.reps)):
        drv = SimDriver(comet(), env, start)
        t0 = time.process_time()
        for kind, arg in rec.calls:
            if kind == "advance":
                drv.advance(*arg)
            elif kind == "actuate":
                drv.actuate(arg)
            else:
                drv.set_command_latency(arg)
        best = min(best, time.process_time() - t0)
    flown, replayed = truth_digest(rec), truth_digest(drv)
    print(f"nsb3 {args.hours:g} h: {cycles} cycles, driver {best / cycles * 1e6:.2f} µs/cycle CPU "
          f"(best of {args.reps}); truth flown {flown}, replayed {replayed}"
          + ("" if flown == replayed else "  MISMATCH: the replay did not reproduce the flight"))
    return 0 if flown == replayed else 1


if __name__ == "__main__":
    raise SystemExit(main())
