"""Table XII with the firmware's angle-of-attack estimate off (today) and on (drivers.aoa).

    python benchmarks/aoa_table12.py [--quick]

Prints, for each run, the measured tactical data and the Glider Simulator rows
(position error at the goal, time delay) beside the paper's. With the flag on
the paper glider's dead reckoning assumes u_angle_of_attack 0.0878 rad, so its
measured DR speed is the paper's 0.342 m/s instead of 0.420.
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
import time
from pathlib import Path

import drivers.vehicle as dv
from simstack.experiments import table12 as t12, table12_report as t12r
from drivers import aoa
from simstack.resources import REPO_ROOT

_base = dv.paper_glider


@dataclasses.dataclass(frozen=True)
class _Preset(dv.VehicleConfig):
    """The paper glider preset carrying its flight-software settings (the hook the lead adds to VehicleConfig)."""

    flight_settings: dict | None = None


def _with_aoa():
    b = _base()
    return _Preset(**{f.name: getattr(b, f.name) for f in dataclasses.fields(b)},
                   flight_settings=aoa.flight_settings("paper", enabled=True))


def run(on: bool, quick: bool) -> None:
    dv.paper_glider = _with_aoa if on else _base
    cfg = t12.Table12Config.quick() if quick else dataclasses.replace(t12.Table12Config(), diagnostics=False)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        r = t12.run(REPO_ROOT / "missions", Path(out), cfg)
        tab = t12r.table12(r, cfg)
    tac = r.tactics_measured
    print(f"firmware AoA {'ON ' if on else 'OFF'}: measured v_dr {tac.v_dr_mps:.4f} m/s, v_sim {tac.v_sim_mps:.4f} m/s "
          f"({time.perf_counter() - t0:.0f} s)")
    for rec in tab.records:
        if rec["simulator"] == "glider":
            pe, pd = rec["position_error_m"], rec["time_delay_min"]
            print(f"  {rec['path']:10s} {rec['method']:4s} glider: error {pe if pe is None else round(pe, 1)} m "
                  f"(paper {rec['paper_position_error_m']}), delay {pd if pd is None else round(pd, 2)} min "
                  f"(paper {rec['paper_time_delay_min']})")


if __name__ == "__main__":
    quick = "--quick" in sys.argv[1:]
    run(False, quick)
    run(True, quick)
