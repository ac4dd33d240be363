"""Does ``simstack serve`` give memory back after runs? RSS of the service process around 50 big submissions.

Issue 16 measured 50 x 933 kB submissions adding 47 MB of RSS that never
returned (every mission text was kept in the run table). Run:
``python benchmarks/serve_memory.py`` -- prints RSS before, at the peak
and after the runs, in MB.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))

from simstack.telemetry import serve  # noqa: E402
from test_telemetry_support import free_port  # noqa: E402


def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().split("\n"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def main() -> None:
    nsb3 = (REPO / "missions" / "comet" / "missions" / "nsb3.mi").read_text()
    mas = {p.name: p.read_text() for p in (REPO / "missions" / "comet" / "mafiles").glob("*.ma")}
    big = nsb3 + "# " + "x" * 920_000 + "\n"
    body = json.dumps({"mission": big, "mafiles": mas, "name": "big",
                       "options": {"max_hours": 0.005, "mcap": False}}).encode()
    with tempfile.TemporaryDirectory() as tmp:
        svc = serve.Service([f"tcp/127.0.0.1:{free_port()}"], logs_dir=Path(tmp) / "logs", workers=2,
                            max_queued=100, client_rate_per_min=1e6, total_rate_per_min=1e6)
        svc.open()
        try:
            cold = rss_mb()
            svc._on_submit(body)  # warm-up: the first check imports the flight software (numpy, drivers)
            while any(r.state in ("queued", "running") for r in svc.runs.values()):
                time.sleep(0.2)
            before, peak = rss_mb(), 0.0
            for _ in range(50):
                svc._on_submit(body)
                peak = max(peak, rss_mb())
            while any(r.state in ("queued", "running") for r in svc.runs.values()):
                time.sleep(0.2)
                peak = max(peak, rss_mb())
            import gc
            gc.collect()
            after = rss_mb()
        finally:
            svc.stop()
            svc.close()
    print(f"service RSS {cold:.1f} MB cold, {before:.1f} MB after one warm-up run")
    print(f"50 submissions of {len(body) / 1e3:.0f} kB: RSS before {before:.1f} MB, peak {peak:.1f} MB, "
          f"after {after:.1f} MB (+{after - before:.1f} MB kept; the texts themselves would be "
          f"{50 * len(big) / 1e6:.0f} MB)")


if __name__ == "__main__":
    main()
