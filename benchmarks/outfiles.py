"""What an atomic output file costs (simstack.outfiles): durable (fsync file and folder) or renamed only.

Why: a campaign's ``state.json`` (once a leg) and an ensemble's ``plan.json`` (once) are written durable;
member files (one per member, thousands with ``--vectorised``) are renamed atomically without fsync,
because the fsyncs cost an order of magnitude more per file. Prints ms per file for both, and for the
plain temp-file-and-rename the store used before, on the file system of ``--dir`` (default: a temp dir).

    python benchmarks/outfiles.py --files 500
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from simstack.outfiles import atomic_write_json

#: a Simple Simulator member's record (the size and shape of members/m000000.json)
RECORD = {"inputs": {"member": 0, "perturbation_seed": 2029167940, "phase_offset_rad": 0.03, "amplitude_factor": 0.99,
                     "delay_s": 0.0, "start_dx_m": 0.0, "start_dy_m": 0.0, "current_correction": False,
                     "vehicle": {}, "study": "29ea08858ed1"},
          "result": {k: 12345.678901234 for k in ("end_x_m", "end_y_m", "end_dr_x_m", "end_dr_y_m", "dr_error_m",
                                                  "end_t_s", "arrival_t_s", "arrival_x_m", "arrival_y_m",
                                                  "goal_error_m", "arrival_error_m", "surfacings",
                                                  "mission_hours", "wall_s", "cpu_s")} | {"error": None}}


def _plain(p: Path) -> None:
    tmp = p.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(RECORD), encoding="utf-8")
    os.replace(tmp, p)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--files", type=int, default=500)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--dir", help="folder to write in (default: a new temp dir)")
    a = ap.parse_args()
    d = Path(a.dir) if a.dir else Path(tempfile.mkdtemp(prefix="simstack-outfiles-"))
    ways = {"durable (fsync file + folder)": lambda p: atomic_write_json(p, RECORD),
            "renamed only (durable=False)": lambda p: atomic_write_json(p, RECORD, durable=False),
            "plain temp + rename (before)": _plain}
    ms: dict[str, list[float]] = {k: [] for k in ways}
    for r in range(a.rounds):  # interleaved, fresh names each time (ext4 flushes a rename over an old file)
        for i, (label, write) in enumerate(ways.items()):
            t = time.perf_counter()
            for j in range(a.files):
                write(d / f"r{r}w{i}m{j:06d}.json")
            ms[label].append((time.perf_counter() - t) / a.files * 1e3)
    print(f"{a.files} member files x {a.rounds} rounds in {d} (load average {os.getloadavg()[0]:.1f})")
    for label, v in ms.items():
        print(f"  {label:<32} median {statistics.median(v):7.3f} ms a file (min {min(v):.3f}, max {max(v):.3f})")
    if not a.dir:
        shutil.rmtree(d)


if __name__ == "__main__":
    main()
