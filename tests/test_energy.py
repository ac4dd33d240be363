"""The battery model on comet's real logs: fitted on one ~3 h segment, checked on another it never saw."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from drivers.energy import COMET_ENERGY, EnergyIntegrator, cycle_energy_j, fit_energy, low_battery_reason

dbdreader = pytest.importorskip("dbdreader")
DATA = Path(__file__).resolve().parents[1] / "data" / "comet"
FIT, CHECK, OTHER_DAY = "comet-2019-222-02-154.dbd", "comet-2019-222-02-156.dbd", "comet-2019-218-00-034.dbd"
SENSORS = ("m_coulomb_amphr_total", "m_ballast_pumped", "m_battpos", "m_fin", "m_depth", "m_battery",
           "m_lithium_battery_relative_charge", "m_coulomb_current")


def _load(name: str) -> dict[str, np.ndarray]:
    d = dbdreader.DBD(str(DATA / "from-glider" / name), cacheDir=str(DATA / "cac"))
    t, *cols = d.get_sync(*SENSORS)
    return {"t": t, **dict(zip(SENSORS, cols))}


def _measured_wh(s) -> float:
    ah = s["m_coulomb_amphr_total"]
    return float((ah[-1] - ah[0]) * np.nanmean(s["m_battery"]))


def _model_wh(s, p) -> float:
    return float(cycle_energy_j(s["t"], s["m_ballast_pumped"], s["m_battpos"], s["m_fin"], s["m_depth"], p).sum() / 3600)


def test_fit_on_one_segment_predicts_another():
    fit, check = _load(FIT), _load(CHECK)
    p = fit_energy(fit["t"], fit["m_ballast_pumped"], fit["m_battpos"], fit["m_fin"], fit["m_depth"],
                   fit["m_coulomb_amphr_total"], fit["m_battery"])
    # the preset is this fit
    for k in ("hotel_w", "pump_out_j_per_cc", "pump_in_j_per_cc", "battpos_j_per_in", "fin_j_per_rad"):
        assert getattr(COMET_ENERGY, k) == pytest.approx(getattr(p, k), rel=1e-3, abs=1e-3)
    assert _measured_wh(fit) == pytest.approx(7.8, abs=0.1)      # the "about 7.8 Wh"
    assert _model_wh(check, p) == pytest.approx(_measured_wh(check), rel=0.05)  # not fitted on: 8.26 vs 8.09 Wh


def test_the_other_day_differs_by_its_hotel_load():
    """Day 218 drew 14.1 Wh in 3 h: the same motors, but 0.2 A more always-on load (payload)."""
    s = _load(OTHER_DAY)
    assert _measured_wh(s) == pytest.approx(14.1, abs=0.1)
    i, z = s["m_coulomb_current"], s["m_depth"]
    quiet = (np.abs(np.gradient(s["m_ballast_pumped"])) < 0.5) & (z > 1)
    extra_w = (np.median(i[quiet]) - COMET_ENERGY.hotel_w / COMET_ENERGY.v_open_v) * np.nanmean(s["m_battery"])
    hours = (s["t"][-1] - s["t"][0]) / 3600
    gap = _measured_wh(s) - _model_wh(s, COMET_ENERGY)
    assert extra_w > 1.0 and gap == pytest.approx(extra_w * hours, rel=0.35)


def test_fuel_gauge_and_voltage_as_comet_logs_them():
    for name in (FIT, CHECK, OTHER_DAY):
        s = _load(name)
        ok = np.isfinite(s["m_lithium_battery_relative_charge"])
        rc = 100 * (1 - s["m_coulomb_amphr_total"][ok] / COMET_ENERGY.capacity_ah)
        assert np.max(np.abs(rc - s["m_lithium_battery_relative_charge"][ok])) < 0.05
    # m_battery = V_oc - R I with the mean current: fitted on 218 and 222-154, checked on 222-156
    c = _load(CHECK)
    v = COMET_ENERGY.v_open_v - COMET_ENERGY.r_internal_ohm * np.nanmean(c["m_coulomb_current"])
    assert v == pytest.approx(np.nanmean(c["m_battery"]), abs=0.05)


def test_integrator_is_the_series_model_step_by_step_and_depth_costs():
    s = _load(CHECK)
    e = EnergyIntegrator(COMET_ENERGY, amphr_total0=float(s["m_coulomb_amphr_total"][0]))
    for k in range(len(s["t"])):
        e.step(float(s["t"][k]), {n: s[n][k] for n in ("m_ballast_pumped", "m_battpos", "m_fin", "m_depth")})
    assert e.used_wh == pytest.approx(_model_wh(s, COMET_ENERGY), rel=1e-9)
    r = e.readings()
    assert r["m_coulomb_amphr_total"] == pytest.approx(s["m_coulomb_amphr_total"][-1], abs=0.05)
    assert e.endurance_days() == pytest.approx(e.remaining_wh / (e.used_wh / ((s["t"][-1] - s["t"][0]) / 3600)) / 24)
    # pumping 100 cc out costs more at 1000 m than at 10 m, by exactly rho g dz dV / eta
    shallow, deep = (cycle_energy_j([0, 10], [0, 100], [0, 0], [0, 0], [z, z]).sum() for z in (10.0, 1000.0))
    p = COMET_ENERGY
    assert deep - shallow == pytest.approx(p.density_kg_m3 * 9.81 * 990 * 100e-6 / p.pump_efficiency, rel=1e-12)
    assert low_battery_reason(r, battery_min_v=14.0) and not low_battery_reason(r, 10.0, 10.0)
    assert "remaining_charge_min" in low_battery_reason({**r, "m_lithium_battery_relative_charge": 5.0}, None, 10.0)
    assert math.isfinite(e.endurance_days())
