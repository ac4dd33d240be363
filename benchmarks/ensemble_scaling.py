"""How the ensemble scales with Dask workers: glider-hours per wall-minute on 1 and 2 workers.

    python benchmarks/ensemble_scaling.py [--members 8] [--repeats 2] [--workers 1,2] [--max-hours H]
                                          [--spec missions/ensemble_table11.toml]
    python benchmarks/ensemble_scaling.py --simple 1000    # vectorised vs scalar Simple Simulator, one process

The plan and the DR list are made once; then, interleaved (1, 2, 1, 2, ...
workers), a fresh LocalCluster is started, warmed up (the worker plugin: the
simulators imported and flown two minutes), and the members are timed from
submission to the last result. Prints per run the aggregate glider-hours per
wall-minute and members per minute (and the CPU the workers got: on a shared
machine the wall-clock ratio is bounded by the cores the others leave free,
while glider-hours per worker CPU-minute shows whether a member costs more on
more workers), then min / median / max per worker count
and the ratio of the medians (goal on a 2-core machine: >= 1.7x). ``--simple N``
instead times the Simple Simulator on ``missions/ensemble_table11_simple.toml``
in this process: N members vectorised (one numpy batch) against 20 members
flown one by one, members per second and the ratio. The machine
load (``os.getloadavg``) is printed before and after: other work on the
machine takes cores from the workers.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from simstack.ensemble.members import prepare  # noqa: E402
from simstack.ensemble.runner import dask_client, run_members, warm_workers  # noqa: E402
from simstack.ensemble.spec import load_spec  # noqa: E402
from simstack.ensemble.store import MemberStore  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spec", default=str(ROOT / "missions" / "ensemble_table11.toml"))
    ap.add_argument("--members", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--workers", default="1,2", help="worker counts, comma separated (default 1,2)")
    ap.add_argument("--max-hours", type=float, default=None, help="cut each flight at this many mission hours")
    ap.add_argument("--simple", type=int, default=0, metavar="N",
                    help="time N Simple-Simulator members vectorised against the scalar path instead")
    args = ap.parse_args()
    if args.simple:
        return simple(args.simple)
    counts = [int(w) for w in args.workers.split(",")]
    spec = load_spec(args.spec)
    if args.max_hours:
        spec = dataclasses.replace(spec, max_hours=args.max_hours)
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())} on {os.cpu_count()} cores")
    t = time.perf_counter()
    shared = prepare(spec, say=lambda m: print(f"  {m}"))
    print(f"plan + DR list once: {time.perf_counter() - t:.1f} s; {args.members} members per run, "
          f"{spec.simulator} simulator, spec {args.spec}")
    inputs = spec.member_inputs(args.members)
    rate: dict[int, list[float]] = {w: [] for w in counts}
    mpm: dict[int, list[float]] = {w: [] for w in counts}
    per_cpu: dict[int, list[float]] = {w: [] for w in counts}
    for rep in range(args.repeats):
        for w in counts:
            with dask_client(workers=w) as client, tempfile.TemporaryDirectory() as tmp:
                warm_workers(client).result()  # warm before the clock starts
                run = run_members(client, inputs, shared, MemberStore(tmp), progress=False)
            hours = sum(r["result"]["mission_hours"] for r in run.records if r["result"]["error"] is None)
            cpu = sum(r["result"]["cpu_s"] for r in run.records)
            per_cpu[w].append(hours / (cpu / 60.0))
            g = hours / (run.wall_s / 60.0)
            m = len(run.records) / (run.wall_s / 60.0)
            rate[w].append(g)
            mpm[w].append(m)
            print(f"run {rep + 1}, {w} worker(s): {run.completed}/{len(run.records)} members, {hours:.1f} glider-h "
                  f"in {run.wall_s:.1f} s -> {g:.0f} glider-h/wall-min, {m:.1f} members/min; "
                  f"{cpu / run.wall_s:.2f} cores busy, {per_cpu[w][-1]:.0f} glider-h per worker CPU-min "
                  f"(load {os.getloadavg()[0]:.2f})")
    print("\nworkers  glider-h per wall-min (min / median / max)   members per min (median)   glider-h per CPU-min")
    for w in counts:
        print(f"{w:7d}  {min(rate[w]):8.0f} / {statistics.median(rate[w]):8.0f} / {max(rate[w]):8.0f}"
              f"          {statistics.median(mpm[w]):8.1f}                  {statistics.median(per_cpu[w]):8.0f}")
    if len(counts) >= 2:
        a, b = counts[0], counts[-1]
        ratio = statistics.median(rate[b]) / statistics.median(rate[a])
        print(f"ratio {b} / {a} workers (medians): {ratio:.2f}x   (goal on 2 cores: >= 1.7x)")
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return 0


def simple(n: int) -> int:
    """Vectorised against scalar Simple Simulator on the Table XI DR list (same members, same results)."""
    import numpy as np

    from simstack.ensemble.members import run_batch, run_member

    spec = load_spec(ROOT / "missions" / "ensemble_table11_simple.toml")
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())} on {os.cpu_count()} cores")
    shared = prepare(spec, say=lambda m: print(f"  {m}"))
    inputs = spec.member_inputs(n)
    k = min(n, 20)
    t = time.perf_counter()
    scalar = [run_member(m, shared) for m in inputs[:k]]
    ts = (time.perf_counter() - t) / k
    t = time.perf_counter()
    batch = run_batch(inputs, shared)
    tv = (time.perf_counter() - t) / n
    diff = max(abs(a["end_x_m"] - b["end_x_m"]) + abs(a["end_y_m"] - b["end_y_m"]) for a, b in zip(scalar, batch))
    hours = float(np.mean([r["mission_hours"] for r in batch]))
    print(f"scalar:     {1 / ts:8.1f} members/s ({k} members, {ts * 1000:.0f} ms each, {hours / ts * 60:.0f} "
          f"glider-h per wall-min)")
    print(f"vectorised: {1 / tv:8.1f} members/s ({n} members in one batch, {tv * 1000:.1f} ms each, "
          f"{hours / tv * 60:.0f} glider-h per wall-min)")
    print(f"ratio: {ts / tv:.1f}x; largest end-point difference over the {k} compared members: {diff:.2e} m")
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
