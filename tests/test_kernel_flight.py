"""The compiled engine flies the Python engine's flight bit for bit (issue 14's equivalence check).

Why these flights: they are the golden ones (``tests/golden/flights.py``): comet's real nsb3 mission
for 6 h in a uniform current (yo inflections, the pump / battery / fin transients, the stall-kink and
snap events, surfacings, GPS fixes, the latency queue) and the paper's Table XI DR list flown by the
paper glider through the 3-D meandering jet (a non-uniform field: every re-plan of the current is
handed back to Python). Each is flown record-off by both engines; everything a run reports -- the
summary's end positions and distances (summed over every cycle), every event with its time and
details, and the final state of the driver and the flight software packed into their arrays -- must
be equal with ``==``. A single differing bit anywhere in a day of cycles moves the distances.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from simstack.jit import numba_enabled

REPO = Path(__file__).resolve().parents[1]
NSB3 = REPO / "missions" / "comet" / "missions" / "nsb3.mi"

pytestmark = pytest.mark.skipif(not numba_enabled(), reason="numba is off: the compiled engine is not used")


def _nsb3(engine: str, hours: float, current: tuple[float, float] = (0.05, -0.03)):
    from drivers.environment import Environment
    from drivers.state import StartState
    from drivers.vehicle import comet
    from simstack.control.mission_file import load_mission
    from simstack.geo import LocalFrame
    from simstack.glidersim.runner import make_driver
    from simstack.glidersim.runner import fly
    from simstack.ocean import UniformCurrent

    env = Environment(UniformCurrent(*current), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
    drv = make_driver(comet(), env, StartState(battpos_in=1.21))
    res = fly(load_mission(NSB3), driver=drv, max_mission_s=hours * 3600.0, record=False, engine=engine)
    return res, drv


def _same(a, b, where: str = "") -> list[str]:
    """Where two reported values differ (floats with ==, nan equal to nan)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = [] if a.keys() == b.keys() else [f"{where}: keys {sorted(a)} vs {sorted(b)}"]
        for k in a.keys() & b.keys():
            out += _same(a[k], b[k], f"{where}.{k}")
        return out
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if len(a) != len(b):
            return [f"{where}: {len(a)} vs {len(b)} items"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in _same(x, y, f"{where}[{i}]")]
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return []
    return [] if a == b else [f"{where}: {a!r} vs {b!r}"]


def _compare(py, cp) -> None:
    (rp, dp), (rc, dc) = py, cp
    assert rp.meta["engine"] == "python" and rc.meta["engine"] == "compiled", rc.meta.get("engine_why")
    sp, sc = rp.summary(), rc.summary()
    for k in ("wall_s", "speedup"):
        sp.pop(k), sc.pop(k)
    bad = _same(sp, sc, "summary") + _same(rp.events, rc.events, "events")
    from drivers.kernel.pack import pack

    ap, ac = pack(dp), pack(dc)
    from drivers.kernel.layout import PLAN_ROWS

    for name in ("D", "PLAN", "Q"):
        x, y = getattr(ap, name), getattr(ac, name)
        if name == "PLAN":  # the plan itself (the rest is the kernel's request to Python, not state)
            x, y = x[:PLAN_ROWS], y[:PLAN_ROWS]
        if not np.array_equal(x, y, equal_nan=True):
            bad.append(f"driver {name}: differs at {np.flatnonzero(~((x == y) | (np.isnan(x) & np.isnan(y))))}")
    assert not bad, "\n".join(bad[:20])


def _golden(which: str, engine: str, tmp: Path):
    sys.path.insert(0, str(REPO / "tests" / "golden"))
    import flights

    drivers: list = []
    if which == "nsb3":
        res = flights.fly_nsb3(record=False, engine=engine, driver_out=drivers)
    else:
        res = flights.fly_table11(tmp, record=False, engine=engine, driver_out=drivers)[0]
    return res, drivers[0]


def test_golden_nsb3_compiled_is_the_python_flight_bit_for_bit(tmp_path):
    py, cp = _golden("nsb3", "python", tmp_path), _golden("nsb3", "compiled", tmp_path)
    _compare(py, cp)
    meta, cycles = cp[0].meta, cp[0].summary()["cycles"]
    # the point of the engine: almost every cycle flown compiled (the rest are the event cycles)
    assert meta["kernel_cycles"] > 0.9 * cycles, meta
    assert meta["kernel_wakes"] < 0.05 * cycles, meta


def test_golden_table11_compiled_is_the_python_flight_bit_for_bit(tmp_path):
    """The jet is not a uniform field: each re-plan of the current is the field's own Python call,
    answered to the kernel (no Python cycle): still almost every cycle compiled."""
    py, cp = _golden("table11", "python", tmp_path), _golden("table11", "compiled", tmp_path)
    _compare(py, cp)
    meta, cycles = cp[0].meta, cp[0].summary()["cycles"]
    assert meta["kernel_cycles"] > 0.9 * cycles and meta["kernel_plans_answered"] > 0.05 * cycles, meta
    # the driver's field calls are those of the Python flight, one for one
    assert cp[1].current_calls == py[1].current_calls and cp[1]._field.calls == py[1]._field.calls


def test_nsb3_in_still_water_and_a_cross_current():
    for current in ((0.0, 0.0), (-0.2, 0.15)):
        _compare(_nsb3("python", 3.0, current), _nsb3("compiled", 3.0, current))


def test_auto_and_fallbacks_say_which_engine_flew():
    import subprocess

    # a fresh process: a short run is not worth loading the kernels for; a long one, or any run once
    # they are loaded, is
    code = ("import sys; from simstack.glidersim.runner import fly; m = sys.argv[1]; "
            "a = fly(m, max_mission_s=1800.0, record=False); b = fly(m, max_mission_s=20 * 3600.0, record=False); "
            "c = fly(m, max_mission_s=1800.0, record=False); print(a.meta['engine'], b.meta['engine'], c.meta['engine'])")
    out = subprocess.run([sys.executable, "-c", code, str(NSB3)], capture_output=True, text=True, check=True,
                         cwd=REPO).stdout.split()
    assert out == ["python", "compiled", "compiled"], out
    from simstack.glidersim.runner import RunnerError, fly

    with pytest.raises(RunnerError, match="engine"):
        fly(NSB3, max_mission_s=60.0, engine="fast")
    recorded = fly(NSB3, max_mission_s=600.0, engine="compiled", record=True)
    assert recorded.meta["engine"] == "compiled" and len(recorded["t_s"]) == recorded.summary()["cycles"]
    paced = fly(NSB3, max_mission_s=60.0, engine="compiled", speed=1000.0, record=False)
    assert paced.meta["engine"] == "python" and "paced" in paced.meta["engine_why"]


def test_the_machine_code_is_taken_from_the_cache():
    """After a compiled run the kernels are in the disk cache: a later process loads them instead of
    compiling (a cold cache compiles in a child process, kernel_cache; benchmarks/glider_speed.py
    --compile measures it)."""
    from simstack.glidersim import kernel_loop
    from simstack.glidersim.kernel_cache import ensure_compiled, is_cached

    res, _ = _nsb3("compiled", 0.2)
    assert res.meta["engine"] == "compiled"
    assert is_cached(kernel_loop.fly_cycles)
    assert ensure_compiled(kernel_loop) == "cached"
    assert not is_cached(object())  # (what it says when it cannot tell)
