"""Campaign wall time and where it goes: planning (A*TVE on the forecast), lists (OPT DR lists), flying.

Flies a campaign file (default missions/campaign_jet.toml: the full Table XI jet with a forecast
error, three strategies) with ``simstack campaign`` machinery in-process, ``--repeat`` times into
fresh folders, and prints per strategy the outcome and the wall time split. Planning and lists on
a forecast with an error model use the planner's generic (numpy) edge cost: the compiled kernel
knows only the analytic fields. The first run also measures the vehicle's tactical data (a 6 h
Glider Simulator flight, as ``simstack paper`` does); later runs reuse it (``tactics`` row).

    python benchmarks/campaign.py [CAMPAIGN.toml] [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from simstack.campaign.config import load_campaign  # noqa: E402
from simstack.campaign.loop import run_campaign, vehicle_tactics  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("campaign", nargs="?", default=str(Path(__file__).resolve().parents[1] / "missions" / "campaign_jet.toml"))
    ap.add_argument("--repeat", type=int, default=1)
    a = ap.parse_args()
    cfg = load_campaign(a.campaign)
    print(f"campaign {cfg.name}: {len(cfg.strategies)} strategies; load average {os.getloadavg()[0]:.1f} "
          f"on {os.cpu_count()} cores")
    t = time.perf_counter()
    vehicle_tactics(cfg)
    print(f"tactics (6 h flight, once): {time.perf_counter() - t:.1f} s")
    walls: list[float] = []
    pres: list[float] = []
    rows: dict[str, list[tuple[float, float, float]]] = {}
    for i in range(a.repeat):
        with tempfile.TemporaryDirectory() as d:
            t = time.perf_counter()
            res = run_campaign(cfg, Path(d) / "c")
            walls.append(time.perf_counter() - t)
            pres.append(res.preflight_s)
        for s in res.strategies:
            rows.setdefault(s.name, []).append((s.planning_s, s.listing_s, s.flying_s))
            if i == 0:
                print(f"  {s.name:>16}: {'arrived' if s.arrived else 'did not arrive'}, {s.arrival_error_m:7.0f} m "
                      f"from the goal, {s.travel_time_d:.3f} d, {s.surfacings} surfacings, {s.replans} re-plans, "
                      f"{s.distance_km:.1f} km")
    print(f"campaign wall time: min {min(walls):.1f} / median {statistics.median(walls):.1f} / max {max(walls):.1f} s "
          f"over {len(walls)} run(s); of it the plan at departure (preflight, reused by every strategy's first "
          f"leg): median {statistics.median(pres):.1f} s")
    for name, r in rows.items():
        p, li, f = (statistics.median(x) for x in zip(*r))
        tot = p + li + f
        print(f"  {name:>16}: planning {p:6.1f} s ({100 * p / tot:4.1f} %), lists {li:6.1f} s ({100 * li / tot:4.1f} %), "
              f"flying {f:6.1f} s ({100 * f / tot:4.1f} %)  [median]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
