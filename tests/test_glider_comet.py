"""comet's own mission nsb3.mi, flown from its real start in ~45 m of water, against comet's real logs.

Compared where the flight software decides (the depth / altitude reading on
which the yo inflects), what follows from the pump (overshoot past that
reading), and the ranges and cycle the logs show. The real seafloor under
comet varied (m_water_depth median 41.3 m), so absolute dive depths are
compared through the altitude rule, not one-to-one.

Log convention: a dbd row carries the commands a cycle computed and the
readings taken while they were executed (end of the cycle), so in comet's logs
the command flips one row *after* the reading that triggered it; the
simulator's rows carry the reading the decision used. Both are compared at
the triggering reading. ``python tests/test_glider_comet.py`` prints the table.

These logs are the ones comet's vehicle numbers were fitted on
(benchmarks/fidelity_comet.py, FITTED): the decision tests check the flight
software's rules (altitude 4 m, climb target 3 m), which nothing was fitted
to; the overshoot, pump-range and cycle checks re-check calibrated numbers
(command latency, pump stop distance, cycle overrun) on their own data, so
they are named calibration regressions. The held-out check is the spiral
mission in tests/test_fidelity_comet.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from drivers.environment import Environment
from drivers.state import StartState
from drivers.vehicle import comet
from simstack.control.mission_file import load_mission
from simstack.geo import LocalFrame
from simstack.glidersim.runner import fly
from simstack.ocean import UniformCurrent

COMET_START = (54.31612, 7.40984)  # first GPS fix of comet-2019-222-02-152
PATTERN = "data/comet/from-glider/comet-2019-222-02-15*.dbd"
OVERRUN_S = 0.465  # comet's median x_cycle_overrun_in_ms
#: comet's pump starts ~3.9 s after the reading that triggers an inflection (the preset's value, measured
#: on these logs by benchmarks/fidelity_comet.py: 4.3 s at the top, 3.5 s at the bottom)
LATENCY_S = comet().command_latency_s


def _stats(t, z, cmd, alt, pitch, battpos, pump, trigger_offset: int) -> dict[str, float]:
    """Yo statistics. ``cmd``: commanded pump (its sign flips at each inflection);
    the triggering reading is ``trigger_offset`` rows before the flip."""
    flips = np.flatnonzero(np.diff(np.sign(cmd)) != 0) + 1
    dive_dec, dive_alt, dive_over, climb_dec, climb_over, dive_wd = [], [], [], [], [], []
    for k, nxt in zip(flips, list(flips[1:]) + [len(z)]):
        j = k - trigger_offset
        seg = z[k:nxt]
        if not len(seg):
            continue
        if cmd[k] > 0 and z[j] > 10 and (0.0 <= alt[j] <= 4.5 or z[j] >= 49.5):  # pump up: a yo dive ends
            dive_dec.append(z[j])
            dive_alt.append(alt[j])
            dive_wd.append(z[j] + alt[j])
            dive_over.append(seg.max() - z[j])
        elif cmd[k] < 0 and 0.5 < z[j] < 10 and seg.max() > 10:  # pump down at the top of a yo
            climb_dec.append(z[j])
            climb_over.append(z[j] - z[max(j, k - 1):k + 6].min())
    w = np.gradient(z, t)
    dive = (w > 0.05) & (z > 10) & (z < 30)
    climb = (w < -0.05) & (z > 10) & (z < 30)
    return {
        "median cycle (s)": float(np.median(np.diff(t))),
        "water depth at the dive decisions (m), median": float(np.median(dive_wd)),
        "dive: altitude at the inflection decision (m)": float(np.median(dive_alt)),
        "dive: overshoot past the decision (m)": float(np.median(dive_over)),
        "dive: deepest depth (m), min": float(np.min(np.array(dive_dec) + np.array(dive_over))),
        "dive: deepest depth (m), max": float(np.max(np.array(dive_dec) + np.array(dive_over))),
        "climb: depth at the inflection decision (m)": float(np.median(climb_dec)),
        "climb: overshoot past the decision (m)": float(np.median(climb_over)),
        "dive w (m/s)": float(np.median(w[dive])),
        "climb w (m/s)": float(np.median(w[climb])),
        "dive pitch (deg)": float(np.degrees(np.median(pitch[dive]))),
        "climb pitch (deg)": float(np.degrees(np.median(pitch[climb]))),
        "m_battpos min (in)": float(np.min(battpos)),
        "m_battpos max (in)": float(np.max(battpos)),
        "m_ballast_pumped 1% (cc)": float(np.percentile(pump, 1)),
        "m_ballast_pumped 99% (cc)": float(np.percentile(pump, 99)),
        "yos": float(len(dive_dec)),
    }


def real_stats() -> dict[str, float]:
    import dbdreader

    d = dbdreader.MultiDBD(pattern=PATTERN, cacheDir="data/comet/cac")
    t, z, cmd, alt, pitch, bp, pump = d.get_sync("m_depth", "c_ballast_pumped", "m_altitude", "m_pitch",
                                                 "m_battpos", "m_ballast_pumped")
    return _stats(t, z, cmd, alt, pitch, bp, pump, trigger_offset=1)


def sim_run(hours: float = 6.0, water_depth_m: float = 45.0, command_latency_s: float = 0.0):
    env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(*COMET_START), water_depth_m=water_depth_m)
    return fly(load_mission("missions/comet/missions/nsb3.mi"), vehicle=comet(), environment=env,
               start=StartState(battpos_in=1.21),  # comet's log begins at the surface, battery forward
               max_mission_s=hours * 3600.0, cycle_overrun_s=OVERRUN_S, command_latency_s=command_latency_s)


def sim_stats(res) -> dict[str, float]:
    a = res.arrays
    return _stats(a["m_present_time"], a["m_depth"], a["c_de_oil_vol"], a["m_altitude"], a["m_pitch"],
                  a["m_battpos"], a["m_ballast_pumped"], trigger_offset=0)


@pytest.fixture(scope="module")
def both():
    import dbdreader  # noqa: F401  (a test dependency: must fail, not skip)
    res = sim_run(command_latency_s=LATENCY_S)
    return real_stats(), sim_stats(res), res


def test_dive_decision_is_the_altitude_rule_like_comets(both):
    real, sim, _ = both
    assert sim["yos"] >= 20
    for s in (real, sim):
        assert 4.0 - 1.2 < s["dive: altitude at the inflection decision (m)"] <= 4.0
    # the overshoot is the pump's (and the dynamics') -- the driver's physics; here only: it arises, and
    # is of comet's order (the figures are in the report table: python tests/test_glider_comet.py)
    assert 0.3 < sim["dive: overshoot past the decision (m)"] < 2.0 * real["dive: overshoot past the decision (m)"]


def test_climb_decision_at_the_target_like_comets(both):
    real, sim, _ = both
    for s in (real, sim):
        assert 3.0 - 1.0 < s["climb: depth at the inflection decision (m)"] <= 3.0
    assert 0.3 < sim["climb: overshoot past the decision (m)"] < 2.0 * real["climb: overshoot past the decision (m)"]


def test_calibration_regression_battery_pump_and_cycle(both):
    """CALIBRATION REGRESSION: the pump stop distance and the cycle overrun were measured on these logs."""
    real, sim, _ = both
    assert sim["m_battpos min (in)"] >= real["m_battpos min (in)"] - 0.05
    assert sim["m_battpos max (in)"] <= real["m_battpos max (in)"] + 0.05
    for k in ("m_ballast_pumped 1% (cc)", "m_ballast_pumped 99% (cc)"):
        assert sim[k] == pytest.approx(real[k], abs=5.0)
    assert sim["median cycle (s)"] == pytest.approx(real["median cycle (s)"], abs=0.02)


def test_surfaces_every_three_hours_without_abort(both):
    _, _, res = both
    starts = [e[0] for e in res.events if e[1] == "behavior" and e[2]["name"] == "surface"
              and e[2]["state"] == "active"]
    assert starts[:1] == pytest.approx([10800.0], abs=5.0)
    assert res.summary()["surfacings"] == 1 and res.summary()["abort"] is None


if __name__ == "__main__":  # the comparison table for the record
    r = real_stats()
    s = sim_stats(sim_run())
    s2 = sim_stats(sim_run(command_latency_s=3.5))
    print("| quantity | comet 2019-222 logs | simstack nsb3.mi, 45 m water | same, command latency 3.5 s |")
    print("|---|---|---|---|")
    for k in r:
        print(f"| {k} | {r[k]:.3f} | {s[k]:.3f} | {s2[k]:.3f} |")
