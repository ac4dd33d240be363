"""The battery in flight: the driver's pack drains, the flight software reads it, abend acts on it.

Hand-derived expectations: a pack started at 50.01 % (720 Ah) must lose
0.01 % = 0.072 Ah before ``remaining_charge_min 50`` fires; the hotel load
alone (1.31 W at <= 14 V, i.e. >= 0.093 A) bounds the time from above, and
the abort comes within one ``remaining_charge_sample_time`` (60 s) of the
cycle the gauge first reads below 50 %.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from drivers.energy import COMET_ENERGY
from drivers.environment import Environment
from drivers.state import StartState
from drivers.vehicle import comet
from simstack.control.mission_file import load_mission
from simstack.geo import LocalFrame
from simstack.glidersim.runner import fly
from simstack.ocean import UniformCurrent

REPO = Path(__file__).resolve().parents[1]
COMET = REPO / "missions" / "comet"


def _nsb3_with(tmp_path: Path, old: str, new: str) -> Path:
    d = tmp_path / "comet"
    shutil.copytree(COMET, d, ignore=shutil.ignore_patterns("spiral"))
    mi = d / "missions" / "nsb3.mi"
    text = mi.read_text()
    assert old in text
    mi.write_text(text.replace(old, new))
    return mi


def _fly(mi: Path, amphr0: float, hours: float):
    env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
    return fly(load_mission(mi), vehicle=comet(), environment=env,
               start=StartState(battpos_in=1.21, amphr_total0=amphr0), max_mission_s=hours * 3600.0, record=True)


def test_low_charge_aborts_when_the_gauge_crosses_the_limit(tmp_path):
    mi = _nsb3_with(tmp_path, "b_arg: remaining_charge_min(%)           0",
                    "b_arg: remaining_charge_min(%)          50")
    cap = COMET_ENERGY.capacity_ah
    res = _fly(mi, amphr0=cap * (1.0 - 0.5001), hours=3.0)
    s = res.summary()
    assert s["abort"] == "MS_ABORT_CHARGE_MIN", s["end_reason"]
    a = res.arrays
    t_abort = next(t for t, kind, d in res.events if kind == "abort")
    # the gauge the flight software read: above the limit a sample time before, below at the abort
    k = int(np.searchsorted(a["t_s"], t_abort))
    charge = a["m_lithium_battery_relative_charge"]
    assert charge[min(k, len(charge) - 1)] < 50.0
    before = a["t_s"] <= t_abort - 60.0 - 5.0
    assert (charge[before] >= 50.0).all()
    # 0.072 Ah at no less than the hotel load's current
    i_min = COMET_ENERGY.hotel_w / COMET_ENERGY.v_open_v
    assert t_abort <= 0.0001 * cap / i_min * 3600.0 + 60.0 + 5.0
    drawn = a["m_coulomb_amphr_total"][min(k, len(charge) - 1)] - cap * (1.0 - 0.5001)
    assert 0.072 <= drawn <= 0.072 + 60.0 * 0.5 / 3600.0  # at most a sample time at 0.5 A past the limit


def test_undervolts_aborts_and_a_sane_limit_does_not(tmp_path):
    mi = _nsb3_with(tmp_path, "b_arg: remaining_charge_min(%)           0",
                    "b_arg: undervolts(volts)              20.0")
    res = _fly(mi, amphr0=0.0, hours=0.5)
    assert res.summary()["abort"] == "MS_ABORT_UNDERVOLTS"
    mi2 = _nsb3_with(tmp_path / "b", "b_arg: remaining_charge_min(%)           0",
                     "b_arg: undervolts(volts)              10.0")
    res2 = _fly(mi2, amphr0=0.0, hours=0.5)
    assert res2.summary()["abort"] is None
    v = res2.arrays["m_battery"]
    assert 10.0 < v.min() <= v.max() <= COMET_ENERGY.v_open_v  # sags under load, never above open circuit
    q = res2.arrays["m_coulomb_amphr_total"]
    assert (np.diff(q) >= 0).all() and q[-1] > 0  # the counter only counts up
