"""The two reference flights whose records must not move while the code is rebuilt.

Why: the structure and speed work (driver split, one per-cycle schema,
compiled kernels) reshapes the code every landed result flows through. These
two flights exercise all of it -- comet's real nsb3 mission for 6 h with its
fitted latency and overrun (pump, battery, fin, yo inflections, surfacing,
GPS, dead reckoning), and the paper's Table XI OPT DR list flown by the paper
glider through the 3-D meandering jet with its wind layer for the whole
2.5 days. ``python tests/golden/flights.py --write`` stores their records
(``tests/golden/records.npz``), produced by the code *before* a refactor;
``tests/test_golden_records.py`` flies them again and compares.

History of the stored records (each regeneration is one deliberate model change, nothing else):

1. stored from the code before the structure / speed / missions / currents / trust / face work of
   2026-12-16; every one of those changes left them bit-identical (the driver split, the runner
   pipeline, the cycle schema, the mission vocabulary, the line reader, the battery model);
2. regenerated when the presets began to dead-reckon with their firmware's angle of attack
   (``drivers.aoa``, issue 15): with ``FIRMWARE_AOA`` off the new code reproduced record 1
   bit-for-bit (all fields); with it on, comet's DR error at the end of the 6 h goes from 52 to 16 m
   (max 1048 -> 735 m) and the Table XI list is built for DR 0.342 m/s instead of 0.420.

The stored arrays are a regression reference, not a validation: they say
"the numbers did not move", never "the numbers are right" (the fidelity,
convergence and paper-table tests say that).
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
STORE = Path(__file__).with_name("records.npz")

#: Fields compared (the record's numeric fields, minus those that are wall-clock or bookkeeping).
NSB3_HOURS = 6.0
#: Every Nth cycle of the 2.5-day Table XI flight is stored (the full record is ~19 MB).
TABLE11_EVERY = 10


def fly_nsb3(record: bool = True, engine: str = "auto", driver_out: list | None = None):
    """comet's nsb3 for NSB3_HOURS from its first logged fix, as tests/test_glider_comet.py flies it.

    ``record`` / ``engine``: as ``fly`` takes them (the compiled engine's test flies it record-off with
    both engines); ``driver_out``: a list the driver is appended to (its final state)."""
    from drivers.environment import Environment
    from drivers.state import StartState
    from drivers.vehicle import comet
    from simstack.control.mission_file import load_mission
    from simstack.geo import LocalFrame
    from simstack.glidersim.runner import fly
    from simstack.ocean import UniformCurrent

    from simstack.glidersim.runner import make_driver

    env = Environment(UniformCurrent(0.05, -0.03), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
    drv = make_driver(comet(), env, StartState(battpos_in=1.21))
    if driver_out is not None:
        driver_out.append(drv)
    return fly(load_mission(REPO / "missions" / "comet" / "missions" / "nsb3.mi"), driver=drv,
               max_mission_s=NSB3_HOURS * 3600.0, record=record, engine=engine)


def fly_table11(tmp: Path, record: bool = True, engine: str = "auto", driver_out: list | None = None):
    """The paper's Table XI unsmoothed path, OPT DR list (measured tactics), paper glider, 3-D jet
    (``record``, ``engine``, ``driver_out``: as :func:`fly_nsb3`)."""
    from drivers.environment import Environment
    from drivers.vehicle import paper_glider
    from simstack.control.mission_file import load_mission
    from simstack.control.mission_writer import dr_list_mission, write_mission
    from simstack.experiments.table12 import measure_tactics
    from simstack.glidersim.runner import fly
    from simstack.guidance.lists import create_dr_list
    from simstack.planner import load_scenario, plan_scenario

    scn = load_scenario(REPO / "missions" / "table11.toml")
    plan = plan_scenario(scn)
    path = plan.to_planned_path("unsmoothed")
    tac, _, _ = measure_tactics(hours=6.0)
    dr = create_dr_list(scn.make_field(), path, tac, "OPT", origin=scn.origin)
    mi, ma = dr_list_mission(dr.xy_dr[1:], scn.origin, name="golden", header="golden Table XI flight")
    mpath = write_mission(tmp / "mission", "golden", mi, ma, overwrite=True)
    from simstack.glidersim.runner import make_driver

    env = Environment(scn.make_field(), scn.origin, field_t0_s=scn.start_time_s, water_depth_m=4000.0)
    drv = make_driver(paper_glider(), env)
    if driver_out is not None:
        driver_out.append(drv)
    res = fly(load_mission(mpath), driver=drv, record=record, engine=engine,
              max_mission_s=2.0 * path.travel_time_s + 6 * 3600.0)
    extra = {"plan_travel_time_s": np.array([path.travel_time_s]),
             "plan_xy_m": np.asarray(path.xy_m, float), "dr_xy_m": np.asarray(dr.xy_dr, float),
             "tactics": np.array([tac.v_sim_mps, tac.v_dr_mps, tac.climb_to_m, tac.dive_to_m])}
    return res, extra


def numeric_arrays(res, every: int = 1) -> dict[str, np.ndarray]:
    """The record's numeric arrays (every Nth row), as float64."""
    out = {}
    for name, arr in res.arrays.items():
        a = np.asarray(arr)
        if a.dtype.kind in "fiub":
            out[name] = a[::every].astype(np.float64)
    return out


def digest(arrays: dict[str, np.ndarray]) -> str:
    """sha256 over the fields in name order (bit-identity check)."""
    h = hashlib.sha256()
    for k in sorted(arrays):
        h.update(k.encode())
        h.update(np.ascontiguousarray(arrays[k], np.float64).tobytes())
    return h.hexdigest()


def flights(tmp: Path, engine: str = "python", only: tuple[str, ...] = ("nsb3", "table11")
            ) -> dict[str, dict[str, np.ndarray]]:
    """Fly the references named in ``only``; {"nsb3": arrays, "table11": arrays} (Table XI adds its
    plan and DR list).

    ``engine``: the Python engine by default, the reference the records are stored from (the compiled
    one is held to the same records by tests/test_kernel_records.py)."""
    out: dict[str, dict[str, np.ndarray]] = {}
    if "nsb3" in only:
        out["nsb3"] = numeric_arrays(fly_nsb3(engine=engine))
    if "table11" in only:
        res, extra = fly_table11(tmp, engine=engine)
        t11 = numeric_arrays(res, TABLE11_EVERY)
        t11.update({f"__{k}": v for k, v in extra.items()})
        events = [f"{t:.6f}:{kind}" for t, kind, _ in res.events]
        t11["__n_events"] = np.array([len(events)], float)
        out["table11"] = t11
    return out


def main(argv: list[str] | None = None) -> int:
    import tempfile

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", action="store_true", help=f"store the records in {STORE.name}")
    ap.add_argument("--out", type=Path, help="save the flown records here (.npz) instead, to compare elsewhere")
    ap.add_argument("--only", choices=("nsb3", "table11"), help="fly one of the two references")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        got = flights(Path(tmp), only=(args.only,) if args.only else ("nsb3", "table11"))
    flat = {f"{flight}/{k}": v for flight, arrs in got.items() for k, v in arrs.items()}
    for flight, arrs in got.items():
        print(f"{flight}: {len(arrs)} fields, {len(next(iter(arrs.values())))} rows, sha256 {digest(arrs)}")
    if args.out:
        np.savez(args.out, **flat)
    if args.write and args.only:
        ap.error("--write stores both flights: drop --only")
    if args.write:
        np.savez_compressed(STORE, **flat)
        print(f"wrote {STORE} ({STORE.stat().st_size / 1e6:.2f} MB)")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    sys.exit(main())
