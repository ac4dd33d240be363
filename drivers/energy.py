"""The glider's battery: what each cycle's motors, hotel load and surface time cost, and what is left.

A Slocum's coulomb counter (``m_coulomb_amphr_total``, Ah drawn since the
pack was fitted) and its fuel gauge (``m_lithium_battery_relative_charge``,
%) are what a pilot plans a deployment's length with; ``m_battery`` (V)
sags under load. This model charges each cycle

    E = P_hotel dt + P_surface dt [at the surface]
        + cc_out (e_out + rho g z / eta_pump) + cc_in e_in     (buoyancy pump)
        + |d battpos| e_battpos + |d fin| e_fin               (pitch battery, fin motors)

in joules: the pump pushing oil out against the sea pressure ``rho g z``
costs more the deeper it pumps (hydraulic work ``p dV`` over the pump's
efficiency ``eta_pump``); pulling oil in, moving the battery or the fin cost
a fixed energy per unit of travel. The current drawn is ``E / (V dt)``.

Fitted on comet's real logs (``data/comet``; :func:`fit_energy` with
``tests/test_energy.py``): on ``comet-2019-222-02-154.dbd`` (7.76 Wh in
2.83 h), checked on ``comet-2019-222-02-156.dbd`` which it never saw. The
pack: ``m_lithium_battery_relative_charge = 100 (1 - m_coulomb_amphr_total /
capacity)`` holds in every comet file with capacity 720 Ah; ``m_battery =
V_oc - R I`` with ``I`` the current averaged over ``tau_v_s``.

The integrator is fed from the per-cycle state the runner already hands its
observers (``m_ballast_pumped``, ``m_battpos``, ``m_fin``, ``m_depth``,
time): it never touches the driver, so flight code cannot tell it from a
real coulomb counter once its readings are copied into the sensor table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Mapping, Sequence

import numpy as np

from drivers.kernel import energy_k
from drivers.kernel import layout as L

__all__ = ["EnergyParams", "COMET_ENERGY", "EnergyIntegrator", "fit_energy", "cycle_energy_j",
           "low_battery_reason"]

G = 9.81  # m/s^2

#: The battery sensors the pack reports, in the order :meth:`EnergyIntegrator.step_values` returns them.
READINGS = ("m_battery", "m_coulomb_amphr_total", "m_coulomb_current", "m_lithium_battery_relative_charge")



@dataclass(frozen=True)
class EnergyParams:
    """Battery pack and consumers (SI units unless named otherwise).

    ``hotel_w``: the always-on load (computer, sensors, payload): the
    mission's configuration sets it, so it is the one figure to measure per
    deployment (comet on day 218, with more payload on, drew 0.30 A idle
    against 0.10 A on day 222). ``surface_w``: extra at the surface (GPS,
    Iridium). ``pump_out_j_per_cc`` / ``pump_in_j_per_cc``: the buoyancy
    pump per cc moved, besides the hydraulic work ``rho g z`` per m^3 over
    ``pump_efficiency`` when pushing out. ``battpos_j_per_in``,
    ``fin_j_per_rad``: motor energy per unit of travel.
    ``capacity_ah``: the pack; ``v_open_v``, ``r_internal_ohm``: voltage
    model; ``tau_v_s``: averaging time of the current in ``m_battery``.
    """

    hotel_w: float
    surface_w: float
    pump_out_j_per_cc: float
    pump_in_j_per_cc: float
    battpos_j_per_in: float
    fin_j_per_rad: float
    capacity_ah: float = 720.0
    v_open_v: float = 13.925
    r_internal_ohm: float = 1.02
    tau_v_s: float = 600.0
    pump_efficiency: float = 0.5
    density_kg_m3: float = 1025.0
    surface_depth_m: float = 1.0

    def __post_init__(self) -> None:
        for name in ("hotel_w", "surface_w", "pump_out_j_per_cc", "pump_in_j_per_cc", "battpos_j_per_in",
                     "fin_j_per_rad", "r_internal_ohm"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"EnergyParams.{name} must be >= 0, got {v!r}")
        for name in ("capacity_ah", "v_open_v", "tau_v_s", "pump_efficiency"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"EnergyParams.{name} must be > 0, got {v!r}")

    def with_(self, **kw: Any) -> "EnergyParams":
        return replace(self, **kw)


#: comet, fitted by :func:`fit_energy` on comet-2019-222-02-154.dbd (tests/test_energy.py refits and compares).
COMET_ENERGY = EnergyParams(hotel_w=1.3087, surface_w=0.0, pump_out_j_per_cc=0.1824, pump_in_j_per_cc=0.4205,
                            battpos_j_per_in=51.35, fin_j_per_rad=123.5)


def _features(t_s: np.ndarray, pumped_cc: np.ndarray, battpos_in: np.ndarray, fin_rad: np.ndarray,
              depth_m: np.ndarray, p: EnergyParams) -> tuple[np.ndarray, np.ndarray]:
    """Per-interval features (dt, dt at surface, cc out, cc in, |d battpos|, |d fin|) and the fixed
    hydraulic energy (J) of pumping out at depth."""
    dt = np.diff(t_s)
    dv = np.diff(pumped_cc)
    z = np.clip(depth_m[1:], 0.0, None)
    out = np.clip(dv, 0.0, None)
    X = np.column_stack([dt, dt * (z < p.surface_depth_m), out, np.clip(-dv, 0.0, None),
                         np.abs(np.diff(battpos_in)), np.abs(np.diff(fin_rad))])
    hydraulic = out * 1e-6 * p.density_kg_m3 * G * z / p.pump_efficiency
    return X, hydraulic


def cycle_energy_j(t_s: Sequence[float], pumped_cc: Sequence[float], battpos_in: Sequence[float],
                   fin_rad: Sequence[float], depth_m: Sequence[float], p: EnergyParams = COMET_ENERGY) -> np.ndarray:
    """Energy (J) of each interval between consecutive samples of a series (len - 1 values)."""
    arrs = [np.asarray(a, dtype=float) for a in (t_s, pumped_cc, battpos_in, fin_rad, depth_m)]
    X, hyd = _features(*arrs, p)
    c = np.array([p.hotel_w, p.surface_w, p.pump_out_j_per_cc, p.pump_in_j_per_cc, p.battpos_j_per_in,
                  p.fin_j_per_rad])
    return X @ c + hyd


def fit_energy(t_s: Sequence[float], pumped_cc: Sequence[float], battpos_in: Sequence[float],
               fin_rad: Sequence[float], depth_m: Sequence[float], amphr_total: Sequence[float],
               battery_v: Sequence[float], base: EnergyParams = COMET_ENERGY, bin_cycles: int = 50) -> EnergyParams:
    """Fit the consumers of :class:`EnergyParams` on a logged series (non-negative least squares).

    The target is the coulomb counter's charge times the battery voltage per
    ``bin_cycles`` cycles (the counter is read once a cycle; binning averages
    its quantisation out). The hydraulic term and the pack figures of
    ``base`` stay as given.
    """
    from scipy.optimize import nnls

    arrs = [np.asarray(a, dtype=float) for a in (t_s, pumped_cc, battpos_in, fin_rad, depth_m)]
    X, hyd = _features(*arrs, base)
    v = float(np.nanmean(np.asarray(battery_v, dtype=float)))
    y = np.diff(np.asarray(amphr_total, dtype=float)) * 3600.0 * v - hyd
    ok = np.all(np.isfinite(X), axis=1) & np.isfinite(y)
    X, y = X[ok], y[ok]
    nb = len(y) // bin_cycles
    if nb < len(X[0]):
        raise ValueError(f"fit_energy: {len(y)} cycles is too short a series (need {len(X[0]) * bin_cycles})")
    Xb = X[: nb * bin_cycles].reshape(nb, bin_cycles, -1).sum(axis=1)
    yb = y[: nb * bin_cycles].reshape(nb, bin_cycles).sum(axis=1)
    c, _ = nnls(Xb, yb)
    return base.with_(hotel_w=float(c[0]), surface_w=float(c[1]), pump_out_j_per_cc=float(c[2]),
                      pump_in_j_per_cc=float(c[3]), battpos_j_per_in=float(c[4]), fin_j_per_rad=float(c[5]))


class EnergyIntegrator:
    """The battery over a run, stepped with each cycle's state (a run observer's ``on_cycle`` view).

    Readings, in the glider's own sensor names and units: ``m_coulomb_amphr_total``
    (Ah), ``m_coulomb_current`` (A), ``m_battery`` (V),
    ``m_lithium_battery_relative_charge`` (%). ``amphr_total0``: the counter at the
    start (a pack already partly used).
    """

    _VIEWS = ("m_coulomb_amphr_total", "m_coulomb_current", "_i_avg", "used_j", "_prev_pumped", "_prev_battpos",
              "_prev_fin")
    locals().update(L.views(L.D_TABLE, "D", _VIEWS))

    def __init__(self, params: EnergyParams = COMET_ENERGY, amphr_total0: float = 0.0,
                 D: np.ndarray | None = None, P: np.ndarray | None = None) -> None:
        self.D = np.zeros(L.D_SIZE) if D is None else D  # the state array holding the pack's state (views)
        self.P = np.zeros(L.P_SIZE) if P is None else P  # ... and its parameters
        p = params
        self.P[L.E_V_OPEN:L.E_TAU_V + 1] = (p.v_open_v, p.r_internal_ohm, p.capacity_ah, p.hotel_w, p.surface_w,
                                            p.surface_depth_m, p.pump_out_j_per_cc, p.pump_in_j_per_cc,
                                            p.density_kg_m3, p.pump_efficiency, p.battpos_j_per_in,
                                            p.fin_j_per_rad, p.tau_v_s)
        if not (math.isfinite(amphr_total0) and 0.0 <= amphr_total0 < params.capacity_ah):
            raise ValueError(f"amphr_total0 must be in [0, {params.capacity_ah}) Ah, got {amphr_total0!r}")
        self.p = params
        self.amphr0 = float(amphr_total0)
        self.m_coulomb_amphr_total = float(amphr_total0)
        self.m_coulomb_current = 0.0
        self._i_avg = 0.0
        self.used_j = 0.0
        self.t0: float | None = None
        self.t_last: float | None = None  # None: not started (the first step only starts the clock)
        # the motors' positions at the last step (three floats, not a tuple: this runs every cycle)
        self._prev_pumped = self._prev_battpos = self._prev_fin = 0.0

    @classmethod
    def for_vehicle(cls, vehicle: Any, amphr_total0: float = 0.0, D: np.ndarray | None = None,
                    P: np.ndarray | None = None) -> "EnergyIntegrator":
        """The vehicle preset's pack (its ``energy`` attribute if it has one; else comet's, fitted on its logs)."""
        return cls(getattr(vehicle, "energy", None) or COMET_ENERGY, amphr_total0, D, P)

    @property
    def t0(self) -> float | None:
        """s: the first reading (None: none yet)."""
        v = self.D.item(L.E_T0)
        return None if v != v else v

    @t0.setter
    def t0(self, v: float | None) -> None:
        self.D[L.E_T0] = math.nan if v is None else v

    @property
    def t_last(self) -> float | None:
        """s: the last reading (None: not started; the first step only starts the clock)."""
        v = self.D.item(L.E_T_LAST)
        return None if v != v else v

    @t_last.setter
    def t_last(self, v: float | None) -> None:
        self.D[L.E_T_LAST] = math.nan if v is None else v

    @property
    def m_battery(self) -> float:
        """V (:func:`drivers.kernel.energy_k.battery_volts`)."""
        return energy_k.battery_volts(self.D, self.P)

    @property
    def m_lithium_battery_relative_charge(self) -> float:
        """% (:func:`drivers.kernel.energy_k.relative_charge`)."""
        return energy_k.relative_charge(self.D, self.P)

    @property
    def used_wh(self) -> float:
        return self.used_j / 3600.0

    @property
    def remaining_wh(self) -> float:
        """Energy left in the pack at its open-circuit voltage (Wh)."""
        return max(0.0, self.p.capacity_ah - self.m_coulomb_amphr_total) * self.p.v_open_v

    def mean_power_w(self) -> float:
        span = (self.t_last or 0.0) - (self.t0 or 0.0)
        return self.used_j / span if span > 0 else math.nan

    def endurance_days(self) -> float:
        """Days the pack lasts at this run's mean power."""
        pw = self.mean_power_w()
        return self.remaining_wh * 3600.0 / pw / 86400.0 if pw > 0 else math.nan

    def step(self, t_s: float, state: Mapping[str, Any]) -> None:
        """Charge the interval since the previous cycle from a cycle's state (an observer's view)."""
        self.step_values(t_s, float(state["m_ballast_pumped"]), float(state["m_battpos"]), float(state["m_fin"]),
                         float(state["m_depth"]))

    def step_values(self, t_s: float, pumped_cc: float, battpos_in: float, fin_rad: float,
                    depth_m: float) -> tuple[float, float, float, float]:
        """Charge the interval since the previous call (the first call only starts the clock); returns
        the readings after it, in :data:`READINGS` order (m_battery V, m_coulomb_amphr_total Ah,
        m_coulomb_current A, m_lithium_battery_relative_charge %).

        The driver calls this once per sensor reading with the motors' positions
        and the depth, so the battery sensors the flight software reads are the
        hardware's, as on a glider; plain floats in and out, no mapping (it
        runs every cycle). The readings are
        :attr:`m_battery` and :attr:`m_lithium_battery_relative_charge` themselves
        (one definition of the pack's voltage and charge laws).
        """
        energy_k.battery_step(self.D, self.P, float(t_s), pumped_cc, battpos_in, fin_rad, depth_m)
        return self._readings()

    def _readings(self) -> tuple[float, float, float, float]:
        """The readings now, in :data:`READINGS` order."""
        return (self.m_battery, self.m_coulomb_amphr_total, self.m_coulomb_current,
                self.m_lithium_battery_relative_charge)

    def readings(self) -> dict[str, float]:
        """The battery sensors as the glider names them, for the sensor table."""
        return dict(zip(READINGS, self._readings()))


def low_battery_reason(readings: Mapping[str, float], battery_min_v: float | None = None,
                       remaining_charge_min_pct: float | None = None) -> str | None:
    """Why the glider would abend on its battery (abend's ``b_arg: battery_min(volts)`` /
    ``remaining_charge_min(%)``), or None."""
    if battery_min_v is not None and readings["m_battery"] < battery_min_v:
        return f"m_battery {readings['m_battery']:.2f} V < battery_min {battery_min_v:g} V"
    rc = readings["m_lithium_battery_relative_charge"]
    if remaining_charge_min_pct is not None and rc < remaining_charge_min_pct:
        return f"m_lithium_battery_relative_charge {rc:.1f} % < remaining_charge_min {remaining_charge_min_pct:g} %"
    return None
