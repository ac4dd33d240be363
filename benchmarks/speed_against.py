"""Glider Simulator speed of this tree against an earlier commit: interleaved, same machine, same run.

Why: "the mission-h/min benchmark does not drop" can only be judged against
the code as it was, measured beside the code as it is: this machine's speed
drifts by 10 % and more with its load, so figures from another day or
another run say little. This script extracts REV (``git archive``) into a
temporary folder and flies comet's ``nsb3.mi`` (comet, 45 m of water, still
water, from comet's trim battery position) in a fresh child process per run,
alternating REV and this tree, and reports CPU microseconds per 4.47-s
control cycle and mission-hours per CPU-minute (one core), min / median /
max, and the ratio of the medians.

Each child imports the tree it measures and nothing else (``sys.path``), so
both sides fly their own code; both use this interpreter and its packages.

Run: ``python benchmarks/speed_against.py REV [--pairs 5] [--hours 24] [--record]``
(REV: any commit, e.g. ``2fafef9``, the start of the structure refactor).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: the child: fly nsb3 from the tree given, print cycles and CPU seconds of the flight alone
CHILD = r"""
import json, sys, time
root, hours, record = sys.argv[1], float(sys.argv[2]), sys.argv[3] == "1"
sys.path.insert(0, root)
from drivers.environment import Environment
from drivers.state import StartState
from drivers.vehicle import comet
from simstack.control.mission_file import load_mission
from simstack.geo import LocalFrame
from simstack.glidersim.runner import fly
from simstack.ocean import UniformCurrent
env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
mission = load_mission(root + "/missions/comet/missions/nsb3.mi")
t0 = time.process_time()
r = fly(mission, vehicle=comet(), environment=env, start=StartState(battpos_in=1.21),
        max_mission_s=hours * 3600.0, record=record)
cpu = time.process_time() - t0
print(json.dumps({"cycles": r.summary()["cycles"], "cpu_s": cpu}))
"""


def fly_once(tree: Path, hours: float, record: bool) -> dict[str, float]:
    """One flight in a fresh child process: cycles and CPU s."""
    out = subprocess.run([sys.executable, "-c", CHILD, str(tree), str(hours), "1" if record else "0"],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def extract(rev: str, into: Path) -> Path:
    """REV's tree (``git archive``) under ``into``."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev], capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return into


def stats(runs: list[dict[str, float]], hours: float) -> tuple[list[float], list[float]]:
    """(µs per cycle, mission-h per CPU-minute) of each run."""
    us = [r["cpu_s"] / r["cycles"] * 1e6 for r in runs]
    rate = [hours * 60.0 / r["cpu_s"] for r in runs]
    return us, rate


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rev", help="the earlier commit (anything git names: a hash, a tag, HEAD~3)")
    ap.add_argument("--pairs", type=int, default=5, help="interleaved pairs of runs (default 5)")
    ap.add_argument("--hours", type=float, default=24.0, help="mission hours of nsb3 per run (default 24)")
    ap.add_argument("--record", action="store_true", help="record every cycle (default: record=False)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="simstack-rev-") as tmp:
        old = extract(a.rev, Path(tmp))
        runs: dict[str, list[dict[str, float]]] = {a.rev: [], "this tree": []}
        for k in range(a.pairs):
            for name, tree in ((a.rev, old), ("this tree", ROOT)):
                runs[name].append(fly_once(tree, a.hours, a.record))
            print(f"pair {k + 1}/{a.pairs} done", file=sys.stderr)
    cycles = {name: {r["cycles"] for r in rs} for name, rs in runs.items()}
    print(f"nsb3 {a.hours:g} mission-h, record={a.record}, {a.pairs} interleaved pairs, one core (CPU time)")
    print(f"{'tree':>12}  {'cycles':>7}  {'us/cycle min/median/max':>26}  {'mission-h/CPU-min median':>24}")
    med = {}
    for name, rs in runs.items():
        us, rate = stats(rs, a.hours)
        med[name] = statistics.median(us)
        print(f"{name:>12}  {'/'.join(map(str, sorted(cycles[name]))):>7}  "
              f"{min(us):8.1f} /{med[name]:6.1f} /{max(us):6.1f}  {statistics.median(rate):24.0f}")
    print(f"this tree / {a.rev}: {med['this tree'] / med[a.rev]:.3f} x the time per cycle "
          f"({(med['this tree'] / med[a.rev] - 1.0) * 100.0:+.1f} % CPU per cycle)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
