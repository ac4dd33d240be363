"""SimDriver: the simdrvr of the Glider Simulator — the only code that knows the truth.

Like ArduPilot SITL's vehicle + sensor models behind the hardware layer: the
flight software calls ``sense()`` (sensor readings, glider names and units),
``actuate(commands)`` (motor targets; they act ``command_latency_s`` later) and
the runner calls ``advance(dt)`` once per cycle. ``truth()`` gives the
simulation-only ``xs_`` state. The driver satisfies
:class:`drivers.protocol.GliderDriver`.

The parts, one job each:

* :mod:`drivers.actuators` -- pump, battery, fin (rate-limited motors,
  :mod:`drivers.motors`), GPS / air-pump switches, the one command-latency queue;
* :mod:`drivers.pitch` -- the damped pitch oscillator about the trim pitch
  tan(pitch_s) = T1 V_bp + T2 battpos + T3, solved exactly per sub-step;
* :mod:`drivers.glide_model` -- net buoyancy, the steady glide of Merckelbach
  et al. (2019) (:mod:`drivers.flight`) and the dynamic glide, the heading
  rate d psi / dt = U (K_fin fin + K_roll sin(roll) sign(gamma));
* :mod:`drivers.integrator` -- the sub-steps of one ``advance``, ending at
  every kink (motor stops, B = 0, the stall's pitch kinks, the pitch snap,
  surface, seafloor), position dx/dt = U cos(gamma) sin(psi) + u_c,
  dy/dt = U cos(gamma) cos(psi) + v_c, dz/dt = w; surface (z = 0, rising:
  floats, drifts with the current) and seafloor (z = water depth, sinking:
  sits on the bottom, no drift);
* :mod:`drivers.current_sampling` -- the true current along the track from a
  plan of one vectorised field call;
* :mod:`drivers.sensing` -- the sensors, the GPS and altimeter, the truth.

This module holds the true state they share (``t``, ``x``, ``y``, ``z`` m + down,
``psi`` rad, ``water_depth_m``, the glide ``U`` / ``gamma`` / ``alpha`` / ``w`` / ``uh``)
and ``advance``.
"""

from __future__ import annotations

import math
import random
from typing import Any, Mapping, Sequence

import numpy as np

from drivers.actuators import ACTUATORS, Actuators, check_commands
from drivers.current_sampling import CurrentSampling
from drivers.energy import EnergyIntegrator
from drivers.environment import Environment
from drivers.flight import G
from drivers.glide_model import GlideModel
from drivers.kernel import advance_k
from drivers.kernel import layout as L
from drivers.kernel.constants import constants, table_columns
from drivers.integrator import TWO_PI, SubStepIntegrator
from drivers.pitch import PitchOscillator
from drivers.sensing import (GPS_INVALID, GPS_STATUS_NO_FIX, GPS_STATUS_VALID, SENSED, TRUTH_FIELDS,
                             TRUTH_ROW_FIELDS, Sensing, SensorNoise)
from drivers.state import StartState
from drivers.vehicle import INCH_M, VehicleConfig
from simstack.geo import metres_per_degree

__all__ = ["SimDriver", "SensorNoise", "ACTUATORS", "GPS_INVALID", "GPS_STATUS_VALID", "GPS_STATUS_NO_FIX",
           "MAX_ADVANCE_S", "TRUTH_FIELDS", "TRUTH_ROW_FIELDS"]

MAX_ADVANCE_S = 3600.0


class SimDriver(Sensing, CurrentSampling, SubStepIntegrator, GlideModel):
    """The simulated glider hardware: vehicle model, environment, true state.

    Parameters: ``vehicle`` (:class:`drivers.vehicle.VehicleConfig`),
    ``environment`` (:class:`drivers.environment.Environment`), ``start``
    (:class:`drivers.state.StartState`); keyword-only ``noise``
    (:class:`SensorNoise`), ``max_substep_s`` (s, while motors move),
    ``max_steady_step_s`` (s, steady flight), ``max_dynamic_step_s`` (s, while
    only the dynamic glide still relaxes; RK4 inner steps follow its fast mode), ``current_plan_s``,
    ``current_plan_points``, ``current_tol_z_m``, ``current_tol_xy_m`` (the
    current plan, see :mod:`drivers.current_sampling`), ``dynamic_snap_mps2`` (m/s^2: the
    dynamic glide is replaced by the steady one plus its lag once the gap
    between them changes more slowly; 0 = never), ``command_latency_s`` (s: how long
    after :meth:`actuate` commands reach the motors; :meth:`set_command_latency`).
    """

    def __init__(self, vehicle: VehicleConfig, environment: Environment, start: StartState | None = None, *,
                 noise: SensorNoise | None = None, max_substep_s: float = 1.0,
                 max_steady_step_s: float = 5.0, max_dynamic_step_s: float = 2.0,
                 current_plan_s: float = 60.0, current_plan_points: int = 16,
                 current_tol_z_m: float = 0.5, current_tol_xy_m: float = 25.0,
                 dynamic_snap_mps2: float = 1e-5, command_latency_s: float = 0.0) -> None:
        #: the state (drivers.kernel.layout): every true-state attribute below is a view of D, the plan's of PLAN
        self.D = np.zeros(L.D_SIZE)
        self.D[L.E_T0] = self.D[L.E_T_LAST] = math.nan
        self.P = np.zeros(L.P_SIZE)  #: the constants (drivers.kernel.constants fills the rest once the parts are made)
        if not isinstance(vehicle, VehicleConfig):
            raise TypeError(f"vehicle must be a drivers.vehicle.VehicleConfig, got {type(vehicle).__name__}")
        if not isinstance(environment, Environment):
            raise TypeError(f"environment must be a drivers.environment.Environment, got {type(environment).__name__}")
        start = start if start is not None else StartState()
        for k, v in (("max_substep_s", max_substep_s), ("max_steady_step_s", max_steady_step_s),
                     ("max_dynamic_step_s", max_dynamic_step_s),
                     ("current_plan_s", current_plan_s), ("current_tol_z_m", current_tol_z_m),
                     ("current_tol_xy_m", current_tol_xy_m)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"SimDriver {k} must be positive, got {v!r}")
        if not (isinstance(current_plan_points, int) and current_plan_points >= 2):
            raise ValueError(f"SimDriver current_plan_points must be an int >= 2, got {current_plan_points!r}")
        if not (math.isfinite(dynamic_snap_mps2) and dynamic_snap_mps2 >= 0):
            raise ValueError(f"SimDriver dynamic_snap_mps2 must be >= 0, got {dynamic_snap_mps2!r}")
        self.vehicle = vehicle
        self.env = environment
        self.noise = noise or SensorNoise()
        self._noisy = self.noise.any()
        self._rng = random.Random(self.noise.seed)
        self._R = np.zeros(len(SENSED))  # the readings, as drivers.kernel.sense_k.sense writes them
        self.max_substep_s = float(max_substep_s)
        self.max_steady_step_s = float(max_steady_step_s)
        self.max_dynamic_step_s = float(max_dynamic_step_s)
        self.current_plan_s = float(current_plan_s)
        self.current_plan_points = current_plan_points
        self.PLAN = np.zeros((L.PLAN_ALL_ROWS, current_plan_points))
        self.current_tol_z_m = float(current_tol_z_m)
        self.current_tol_xy_m = float(current_tol_xy_m)
        self._plan_dt = self.current_plan_s / (current_plan_points - 1)
        self._plan_inv_dt = 1.0 / self._plan_dt
        self._plan_t0 = -math.inf
        self._plan_t1 = -math.inf
        self.table = vehicle.glide_table()
        self._inv_cos_g0 = 1.0 / math.cos(self.table.gamma[0])

        v = vehicle
        pumped = v.pump.maximum - v.pump.stop_distance if start.pumped_cc is None else start.pumped_cc
        batt = 0.5 * (v.battpos.minimum + v.battpos.maximum) if start.battpos_in is None else start.battpos_in
        self.actuators = Actuators(v, pumped, batt, start.fin_rad, self.D, self.P)
        self.actuators.set_command_latency(command_latency_s)
        # the motors, as the integrator steps them (the same objects as the actuators')
        self.pump, self.batt, self.fin = self.actuators.pump, self.actuators.batt, self.actuators.fin
        self.osc = PitchOscillator(v.pitch_wn_rad_s, v.pitch_zeta, self.P)
        # the battery pack: charged per sensor reading with what the motors did (drivers.energy)
        self.battery = EnergyIntegrator.for_vehicle(v, start.amphr_total0, self.D, self.P)
        self._init_constants(v, environment, float(dynamic_snap_mps2))
        self._field_dt = environment.field_t0_s - start.time_s  # field time = t + _field_dt
        constants(self, self.P)  # the constants as the compiled functions read them
        self.TA, self.TF = table_columns(self.table)
        self._init_truth(start)

    def _init_constants(self, v: VehicleConfig, environment: Environment, snap_mps2: float) -> None:
        """The hot path's constants: buoyancy, trim, turn, dynamic-model and frame coefficients."""
        rho = environment.density_kg_m3
        self._rho = rho
        self._rho_g = rho * G
        self._vg_eff = v.volume_m3 * (1.0 + v.thermal_expansion_per_k
                                      * (environment.temperature_c - v.reference_temperature_c))
        self._eps = v.compressibility_per_pa
        self._fg = v.mass_kg * G
        self._t1 = v.T1 * 1e-6
        self._t2 = v.T2 * INCH_M
        self._t3 = v.T3
        self._S = v.area_m2
        self._Sv = v.broadside_cd_area_m2
        self._k_turn = v.turn_gain_per_m
        self._k_roll = v.roll_turn_gain_per_m
        self._roll0 = v.roll_offset_rad
        self._roll_fin = v.roll_per_fin
        self._wn_pos = v.pitch_wn_rad_s > 0.0  # False: the pitch jumps to the static pitch
        self._dynamic = v.flight_model == "dynamic"
        self._mg = v.mass_kg
        self._k1, self._k2 = v.added_mass_k1, v.added_mass_k2
        self._a_lift = v.aw + v.ah
        self._cd0, self._cd1 = v.cd0, v.cd1_value
        self._alin = v.stall_aoa_rad
        self._cd_bs = v.broadside_cd_area_m2 / v.area_m2
        self._lam_fast = 0.5 * self._rho * v.area_m2 * self._a_lift / (v.mass_kg * (1.0 + v.added_mass_k2))
        self.dyn_active = False
        self._db_dz = self._rho_g * self._vg_eff * self._eps * self._rho_g  # N/m: hull compression
        # The dynamic glide is replaced by the steady one plus a constant lag once the gap
        # between them changes by less than snap_mps2 (m/s^2): on a straight leg the
        # steady glide drifts with depth (hull compression) and the dynamic one follows ~13 s
        # late, ~5e-4 m/s behind; that lag is kept. 0: never snap.
        self._snap_tol = snap_mps2
        self._snap_gap = 5e-3  # m/s: a larger gap is a transient, not a lag
        self._inner_lh = 1.5  # lambda h of RK4's inner steps (accuracy flat below ~1.5)
        self._gap_u = self._gap_w = math.inf
        self._snap_calm = 0
        self._lag_u = self._lag_w = 0.0
        self.u_dyn = 0.0
        self.w_up = 0.0
        self._m_lat, self._m_lon = metres_per_degree(environment.frame.lat0_deg)
        self._lat0 = environment.frame.lat0_deg
        self._lon0 = environment.frame.lon0_deg
        self._field = environment.field
        self._depth_varies = callable(environment.water_depth_m)  # a seafloor that varies (frozen Environment)

    def _init_truth(self, start: StartState) -> None:
        """The true state at the start: position, heading, the glide at the trim pitch, the current."""
        self.t = float(start.time_s)
        self.t_start = self.t
        self.x = float(start.x_m)
        self.y = float(start.y_m)
        self.z = float(start.depth_m)
        self.psi = float(start.heading_rad) % TWO_PI
        self.uc = 0.0
        self.vc = 0.0
        self.water_depth_m = self.env.water_depth_at(self.x, self.y)
        if self.z > self.water_depth_m:
            raise ValueError(f"StartState.depth_m {self.z} m is below the seafloor ({self.water_depth_m} m)")
        self._gps_lat = GPS_INVALID
        self._gps_lon = GPS_INVALID
        self.on_bottom = False
        self.at_surface = False
        self.current_calls = 0  #: vectorised CurrentField.velocity calls made
        self.current_points = 0  #: points evaluated in them
        self.pitch_static = self._static_pitch()
        self.pitch_end = self.pitch_static
        self.pitch_rate = 0.0
        self.pitch_settling = False
        self._flight(self.pitch_static)
        if self._dynamic and self._snap_tol == 0.0:
            self.dyn_active = True  # never snapping: the dynamic glide throughout
        self._plan_current()
        self.uc, self.vc = self._plan_u[0], self._plan_v[0]

    # ------------------------------------------------------------ interface
    @property
    def command_latency_s(self) -> float:
        """s: how long after :meth:`actuate` commands reach the motors."""
        return self.actuators.command_latency_s

    def set_command_latency(self, latency_s: float) -> None:
        """Commands actuated from now on reach the motors ``latency_s`` (>= 0) seconds later."""
        self.actuators.set_command_latency(latency_s)

    @property
    def Q(self) -> np.ndarray:
        """The latency queue's rows (drivers.kernel.layout; it grows when full)."""
        return self.actuators.Q

    @property
    def _ss(self) -> tuple[float, float, float, float, float, bool]:
        """The steady glide (U, gamma, alpha, w, uh, stalled) at the last glide taken (zeroed resting)."""
        d = self.D
        return (d.item(L.SS0), d.item(L.SS1), d.item(L.SS2), d.item(L.SS3), d.item(L.SS4), d.item(L.SS5) != 0.0)

    @_ss.setter
    def _ss(self, ss: Any) -> None:
        self.D[L.SS0:L.SS5 + 1] = ss

    def actuate(self, commands: Mapping[str, float]) -> None:
        """Send motor targets and switches: c_fin (rad), c_battpos (in), c_de_oil_vol or
        c_ballast_pumped (cc, the same pump), c_gps_on (0/1), c_air_pump (0/1); they act
        ``command_latency_s`` later (0: now), where a sub-step of :meth:`advance` ends."""
        self.actuators.send(commands)

    def advance(self, dt_s: float, schedule: Sequence[tuple[float, Mapping[str, float]]] = ()) -> None:
        """Advance the truth by ``dt_s`` seconds (0 < dt <= 3600).

        Commands due within the step (sent with a latency) act where they fall due, at the end of a
        sub-step. ``schedule``: more (offset s, commands) pairs to act on the way, offsets ascending
        within [0, dt_s] -- the same flight as advancing to each offset and actuating there without
        latency, without the end-of-step bookkeeping between.
        """
        dt = float(dt_s)
        if not (dt > 0.0 and dt <= MAX_ADVANCE_S):
            raise ValueError(f"advance(dt_s): dt must be in (0, {MAX_ADVANCE_S:.0f}] s, got {dt_s!r}")
        if schedule:
            prev = 0.0
            for off, _ in schedule:  # checked whole first: a bad schedule moves nothing
                if not (prev <= off <= dt):
                    raise ValueError(f"advance: schedule offsets must ascend within [0, {dt:g}] s, got {off!r}")
                prev = off
            explicit = [(off, check_commands(c)) for off, c in schedule]
            due = sorted([*self.actuators.due_within(dt), *explicit], key=lambda e: e[0])
        elif self.P[L.FIELD_KIND] == 0.0 and not self._depth_varies:  # the whole step in one call
            points0 = self.current_points
            advance_k.advance(self.D, self.P, self.TA, self.TF, self.PLAN, self.actuators.Q, dt)
            self._count_uniform(points0)
            return
        else:
            due = self.actuators.due_within(dt)
        t_end = self.t + dt
        if due:
            done = 0.0
            for off, cmds in due:
                if off > done:
                    self._integrate(off - done)
                    done = off
                self.actuators.apply(cmds)
            if dt > done:
                self._integrate(dt - done)
        else:
            self._integrate(dt)
        self._end_of_step(t_end, dt)

    def _end_of_step(self, t_end: float, dt: float) -> None:
        """Seafloor under the new position, the clock, the glide at the end pitch, the GPS's time up
        (:func:`drivers.kernel.advance_k.end_of_step`)."""
        if self._depth_varies:
            self.water_depth_m = self.env.water_depth_at(self.x, self.y)
            if self.z > self.water_depth_m:  # moved over shoaling ground: pushed up the slope
                self.z = self.water_depth_m
        advance_k.end_of_step(self.D, self.P, self.TA, self.TF, t_end, dt)


def _plan_row(r: int) -> property:
    """The current plan's row ``r`` (drivers.kernel.layout PLAN_X .. PLAN_VZ) as an attribute."""
    def get(self: SimDriver) -> np.ndarray:
        return self.PLAN[r]

    def put(self: SimDriver, v: Any) -> None:
        self.PLAN[r] = v
    return property(get, put)


_BLOCK_OWNED = {"gps_on", "air_pump", "gps_up_s", *EnergyIntegrator._VIEWS}  # views of the actuators / battery
for _name, _view in L.views(L.D_TABLE, "D").items():
    if _name not in _BLOCK_OWNED:
        setattr(SimDriver, _name, _view)
for _r, _name in enumerate(("_plan_x", "_plan_y", "_plan_z", "_plan_u", "_plan_v", "_plan_uz", "_plan_vz")):
    setattr(SimDriver, _name, _plan_row(_r))
