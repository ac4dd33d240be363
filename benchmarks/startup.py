"""Whole-process CPU and peak memory of the everyday commands (issue 14's start-up figures).

Each command runs as a fresh process, interleaved with the others, ``--repeat``
times; its user+system CPU and maximum RSS come from ``os.wait4`` (the same
numbers ``/usr/bin/time -v`` prints; a child's waited-for children, e.g. the
telemetry sidecar, are included). Prints min / median / max per command and the
issue's target. The machine's load average is printed too: on a shared 2-core
machine the CPU figures rise with it (cache and frequency contention).

    python benchmarks/startup.py              # 3 rounds, paper included
    python benchmarks/startup.py --repeat 5 --no-paper
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NSB3 = str(ROOT / "missions/comet/missions/nsb3.mi")
TABLE11 = str(ROOT / "missions/table11.toml")

#: label -> (argv after ``python -m simstack``, CPU target s or None, RSS target MiB or None)
COMMANDS: dict[str, tuple[list[str], float | None, float | None]] = {
    "--help": (["--help"], 0.3, None),
    "run nsb3 1 h, logging off": (["run", NSB3, "--max-hours", "1", "--no-mcap", "--no-zenoh"], 0.5, None),
    "run nsb3 1 h, MCAP only": (["run", NSB3, "--max-hours", "1", "--no-zenoh"], None, None),
    "run nsb3 1 h, default (MCAP + Zenoh)": (["run", NSB3, "--max-hours", "1"], None, None),
    "plan table11": (["plan", TABLE11], 1.0, 250.0),
    "paper (Zenoh + MCAP)": (["paper", "--scenario", TABLE11, "--out", "{tmp}/paper"], None, 400.0),
}


def measure(argv: list[str], cwd: str) -> tuple[float, float, float]:
    """(CPU s, wall s, max RSS MiB) of one ``python -m simstack ARGV`` process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "simstack", *argv], cwd=cwd,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _pid, status, ru = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
    if proc.returncode != 0:
        raise SystemExit(f"simstack {' '.join(argv)} exited {proc.returncode}: {err.strip()[-300:]}")
    return ru.ru_utime + ru.ru_stime, wall, ru.ru_maxrss / 1024.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="rounds (default 3)")
    ap.add_argument("--no-paper", action="store_true", help="skip `simstack paper` (~10 s a round)")
    args = ap.parse_args()
    labels = [k for k in COMMANDS if not (args.no_paper and k.startswith("paper"))]
    res: dict[str, list[tuple[float, float, float]]] = {k: [] for k in labels}
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        measure(["plan", TABLE11], tmp)  # numba's on-disk cache filled, file cache warm: not counted
        for _ in range(args.repeat):
            for k in labels:
                argv = [a.replace("{tmp}", tmp) for a in COMMANDS[k][0]]
                res[k].append(measure(argv, tmp))
    load1 = os.getloadavg()[0]
    print(f"simstack start-up, {args.repeat} interleaved rounds, load average {load0:.1f} -> {load1:.1f}, "
          f"{os.cpu_count()} CPUs, Python {sys.version.split()[0]}")
    print(f"{'command':38s} {'CPU s min/med/max':>20s} {'target':>7s} {'wall s med':>10s} "
          f"{'max RSS MiB min/med/max':>24s} {'target':>7s}")
    for k in labels:
        cpu, wall, rss = zip(*res[k])
        cpu_t, rss_t = COMMANDS[k][1], COMMANDS[k][2]
        fmt3 = lambda xs, f: "/".join(f.format(x) for x in (min(xs), statistics.median(xs), max(xs)))  # noqa: E731
        print(f"{k:38s} {fmt3(cpu, '{:.2f}'):>20s} {'' if cpu_t is None else f'<={cpu_t:g}':>7s} "
              f"{statistics.median(wall):10.2f} {fmt3(rss, '{:.0f}'):>24s} "
              f"{'' if rss_t is None else f'<={rss_t:g}':>7s}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
