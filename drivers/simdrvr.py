"""SimDriver: the simdrvr of the Glider Simulator — the only code that knows the truth.

Like ArduPilot SITL's vehicle + sensor models behind the hardware layer: the
flight software calls ``sense()`` (sensor readings, glider names and units),
``actuate(commands)`` (motor targets) and the runner calls ``advance(dt)``
once per cycle. ``truth()`` gives the simulation-only ``xs_`` state.

One ``advance(dt)`` integrates (all SI; depth z + down; compass heading psi):

* motors: rate-limited moves toward their targets (:mod:`drivers.motors`),
* pitch: the static trim pitch tan(pitch_s) = T1 V_bp + T2 battpos + T3,
  followed by the damped pitch oscillator (exact solution per sub-step for a
  static pitch on a parabola through its start, middle and end values),
* flight: the steady glide of Merckelbach et al. (2019) at the current net
  buoyancy and pitch (:mod:`drivers.flight`): in steady flight at the midpoint
  of each sub-step; in transients by Simpson's rule with sqrt|B| integrated
  exactly (:meth:`SimDriver._steady_transient`), sub-steps ending at every
  kink (motor stops, B = 0, the stall's pitch kinks, the pitch snap), so that
  the truth converges with the sub-step (``tests/test_drivers_convergence.py``),
* heading: d psi / dt = U (K_fin fin + K_roll sin(roll) sign(gamma)),
* position: dx/dt = U cos(gamma) sin(psi) + u_c, dy/dt = U cos(gamma) cos(psi) + v_c,
  dz/dt = w, with the true current (u_c, v_c) at the true position, depth, time,
* surface (z = 0, rising: floats, drifts with the current) and seafloor
  (z = water depth, sinking: sits on the bottom, no drift).

Sub-steps: while a motor moves, sub-steps of at most ``max_substep_s`` (the
buoyancy and pitch change; a sub-step ends where a motor stops, the glider
surfaces or lands); while the pitch swings out and the dynamic glide relaxes,
at most ``max_dynamic_step_s`` (the pitch is exact, the dynamic model takes
RK4 inner steps as its fast mode needs); in steady flight at most
``max_steady_step_s`` (the glide is constant, the midpoint heading makes turns
second order).

The current: a scalar ``CurrentField.velocity`` call costs tens of µs (the
paper's jet is ~30 numpy operations), as much as a vectorised call on 16
points. So the driver plans: it predicts its own track ``current_plan_s``
ahead (present glide, heading and turn rate, depth clamped to the surface
and seafloor) at ``current_plan_points`` times, evaluates the field there in
ONE vectorised call, and takes the current at each sub-step's midpoint time
by linear interpolation along that plan; the same call evaluates every
point 0.25 m deeper too, so the plan carries the current's depth gradient
and corrects for the glider being off the planned depth (first order: exact
for the paper's wind layer, which varies 0.5 m/s over 15 m). The plan is
redone when it runs out or when the true state leaves it by more than
``current_tol_z_m`` in depth or ``current_tol_xy_m`` horizontally: in steady
flight one field call per minute, around inflections a few. A uniform
current is exact whatever the plan.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from drivers.environment import Environment
from drivers.flight import G, dynamic_accel, glide_tuple, inverse_mass_matrix
from drivers.motors import Motor
from drivers.state import StartState
from drivers.vehicle import INCH_M, VehicleConfig
from simstack.geo import metres_per_degree

TWO_PI = 2.0 * math.pi
GPS_INVALID = 69696969.0  #: the Slocum's "no value yet" for m_gps_lat / m_gps_lon
GPS_STATUS_VALID = 0.0
GPS_STATUS_NO_FIX = 1.0
MAX_ADVANCE_S = 3600.0
_PLAN_DZ = 0.25  #: m: the current plan's depth offset for the gradient
_SNAP_CALM_STEPS = 3  #: sub-steps in a row with a settled gap before the dynamic glide snaps to the steady one

ACTUATORS = ("c_fin", "c_battpos", "c_de_oil_vol", "c_ballast_pumped", "c_gps_on", "c_air_pump")


@dataclass(frozen=True)
class SensorNoise:
    """Gaussian sensor noise (1 sigma; 0 = off), drawn from a seeded generator."""

    depth_m: float = 0.0
    pitch_rad: float = 0.0
    roll_rad: float = 0.0
    heading_rad: float = 0.0
    altitude_m: float = 0.0
    gps_m: float = 0.0
    seed: int = 0

    def any(self) -> bool:
        return any(v > 0 for v in (self.depth_m, self.pitch_rad, self.roll_rad, self.heading_rad,
                                   self.altitude_m, self.gps_m))


def _ddmm(deg: float) -> float:
    """Decimal degrees -> signed DDMM.mmm (plain float, hot path)."""
    a = -deg if deg < 0 else deg
    w = math.floor(a)
    v = w * 100.0 + (a - w) * 60.0
    return -v if deg < 0 else v


class SimDriver:
    """The simulated glider hardware: vehicle model, environment, true state.

    Parameters: ``vehicle`` (:class:`drivers.vehicle.VehicleConfig`),
    ``environment`` (:class:`drivers.environment.Environment`), ``start``
    (:class:`drivers.state.StartState`); keyword-only ``noise``
    (:class:`SensorNoise`), ``max_substep_s`` (s, while motors move),
    ``max_steady_step_s`` (s, steady flight), ``max_dynamic_step_s`` (s, while
    only the dynamic glide still relaxes; RK4 inner steps follow its fast mode), ``current_plan_s``,
    ``current_plan_points``, ``current_tol_z_m``, ``current_tol_xy_m`` (the
    current plan, see the module docstring), ``dynamic_snap_mps2`` (m/s^2: the
    dynamic glide is replaced by the steady one plus its lag once the gap
    between them changes more slowly; 0 = never).
    """

    def __init__(self, vehicle: VehicleConfig, environment: Environment, start: StartState | None = None, *,
                 noise: SensorNoise | None = None, max_substep_s: float = 1.0,
                 max_steady_step_s: float = 5.0, max_dynamic_step_s: float = 2.0,
                 current_plan_s: float = 60.0, current_plan_points: int = 16,
                 current_tol_z_m: float = 0.5, current_tol_xy_m: float = 25.0,
                 dynamic_snap_mps2: float = 1e-5) -> None:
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
        self.vehicle = vehicle
        self.env = environment
        self.noise = noise or SensorNoise()
        self._noisy = self.noise.any()
        self._rng = random.Random(self.noise.seed)
        self.max_substep_s = float(max_substep_s)
        self.max_steady_step_s = float(max_steady_step_s)
        self.max_dynamic_step_s = float(max_dynamic_step_s)
        if not (isinstance(current_plan_points, int) and current_plan_points >= 2):
            raise ValueError(f"SimDriver current_plan_points must be an int >= 2, got {current_plan_points!r}")
        self.current_plan_s = float(current_plan_s)
        self.current_plan_points = current_plan_points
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
        self.pump = Motor(v.pump, pumped)
        self.batt = Motor(v.battpos, batt)
        self.fin = Motor(v.fin, start.fin_rad)

        # constants of the hot path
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
        self._wn = v.pitch_wn_rad_s
        self._sig = v.pitch_zeta * v.pitch_wn_rad_s
        self._wd = v.pitch_wn_rad_s * math.sqrt(1.0 - v.pitch_zeta**2) if v.pitch_wn_rad_s > 0 else 0.0
        self._inv_wd = 1.0 / self._wd if self._wd > 0 else 0.0
        self._wn2 = v.pitch_wn_rad_s**2
        self._ramp_k = 2.0 * v.pitch_zeta / v.pitch_wn_rad_s if v.pitch_wn_rad_s > 0 else 0.0
        self._dynamic = v.flight_model == "dynamic"
        self._mg = v.mass_kg
        self._k1, self._k2 = v.added_mass_k1, v.added_mass_k2
        self._a_lift = v.aw + v.ah
        self._cd0, self._cd1 = v.cd0, v.cd1_value
        self._alin = v.stall_aoa_rad
        self._cd_bs = v.broadside_cd_area_m2 / v.area_m2
        self._lam_fast = 0.5 * self._rho * v.area_m2 * self._a_lift / (v.mass_kg * (1.0 + v.added_mass_k2))
        self.dyn_active = False
        pm_ = self.table.min_pitch_rad
        self._kinks = (-pm_, 0.0, pm_)  # pitch (rad) of the steady glide's stall kinks
        self._node_cache = None  # (t, pitch, sign B, glide per sqrt(N)) of the last Simpson end node
        self._snap_p, self._snap_q, self._pmid = 5e-4, 5e-5, 1.0
        self._db_dz = self._rho_g * self._vg_eff * self._eps * self._rho_g  # N/m: hull compression
        # The dynamic glide is replaced by the steady one plus a constant lag once the gap
        # between them changes by less than dynamic_snap_mps2 (m/s^2): on a straight leg the
        # steady glide drifts with depth (hull compression) and the dynamic one follows ~13 s
        # late, ~5e-4 m/s behind; that lag is kept. 0: never snap.
        if not (math.isfinite(dynamic_snap_mps2) and dynamic_snap_mps2 >= 0):
            raise ValueError(f"SimDriver dynamic_snap_mps2 must be >= 0, got {dynamic_snap_mps2!r}")
        self._snap_tol = float(dynamic_snap_mps2)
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
        self._field_dt = environment.field_t0_s - start.time_s  # field time = t + _field_dt

        # the truth
        self.t = float(start.time_s)
        self.t_start = self.t
        self.x = float(start.x_m)
        self.y = float(start.y_m)
        self.z = float(start.depth_m)
        self.psi = float(start.heading_rad) % TWO_PI
        self.uc = 0.0
        self.vc = 0.0
        self.wd = environment.water_depth_at(self.x, self.y)
        if self.z > self.wd:
            raise ValueError(f"StartState.depth_m {self.z} m is below the seafloor ({self.wd} m)")
        self.gps_on = False
        self.air_pump = False
        self._gps_timer = 0.0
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

    # ------------------------------------------------------------ physics
    def _static_pitch(self) -> float:
        """Trim pitch (rad) at the present motor positions: atan(T1 V_bp + T2 battpos + T3)."""
        return math.atan(self._t1 * self.pump.position + self._t2 * self.batt.position + self._t3)

    def _pitch_after(self, pitch: float, rate: float, t0: float, t1: float, h: float) -> tuple[float, float]:
        """Exact solution of the damped pitch oscillator after ``h`` s, the static pitch ramping t0 -> t1.

        With the ramp T(t) = t0 + c t (c = (t1 - t0) / h) the particular solution is
        T(t) - 2 zeta c / wn; the rest e obeys the free oscillator:
        e(h) = exp(-s h) (e0 cos(wd h) + (q0 + s e0) / wd sin(wd h)),
        q(h) = exp(-s h) (q0 cos(wd h) - (wn^2 e0 + s q0) / wd sin(wd h)), s = zeta wn,
        wd = wn sqrt(1 - zeta^2). Exact for any h (stable at any sub-step), and
        for the piecewise-linear static pitch of motors moving at constant speed.
        """
        c = (t1 - t0) / h
        off = self._ramp_k * c
        e0 = pitch - (t0 - off)
        q0 = rate - c
        sig, wd, iwd = self._sig, self._wd, self._inv_wd
        ex = math.exp(-sig * h)
        co = math.cos(wd * h)
        sn = math.sin(wd * h)
        e = ex * (e0 * co + (q0 + sig * e0) * iwd * sn)
        q = ex * (q0 * co - (self._wn2 * e0 + sig * q0) * iwd * sn)
        return t1 - off + e, c + q

    def _buoyancy(self, z: float, pumped_cc: float) -> float:
        """Net buoyancy F_B - F_g (N, + up) at depth ``z`` (m) with ``pumped_cc`` (cc) pumped."""
        return self._rho_g * (self._vg_eff * (1.0 - self._eps * self._rho_g * z) + pumped_cc * 1e-6) - self._fg

    def _static_pitch_in(self, tau: float, p_bar: float) -> float:
        """Trim pitch (rad) ``tau`` s ahead with the pump and battery moving on at their speeds
        (``tau`` within the present sub-step, which ends before a motor stops)."""
        v0 = v1 = 0.0
        for j, m in ((0, self.pump), (1, self.batt)):
            pos = m.position
            if m.moving:
                err = m.target - pos
                r = m.rate_at(err, p_bar) * tau
                dist = abs(err) - m.cfg.stop_distance  # as Motor.step: it stops there
                if r > dist:
                    r = dist if dist > 0.0 else 0.0
                pos = pos + r if err > 0 else pos - r
            if j == 0:
                v0 = pos
            else:
                v1 = pos
        return math.atan(self._t1 * v0 + self._t2 * v1 + self._t3)

    def _time_to_stall_kink(self, h: float, p_bar: float) -> tuple[float, tuple[float, float, float, float]]:
        """(Seconds <= h until the pitch first crosses 0 or +-min_pitch_rad, where the steady glide
        has kinks (h: none within the sub-step); (pitch, rate) at h/2 and h). The pitch is the
        exact oscillator; regula falsi (Illinois) on it within the half sub-step that brackets
        the crossing."""
        p0, q0, T0 = self.pitch_end, self.pitch_rate, self.pitch_static
        hh = 0.5 * h
        ramp = self.pump.moving or self.batt.moving
        if ramp:
            Tm = self._static_pitch_in(hh, p_bar)
            T1 = self._static_pitch_in(h, p_bar)
            pm, qm = self._pitch_quadratic(p0, q0, T0, Tm, T1, h, hh)
            p1, q1 = self._pitch_quadratic(p0, q0, T0, Tm, T1, h, h)
        else:
            pm, qm = self._pitch_after(p0, q0, T0, T0, hh)
            p1, q1 = self._pitch_after(pm, qm, T0, T0, hh)
        nodes = (pm, qm, p1, q1)
        lo_p = p0 if p0 < pm else pm
        lo_p = lo_p if lo_p < p1 else p1
        hi_p = p0 if p0 > pm else pm
        hi_p = hi_p if hi_p > p1 else p1
        kinks = self._kinks
        reach = kinks[-1]
        if not (lo_p < reach and hi_p > -reach):
            return h, nodes  # no kink in reach (the usual case: a swing at +-26 deg)

        def pitch(tau: float) -> float:
            if ramp:
                return self._pitch_quadratic(p0, q0, T0, Tm, T1, h, tau)[0]
            return self._pitch_after(p0, q0, T0, T0, tau)[0]
        best = h
        for k in kinks:
            if not lo_p < k < hi_p:
                continue
            for ta, fa, tb, fb in ((0.0, p0 - k, hh, pm - k), (hh, pm - k, h, p1 - k)):
                if fa * fb < 0.0 and ta < best:
                    side = 0
                    for _ in range(40):
                        tc = (ta * fb - tb * fa) / (fb - fa)
                        fc = pitch(tc) - k
                        if fc == 0.0 or tb - ta < 1e-9:
                            break
                        if fc * fa < 0.0:
                            tb, fb = tc, fc
                            if side == -1:
                                fa *= 0.5
                            side = -1
                        else:
                            ta, fa = tc, fc
                            if side == 1:
                                fb *= 0.5
                            side = 1
                        if abs(fc) < 1e-13:
                            break
                    best = tc if tc < best else best
                    break
        return best, nodes

    def _node_turn_rate(self, U: float, uh: float, gamma: float, stalled: bool, fin: float) -> float:
        """:meth:`_turn_rate` for a glide (U, uh, gamma, stalled) and fin angle (rad) given."""
        if uh == 0.0:
            return 0.0
        if stalled:
            sp = uh * self._inv_cos_g0
            U = sp if sp < U else U
        r = self._k_turn * fin
        if self._k_roll != 0.0:
            r += self._k_roll * math.sin(self._roll0 + self._roll_fin * fin) * (1.0 if gamma > 0 else -1.0)
        return U * r

    def _steady_transient(self, h: float, z_mid: float, pump0: float, pump_mid: float, p0: float, pm: float,
                          p1: float, fin0: float, fin_mid: float) -> tuple[float, float, float, float, float]:
        """Mean (uh, w, uh sin(psi), uh cos(psi)) over a sub-step of the steady glide in a transient, and
        the heading at its end: Simpson's rule on the glide at the sub-step's start, middle and end.

        While motors move or the pitch swings, the glide changes within the sub-step and
        the midpoint rule is only second order; the pitch is exact at the three nodes (the
        oscillator), the pump and fin are linear in time. The steady glide is sqrt|B|
        times a function of the pitch alone (:func:`drivers.flight.glide_tuple` with
        |B| = 1 N): sqrt|B| of the linear buoyancy is integrated exactly against the
        parabola of that function (sqrt has no derivative where B crosses zero, where a
        sub-step ends; a plain Simpson rule would lose its order there). The heading
        integrates the nodes' turn rates (quadratic); the horizontal velocity is weighted
        by sin / cos of the heading at each node. Fourth order where the glide is smooth.
        """
        z0 = self.z
        z1 = z0 + h * self.w
        if z1 < 0.0:
            z1 = 0.0
        elif z1 > self.wd:
            z1 = self.wd
        bm = self.net_buoyancy_n
        # _buoyancy(z0, pump0) and _buoyancy(z1, pump position), inlined (same arithmetic)
        rg, vg, eps, fg = self._rho_g, self._vg_eff, self._eps, self._fg
        b0 = rg * (vg * (1.0 - eps * rg * z0) + pump0 * 1e-6) - fg
        b1 = rg * (vg * (1.0 - eps * rg * z1) + self.pump.position * 1e-6) - fg
        sg = 1.0 if bm > 0.0 else -1.0
        tab, rho, S, Sv = self.table, self._rho, self._S, self._Sv
        # the start node is the previous sub-step's end node unless something jumped (a snap)
        c = self._node_cache
        if c is not None and c[0] == self.t and c[1] == p0 and c[2] == sg:
            g0 = c[3]
        else:
            g0 = glide_tuple(tab, sg, p0, rho, S, Sv)
        # the middle node: the glide _flight just computed at (pm, bm), per sqrt(N)
        ss = self._ss
        qi = 1.0 / math.sqrt(bm * sg)
        gm = (ss[0] * qi, ss[1], ss[2], ss[3] * qi, ss[4] * qi, ss[5])
        g1 = glide_tuple(tab, sg, p1, rho, S, Sv)
        self._node_cache = (self.t + h, p1, sg, g1)
        # a node just across a zero of B (the crossing's rounding) counts as 0
        a0 = b0 * sg if b0 * sg > 0.0 else 0.0
        a1 = b1 * sg if b1 * sg > 0.0 else 0.0
        am = bm * sg
        d = a1 - a0
        big = a1 if a1 > a0 else a0
        if d * d > 0.0025 * big * big:
            # moments m_j = int_0^1 sqrt(a0 + d tau) tau^j dtau (exact), then the weights of
            # the parabola through the nodes (Lagrange basis at 0, 1/2, 1)
            r0, r1 = math.sqrt(a0), math.sqrt(a1)
            s3 = (a1 * r1 - a0 * r0) / 1.5
            s5 = (a1 * a1 * r1 - a0 * a0 * r0) / 2.5
            s7 = (a1 * a1 * a1 * r1 - a0 * a0 * a0 * r0) / 3.5
            m0 = s3 / d
            m1 = (s5 - a0 * s3) / (d * d)
            m2 = (s7 - 2.0 * a0 * s5 + a0 * a0 * s3) / (d * d * d)
            w0 = 2.0 * m2 - 3.0 * m1 + m0
            wm = 4.0 * (m1 - m2)
            w1 = 2.0 * m2 - m1
        else:
            w0 = math.sqrt(a0) / 6.0
            wm = 4.0 * math.sqrt(am) / 6.0
            w1 = math.sqrt(a1) / 6.0
        fin1 = self.fin.position
        q0, qm, q1 = math.sqrt(a0), math.sqrt(am), math.sqrt(a1)
        icg, kt, kr, roll0, rfin = self._inv_cos_g0, self._k_turn, self._k_roll, self._roll0, self._roll_fin
        # r0 = self._node_turn_rate(q0 * g0[0], q0 * g0[4], g0[1], g0[5], fin0), inlined
        uh_ = q0 * g0[4]
        if uh_ == 0.0:
            r0 = 0.0
        else:
            U_ = q0 * g0[0]
            if g0[5]:
                sp = uh_ * icg
                U_ = sp if sp < U_ else U_
            rr = kt * fin0
            if kr != 0.0:
                rr += kr * math.sin(roll0 + rfin * fin0) * (1.0 if g0[1] > 0 else -1.0)
            r0 = U_ * rr
        # rm = self._node_turn_rate(qm * gm[0], qm * gm[4], gm[1], gm[5], fin_mid), inlined
        uh_ = qm * gm[4]
        if uh_ == 0.0:
            rm = 0.0
        else:
            U_ = qm * gm[0]
            if gm[5]:
                sp = uh_ * icg
                U_ = sp if sp < U_ else U_
            rr = kt * fin_mid
            if kr != 0.0:
                rr += kr * math.sin(roll0 + rfin * fin_mid) * (1.0 if gm[1] > 0 else -1.0)
            rm = U_ * rr
        # r1 = self._node_turn_rate(q1 * g1[0], q1 * g1[4], g1[1], g1[5], fin1), inlined
        uh_ = q1 * g1[4]
        if uh_ == 0.0:
            r1 = 0.0
        else:
            U_ = q1 * g1[0]
            if g1[5]:
                sp = uh_ * icg
                U_ = sp if sp < U_ else U_
            rr = kt * fin1
            if kr != 0.0:
                rr += kr * math.sin(roll0 + rfin * fin1) * (1.0 if g1[1] > 0 else -1.0)
            r1 = U_ * rr
        psi0 = self.psi
        psim = psi0 + h * (5.0 * r0 + 8.0 * rm - r1) / 24.0
        psi1 = psi0 + h * (r0 + 4.0 * rm + r1) / 6.0
        u0, um, u1 = w0 * g0[4], wm * gm[4], w1 * g1[4]
        return (u0 + um + u1, w0 * g0[3] + wm * gm[3] + w1 * g1[3],
                u0 * math.sin(psi0) + um * math.sin(psim) + u1 * math.sin(psi1),
                u0 * math.cos(psi0) + um * math.cos(psim) + u1 * math.cos(psi1), psi1)

    def _snap_envelope(self, e: float, q: float) -> float:
        """The free pitch swing's envelope over the snap tolerances (> 1: keep integrating it).

        With the static pitch constant the rest e = pitch - pitch_static and its rate q
        swing as exp(-s t) (C cos(wd t) + D sin(wd t)); e^2 + ((q + s e) / wd)^2 and
        q^2 + ((wn^2 e + s q) / wd)^2 are then exactly exp(-2 s t) times constants: the
        envelope decays smoothly, so the instant it crosses the tolerances can be found
        (:meth:`_time_to_snap`) and does not depend on where sub-steps end.
        """
        sig, iwd, sp, sq = self._sig, self._inv_wd, self._snap_p, self._snap_q
        a = (e * e + ((q + sig * e) * iwd) ** 2) / (sp * sp)
        b = (q * q + ((self._wn2 * e + sig * q) * iwd) ** 2) / (sq * sq)
        return math.sqrt(a if a > b else b)

    def _time_to_snap(self) -> float:
        """Seconds until the free pitch swing's envelope is within the snap tolerances (0: now)."""
        env = self._snap_envelope(self.pitch_end - self.pitch_static, self.pitch_rate)
        return math.log(env) / self._sig if env > 1.0 else 0.0

    def _pitch_quadratic(self, pitch: float, rate: float, t0: float, tm: float, t1: float, h: float,
                         tau: float) -> tuple[float, float]:
        """Exact pitch oscillator after ``tau`` s, the static pitch a parabola through t0, tm, t1
        at 0, h/2, h (rad; the trim pitch atan(linear) of motors at constant speed is not a
        ramp: a parabola makes the pitch third order in the sub-step).

        T(t) = t0 + c1 t + c2 t^2 has the particular solution P = A + B t + c2 t^2 with
        B = c1 - 4 s c2 / wn^2, A = t0 - 2 (c2 + s B) / wn^2 (s = zeta wn); the rest
        obeys the free oscillator (see :meth:`_pitch_after`).
        """
        c2 = 2.0 * (t0 - 2.0 * tm + t1) / (h * h)
        c1 = (t1 - t0) / h - c2 * h
        sig, wn2 = self._sig, self._wn2
        B = c1 - 4.0 * sig * c2 / wn2
        A = t0 - 2.0 * (c2 + sig * B) / wn2
        e0 = pitch - A
        q0 = rate - B
        ex = math.exp(-sig * tau)
        wd, iwd = self._wd, self._inv_wd
        co = math.cos(wd * tau)
        sn = math.sin(wd * tau)
        e = ex * (e0 * co + (q0 + sig * e0) * iwd * sn)
        q = ex * (q0 * co - (wn2 * e0 + sig * q0) * iwd * sn)
        return A + B * tau + c2 * tau * tau + e, B + 2.0 * c2 * tau + q

    def _flight(self, pitch: float, z_buoyancy: float | None = None, pumped_cc: float | None = None) -> None:
        """Steady glide at ``pitch`` (rad), pump volume ``pumped_cc`` (None: the present one), hull
        compressed at ``z_buoyancy`` (m; None: the present depth; the integrator passes the
        sub-step's midpoint values)."""
        self.pitch = pitch
        z = self.z
        zb = z if z_buoyancy is None else z_buoyancy
        vp = self.pump.position if pumped_cc is None else pumped_cc
        rg = self._rho_g
        fb = rg * (self._vg_eff * (1.0 - self._eps * rg * zb) + vp * 1e-6)
        b = self.net_buoyancy_n = fb - self._fg
        ss = glide_tuple(self.table, b, pitch, self._rho, self._S, self._Sv)
        w = ss[3]
        at_surface = self.at_surface = w < 0.0 and z <= 0.0  # buoyant at the surface: floats
        on_bottom = self.on_bottom = w > 0.0 and z >= self.wd  # heavy on the seafloor: rests
        if at_surface or on_bottom:
            ss = (0.0, ss[1], ss[2], 0.0, 0.0, ss[5])
        self._ss = ss
        if not self.dyn_active:
            lag_u, lag_w = self._lag_u, self._lag_w
            if at_surface or on_bottom or (lag_u == 0.0 and lag_w == 0.0):
                self.U, self.gamma, self.alpha, self.w, uh, self.stalled = ss
                self.uh = uh
                self._lag_u = self._lag_w = 0.0
                self.u_dyn, self.w_up = uh, -ss[3]
            else:
                # the steady glide plus the dynamic glide's lag behind it, as measured when it
                # settled (the buoyancy drifts with depth; the velocity follows ~13 s late)
                uh = ss[4] + lag_u
                wd = ss[3] + lag_w
                self.uh, self.w = uh, wd
                self.U = math.sqrt(uh * uh + wd * wd)
                self.gamma = math.atan2(-wd, uh)
                self.alpha = self.gamma - pitch
                self.stalled = ss[5]
                self.u_dyn, self.w_up = uh, -wd
        elif at_surface or on_bottom:
            self.u_dyn = self.w_up = 0.0
            self._publish_dyn(pitch)

    def _publish_dyn(self, pitch: float) -> None:
        """U, gamma, alpha, w, uh from the dynamic model's (u, w_up)."""
        u, wu = self.u_dyn, self.w_up
        self.U = math.sqrt(u * u + wu * wu)
        self.gamma = math.atan2(wu, u) if self.U > 0.0 else self._ss[1]
        self.alpha = self.gamma - pitch if self.U > 0.0 else 0.0
        self.w = -wu
        self.uh = u
        self.stalled = abs(self.alpha) > self._alin

    def _dyn_step(self, h: float, p0: float, pm: float, p1: float, b0: float, bm: float,
                  b1: float) -> tuple[float, float]:
        """Integrate the dynamic model over ``h`` s with RK4 (inner steps as the fast mode needs).

        The inputs vary over the step (motors move, the pitch swings): the
        stages take pitch and net buoyancy interpolated (quadratically) through
        their start (p0, b0), midpoint (pm, bm) and end (p1, b1) values, as
        gliderflight's integrator takes them at the step's ends and middle.
        The inner step keeps lambda h <= 1.5 for the fast (angle of attack)
        mode, lambda = rho S U (a_w + a_h) / (2 m (1 + k2)) (RK4 is stable to
        2.8; the step study shows no gain below 1.5). The mass matrix is taken
        at each inner step's middle pitch. Returns the step's mean
        (horizontal, vertical + down) velocity (RK4 weights). The same weights
        give the step's mean flow speed past the fin (``_dyn_fin_speed``, the
        stall rule of :meth:`_turn_rate` at every stage) and that speed signed
        by climb / dive (``_dyn_fin_speed_signed``, for the heel's turn): the
        heading then integrates the turn rate of the changing speed, not of
        the step's end speed (which put ~1 m of track error into every
        inflection of a heeled glider at the default sub-step).
        """
        if self.at_surface or self.on_bottom:
            self.u_dyn = self.w_up = 0.0
            self._dyn_fin_speed = self._dyn_fin_speed_signed = 0.0
            self._publish_dyn(pm)
            return 0.0, 0.0
        mg, k1, k2 = self._mg, self._k1, self._k2
        rho, S, a, cd0, cd1, al, cbs = (self._rho, self._S, self._a_lift, self._cd0, self._cd1,
                                        self._alin, self._cd_bs)
        lam = self._lam_fast * (self.U if self.U > 0.05 else 0.05)
        n = int(lam * h / self._inner_lh) + 1
        hi = h / n
        hh = 0.5 * hi
        const = p0 == pm == p1 and b0 == bm == b1
        u, w = self.u_dyn, self.w_up
        sx = sz = ss_ = sg_ = 0.0
        turning = self._k_turn != 0.0 or self._k_roll != 0.0
        icg = self._inv_cos_g0
        mc = inverse_mass_matrix(mg, k1, k2, pm) if const else None
        for j in range(n):
            if const:
                pa = pb = pc = pm
                ba = bb = bc = bm
                ma = mb = mc_ = mc
            else:
                fa, fb, fc = j / n, (j + 0.5) / n, (j + 1.0) / n
                pa = p0 * (2 * fa - 1) * (fa - 1) + pm * 4 * fa * (1 - fa) + p1 * fa * (2 * fa - 1)
                pb = p0 * (2 * fb - 1) * (fb - 1) + pm * 4 * fb * (1 - fb) + p1 * fb * (2 * fb - 1)
                pc = p0 * (2 * fc - 1) * (fc - 1) + pm * 4 * fc * (1 - fc) + p1 * fc * (2 * fc - 1)
                ba = b0 * (2 * fa - 1) * (fa - 1) + bm * 4 * fa * (1 - fa) + b1 * fa * (2 * fa - 1)
                bb = b0 * (2 * fb - 1) * (fb - 1) + bm * 4 * fb * (1 - fb) + b1 * fb * (2 * fb - 1)
                bc = b0 * (2 * fc - 1) * (fc - 1) + bm * 4 * fc * (1 - fc) + b1 * fc * (2 * fc - 1)
                ma = mb = mc_ = inverse_mass_matrix(mg, k1, k2, pb)
            du1, dw1 = dynamic_accel(u, w, pa, ba, rho, S, ma, a, cd0, cd1, al, cbs)
            u1, w1 = u + hh * du1, w + hh * dw1
            du2, dw2 = dynamic_accel(u1, w1, pb, bb, rho, S, mb, a, cd0, cd1, al, cbs)
            u2, w2 = u + hh * du2, w + hh * dw2
            du3, dw3 = dynamic_accel(u2, w2, pb, bb, rho, S, mb, a, cd0, cd1, al, cbs)
            u3, w3 = u + hi * du3, w + hi * dw3
            du4, dw4 = dynamic_accel(u3, w3, pc, bc, rho, S, mc_, a, cd0, cd1, al, cbs)
            sx += u + 2.0 * u1 + 2.0 * u2 + u3
            sz += w + 2.0 * w1 + 2.0 * w2 + w3
            w_start = w
            if turning:
                s_in = g_in = 0.0
                for uu, ww, pp, wt in ((u, w, pa, 1.0), (u1, w1, pb, 2.0), (u2, w2, pb, 2.0), (u3, w3, pc, 1.0)):
                    sp = math.sqrt(uu * uu + ww * ww)
                    if sp > 0.0:
                        g = math.atan2(ww, uu)
                        if abs(g - pp) > al:  # stalled: as _turn_rate
                            sh = uu * icg
                            if sh < sp:
                                sp = sh
                        s_in += wt * sp
                        g_in += wt * sp if g > 0.0 else -wt * sp
            u += hi * (du1 + 2.0 * du2 + 2.0 * du3 + du4) / 6.0
            w += hi * (dw1 + 2.0 * dw2 + 2.0 * dw3 + dw4) / 6.0
            if turning:
                ss_ += s_in
                if (w_start > 0.0) != (w > 0.0) and w_start != w:
                    # climb <-> dive within this inner step: the heel's turn reverses there (a jump
                    # that the stages would smear by where they fall); split at the linear crossing
                    f = w_start / (w_start - w)  # fraction of the inner step before the reversal
                    sg_ += s_in * (2.0 * f - 1.0) if w_start > 0.0 else s_in * (1.0 - 2.0 * f)
                else:
                    sg_ += g_in
        self.u_dyn, self.w_up = u, w
        self._dyn_fin_speed, self._dyn_fin_speed_signed = ss_ / (6.0 * n), sg_ / (6.0 * n)
        self._publish_dyn(p1)
        return sx / (6.0 * n), -sz / (6.0 * n)

    def _turn_rate(self, fin: float | None = None) -> float:
        """Heading rate (rad/s, + clockwise): U (K_fin fin + K_roll sin(roll) sign(gamma)); 0 when not gliding.

        ``fin`` (rad): the fin angle to use (None: the present one; the integrator passes the
        sub-step's midpoint). Stalled, the flow past the fin is taken as the horizontal speed
        over cos(gamma) of the flattest steady glide: that is U where the stall begins and 0
        when sinking broadside, so the heading rate fades out continuously (a jump to 0 at
        the stall would make the heading depend on where a sub-step happens to end).
        """
        if self.uh == 0.0:
            return 0.0
        speed = self.U
        if self.stalled:
            speed = self.uh * self._inv_cos_g0
            if speed > self.U:
                speed = self.U
        if fin is None:
            fin = self.fin.position
        r = self._k_turn * fin
        if self._k_roll != 0.0:
            roll = self._roll0 + self._roll_fin * fin
            r += self._k_roll * math.sin(roll) * (1.0 if self.gamma > 0 else -1.0)
        return speed * r

    def _plan_current(self) -> None:
        """Predict the track ``current_plan_s`` ahead and evaluate the field on it in one call.

        The call also takes every point ``_PLAN_DZ`` m deeper: the plan then
        knows the current's depth gradient along the track and corrects for
        the glider being off the predicted depth (first order; exact for the
        paper's linear wind layer).
        """
        n = self.current_plan_points
        dt = self._plan_dt
        t0 = self.t
        uh, w, psi = self.uh, self.w, self.psi
        r = self._turn_rate()
        uc, vc = self.uc, self.vc
        x, y, z = self.x, self.y, self.z
        wd = self.wd
        xs, ys, zs = [x], [y], [z]
        xa, ya, za = xs.append, ys.append, zs.append
        sin, cos = math.sin, math.cos
        rdt = r * dt
        wdt = w * dt
        for k in range(1, n):
            pm = psi + rdt * (k - 0.5)  # = psi + r * dt * (k - 0.5), left to right
            x += (uh * sin(pm) + uc) * dt
            y += (uh * cos(pm) + vc) * dt
            zk = z + wdt * k
            xa(x)
            ya(y)
            za(0.0 if zk < 0.0 else (wd if zk > wd else zk))
        ft = t0 + self._field_dt
        ts = [ft + dt * k for k in range(n)]
        dz = _PLAN_DZ
        X = np.array(xs + xs)
        Y = np.array(ys + ys)
        Z = np.array(zs + [zk + dz for zk in zs])
        T = np.array(ts + ts)
        u, v = self._field.velocity(X, Y, Z, T)
        self.current_calls += 1
        self.current_points += 2 * n
        u = u.tolist()
        v = v.tolist()
        self._plan_u = u[:n]
        self._plan_v = v[:n]
        self._plan_uz = [(a - b) / dz for a, b in zip(u[n:], u[:n])]
        self._plan_vz = [(a - b) / dz for a, b in zip(v[n:], v[:n])]
        self._plan_x, self._plan_y, self._plan_z = xs, ys, zs
        self._plan_t0 = t0
        self._plan_t1 = t0 + dt * (n - 1)

    def _current_at(self, t_mid: float, t_now: float, z_mid: float) -> None:
        """(uc, vc) at ``t_mid`` and true depth ``z_mid`` from the plan; re-plan if it ran out
        or the truth left it by more than the tolerances."""
        n2 = self.current_plan_points - 2
        if t_mid > self._plan_t1:
            self._plan_current()
        else:
            s = (t_now - self._plan_t0) * self._plan_inv_dt
            i = int(s)
            if i > n2:
                i = n2
            f = s - i
            pz = self._plan_z
            pzi = pz[i]
            if abs(self.z - (pzi + f * (pz[i + 1] - pzi))) > self.current_tol_z_m:
                self._plan_current()
            else:
                px, py = self._plan_x, self._plan_y
                pxi, pyi = px[i], py[i]
                if (abs(self.x - (pxi + f * (px[i + 1] - pxi)))
                        + abs(self.y - (pyi + f * (py[i + 1] - pyi))) > self.current_tol_xy_m):
                    self._plan_current()
        s = (t_mid - self._plan_t0) * self._plan_inv_dt
        i = int(s)
        if i > n2:
            i = n2
        f = s - i
        u, v, pz = self._plan_u, self._plan_v, self._plan_z
        pzi = pz[i]
        ez = z_mid - (pzi + f * (pz[i + 1] - pzi))  # true minus planned depth
        uz, vz = self._plan_uz, self._plan_vz
        ui, vi, uzi, vzi = u[i], v[i], uz[i], vz[i]
        self.uc = ui + f * (u[i + 1] - ui) + ez * (uzi + f * (uz[i + 1] - uzi))
        self.vc = vi + f * (v[i + 1] - vi) + ez * (vzi + f * (vz[i + 1] - vzi))

    def _integrate(self, h_total: float) -> None:
        """Sub-steps over ``h_total`` s (current from the plan at each sub-step's midpoint).

        Each sub-step: motors to the midpoint and the end, pitch there (exact
        oscillator), glide at the midpoint; in steady flight heading and
        position with the midpoint velocity (the chord of a steady turn exact),
        in the steady glide's transients Simpson's rule on the start, middle and
        end (:meth:`_steady_transient`). Sub-steps end at the surface or the
        seafloor, where a motor stops, where B crosses zero, where the pitch
        crosses a stall kink and where the pitch swing may be snapped.
        """
        pump, batt, fin = self.pump, self.batt, self.fin
        # constant over the call (hoisted out of the sub-step loop: attribute lookups are the cost here)
        wn_pos = self._wn > 0.0
        dynamic = self._dynamic
        wd = self.wd
        rho_g = self._rho_g
        max_sub, max_dyn, max_steady = self.max_substep_s, self.max_dynamic_step_s, self.max_steady_step_s
        rem = h_total
        while rem > 1e-9:
            moving = pump.moving or batt.moving or fin.moving
            busy = moving or self.pitch_settling
            # the glide itself changes only while the pump or battery move or the pitch swings (a
            # fin-only move turns the glider but leaves the glide constant: the cheap path is exact)
            transient = pump.moving or batt.moving or self.pitch_settling
            if busy and dynamic and not self.dyn_active:
                self.dyn_active = True  # from the steady glide: (u_dyn, w_up) hold it
            dyn = self.dyn_active
            if moving:
                hmax = max_sub
            elif self.pitch_settling:
                # only the pitch swings: exact oscillator, and Simpson's rule for the steady glide
                # (fourth order) affords the longer step; the dynamic glide follows the swing
                hmax = max_sub if dyn else max_dyn
            elif dyn:
                hmax = max_dyn  # only the glide's velocity still relaxes
            else:
                hmax = max_steady
            h = rem if rem < hmax else hmax
            # end the sub-step where the glider reaches the surface or the seafloor
            w0 = self.w
            if w0 < 0.0 and self.z > 0.0:
                th = self.z / -w0
                if 1e-3 < th < h:
                    h = th
            elif w0 > 0.0 and self.z < wd:
                th = (wd - self.z) / w0
                if 1e-3 < th < h:
                    h = th
            if moving:
                zp = self.z + self._pmid * 0.5 * h * self.w
                p_bar = rho_g * (zp if zp > 0.0 else 0.0) * 1e-5
                # end the sub-step where a motor stops: the buoyancy and pitch kink there
                for m in (pump, batt, fin):
                    if m.moving:
                        ts = m.time_to_target(p_bar)
                        if 1e-6 < ts < h:
                            h = ts
                if pump.moving and not dyn:
                    # ... and where the net buoyancy crosses zero: the glide goes as sqrt|B|
                    # (not smooth there) and turns round; split, each side is integrated exactly
                    b_now = self._buoyancy(self.z, pump.position)
                    err = pump.target - pump.position
                    bdot = (rho_g * 1e-6 * (pump.rate_at(err, p_bar) if err > 0 else -pump.rate_at(err, p_bar))
                            - self._db_dz * self.w)
                    if b_now * bdot < 0.0:
                        tb = -b_now / bdot
                        if 1e-6 < tb < h:
                            h = tb
            if self.pitch_settling and wn_pos and not (pump.moving or batt.moving):
                # end the sub-step where the pitch swing's envelope falls below the snap
                # tolerances: the snap then happens at the same instant whatever the sub-step
                ts = self._time_to_snap()
                if ts <= 1e-9:
                    # already within them when the motors stopped (an instant the stop events fix):
                    # snap now, not at the end of a sub-step whose length depends on the step size
                    self.pitch_end, self.pitch_rate = self.pitch_static, 0.0
                    self.pitch_settling = False
                elif ts < h:
                    h = ts
            if moving:
                # the pump's speed at the sub-step's middle depth (second order; the stop
                # events above used the first guess, a stop then falls into the next sub-step)
                zp = self.z + 0.5 * h * self.w
                p_bar = rho_g * (zp if zp > 0.0 else 0.0) * 1e-5
            pitch_nodes = None
            if transient and not dyn and wn_pos:
                # ... and where the pitch crosses a kink of the steady glide (the stall's blend
                # starts at |pitch| = min_pitch_rad and ends at 0): Simpson needs it smooth
                tk, pitch_nodes = self._time_to_stall_kink(h, p_bar if moving else 0.0)
                if 1e-6 < tk < h:
                    h = tk
                    pitch_nodes = None  # computed for the longer sub-step
                    if moving:
                        zp = self.z + 0.5 * h * self.w
                        p_bar = rho_g * (zp if zp > 0.0 else 0.0) * 1e-5
            hh = 0.5 * h
            pump0 = pump.position
            fin0 = fin.position
            t_start = self.pitch_static
            tr = None
            if moving:
                pump.step(hh, p_bar)
                batt.step(hh, p_bar)
                fin.step(hh, p_bar)
                pump_mid = pump.position
                fin_mid = fin.position
                t_mid = self._static_pitch()
                pump.step(hh, p_bar)
                batt.step(hh, p_bar)
                fin.step(hh, p_bar)
                t_end = self.pitch_static = self._static_pitch()
            else:
                pump_mid = pump0
                fin_mid = fin.position
                t_mid = t_end = t_start
            z_mid = self.z + hh * self.w
            if z_mid < 0.0:
                z_mid = 0.0
            elif z_mid > wd:
                z_mid = wd
            if pitch_nodes is not None:
                # the kink search's pitch at the middle and end of this very sub-step
                p_start = self.pitch_end
                p_mid, q_mid, p_end, q_end = pitch_nodes
            elif wn_pos and (self.pitch_settling or moving):
                p_start = self.pitch_end
                if moving:
                    p_mid, q_mid = self._pitch_quadratic(p_start, self.pitch_rate, t_start, t_mid, t_end, h, hh)
                    p_end, q_end = self._pitch_quadratic(p_start, self.pitch_rate, t_start, t_mid, t_end, h, h)
                else:
                    p_mid, q_mid = self._pitch_after(p_start, self.pitch_rate, t_start, t_mid, hh)
                    p_end, q_end = self._pitch_after(p_mid, q_mid, t_mid, t_end, hh)
            else:
                p_start = p_mid = p_end = t_end
                q_end = 0.0
            self._flight(p_mid, z_mid, pump_mid)
            if dyn:
                bm = self.net_buoyancy_n
                # buoyancy at the step's start and end: pumped volume and hull compression
                dbz = rho_g * self._vg_eff * self._eps * rho_g * hh * self.w
                if moving:
                    b0 = bm + rho_g * (pump0 - pump_mid) * 1e-6 + dbz
                    b1 = bm + rho_g * (pump.position - pump_mid) * 1e-6 - dbz
                else:
                    b0, b1 = bm + dbz, bm - dbz
                uh_step, w_step = self._dyn_step(h, p_start, p_mid, p_end, b0, bm, b1)
            else:
                uh_step, w_step = self.uh, self.w
                if (transient and not (self.at_surface or self.on_bottom) and self.net_buoyancy_n != 0.0
                        and self._lag_u == 0.0 and self._lag_w == 0.0):
                    tr = self._steady_transient(h, z_mid, pump0, pump_mid, p_start, p_mid, p_end,
                                                fin0, fin_mid)
                    uh_step, w_step = tr[0], tr[1]
            if wn_pos:
                # settled below a Slocum pitch sensor's resolution (comet logs 0.1 deg): snap to static
                # (at rest on the static pitch the envelope is 0: the usual steady sub-step skips it)
                ps_ = self.pitch_static
                settling = (pump.moving or batt.moving
                            or (not (p_end == ps_ and q_end == 0.0)
                                and self._snap_envelope(p_end - ps_, q_end) > 1.0 + 1e-9))
                if not settling:
                    p_end, q_end = self.pitch_static, 0.0
                self.pitch_settling = settling
            else:
                p_end, q_end = self.pitch_static, 0.0
            zm = self.z + hh * w_step
            self._current_at(self.t + hh, self.t, 0.0 if zm < 0.0 else (wd if zm > wd else zm))
            if tr is None:
                if dyn:
                    r = self._k_turn * fin_mid * self._dyn_fin_speed
                    if self._k_roll != 0.0:
                        r += self._k_roll * math.sin(self._roll0 + self._roll_fin * fin_mid) * self._dyn_fin_speed_signed
                else:
                    r = self._turn_rate(fin_mid)
                psi_mid = self.psi + r * hh
                self.psi = (self.psi + r * h) % TWO_PI
                # a constant turn rate over the sub-step: the chord of the arc is the midpoint
                # heading times sinc(r h / 2) (exact; without it second order on long steady turns)
                a2 = (r * hh) ** 2
                uc_ = uh_step * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0)) if a2 < 1e-2 else \
                    uh_step * math.sin(r * hh) / (r * hh)
                sx, cy = uc_ * math.sin(psi_mid), uc_ * math.cos(psi_mid)
            else:
                sx, cy = tr[2], tr[3]
                self.psi = tr[4] % TWO_PI
            z, w = self.z, w_step
            z_new = z + w * h
            frac = 1.0
            drift = 0.0 if self.on_bottom else 1.0
            if z_new < 0.0:
                frac = z / (-w * h) if w < 0 else 0.0
                z_new = 0.0
            elif z_new > wd:
                frac = (wd - z) / (w * h) if w > 0 else 0.0
                drift = frac
                z_new = wd
            self.z = z_new
            self.x += (sx * frac + self.uc * drift) * h
            self.y += (cy * frac + self.vc * drift) * h
            self.t += h
            self.pitch_end, self.pitch_rate = p_end, q_end
            if dyn and not (pump.moving or batt.moving or fin.moving or self.pitch_settling):
                # the transient has died out when the gap to the steady glide no longer changes:
                # then carry on with the steady glide plus that (lag) gap, in long steps again
                ss = self._ss
                gu = self.u_dyn - ss[4]
                gw = -self.w_up - ss[3]
                if (abs(gu) + abs(gw) < self._snap_gap and self._snap_tol > 0.0
                        and abs(gu - self._gap_u) + abs(gw - self._gap_w) < self._snap_tol * h):
                    # calm for _SNAP_CALM_STEPS sub-steps in a row: one calm sub-step may be the turning
                    # point of a swing of the glide (rate 0, gap not settled), whose instant depends
                    # on where the sub-steps fall
                    self._snap_calm += 1
                    if self._snap_calm >= _SNAP_CALM_STEPS:
                        self.dyn_active = False
                        self._lag_u, self._lag_w = gu, gw
                        self._snap_calm = 0
                else:
                    self._snap_calm = 0
                self._gap_u, self._gap_w = gu, gw
            elif dyn:
                self._gap_u = self._gap_w = math.inf
                self._snap_calm = 0
            rem -= h
        self.pitch = self.pitch_end

    #: :meth:`advance` takes a ``schedule`` of commands to act on the way (the runner's command latency)
    schedules_commands = True

    def advance(self, dt_s: float, schedule: Sequence[tuple[float, Mapping[str, float]]] = ()) -> None:
        """Advance the truth by ``dt_s`` seconds (0 < dt <= 3600).

        ``schedule``: (offset s, commands) pairs, offsets ascending within [0, dt_s]: each is
        :meth:`actuate`-d that far into the step, where a sub-step ends -- the same flight as
        advancing to each offset and actuating there, without the end-of-step bookkeeping between.
        """
        dt = float(dt_s)
        if not (dt > 0.0 and dt <= MAX_ADVANCE_S):
            raise ValueError(f"advance(dt_s): dt must be in (0, {MAX_ADVANCE_S:.0f}] s, got {dt_s!r}")
        t_end = self.t + dt
        if schedule:
            prev = 0.0
            for off, _ in schedule:  # checked whole first: a bad schedule moves nothing
                if not (prev <= off <= dt):
                    raise ValueError(f"advance: schedule offsets must ascend within [0, {dt:g}] s, got {off!r}")
                prev = off
            done = 0.0
            for off, cmds in schedule:
                if off > done:
                    self._integrate(off - done)
                    done = off
                self.actuate(cmds)
            if dt > done:
                self._integrate(dt - done)
        else:
            self._integrate(dt)
        if callable(self.env.water_depth_m):
            self.wd = self.env.water_depth_at(self.x, self.y)
            if self.z > self.wd:  # moved over shoaling ground: pushed up the slope
                self.z = self.wd
        self.t = t_end
        self._flight(self.pitch)
        if self.gps_on and self.z < self.vehicle.gps_max_depth_m:
            self._gps_timer += dt
        else:
            self._gps_timer = 0.0

    # ------------------------------------------------------------ interface
    def actuate(self, commands: Mapping[str, float]) -> None:
        """Set motor targets and switches: c_fin (rad), c_battpos (in), c_de_oil_vol or
        c_ballast_pumped (cc, the same pump), c_gps_on (0/1), c_air_pump (0/1)."""
        for k, val in commands.items():
            if k not in ACTUATORS:
                raise ValueError(f"actuate: unknown actuator command {k!r}; known: {', '.join(ACTUATORS)}")
            v = float(val)
            if not math.isfinite(v):
                raise ValueError(f"actuate: {k} must be finite, got {val!r}")
            if k == "c_fin":
                self.fin.command(v)
            elif k == "c_battpos":
                self.batt.command(v)
            elif k == "c_de_oil_vol" or k == "c_ballast_pumped":
                self.pump.command(v)
            elif k == "c_gps_on":
                on = v != 0.0
                if not on:
                    self._gps_timer = 0.0
                self.gps_on = on
            else:
                self.air_pump = v != 0.0

    def _latlon_deg(self, x: float, y: float) -> tuple[float, float]:
        return self._lat0 + y / self._m_lat, self._lon0 + x / self._m_lon

    def altitude(self) -> float:
        """The altimeter: height above the seafloor (m), -1 when out of range or too shallow."""
        v = self.vehicle
        alt = self.wd - self.z
        if self.z < v.altimeter_min_depth_m or alt > v.altimeter_range_m:
            return -1.0
        return alt

    def gps_valid(self) -> bool:
        """A fix this cycle: GPS on, antenna above water for gps_acquire_s."""
        return (self.gps_on and self.z < self.vehicle.gps_max_depth_m
                and self._gps_timer >= self.env.gps_acquire_s)

    def sense(self) -> dict[str, float]:
        """What the sensors read now (glider names and units; never the true position)."""
        depth, pitch, heading = self.z, self.pitch, self.psi
        fin_pos = self.fin.position
        roll = self._roll0 + self._roll_fin * fin_pos
        # altitude() and gps_valid() inlined (one call per cycle each)
        v = self.vehicle
        alt = self.wd - depth
        if depth < v.altimeter_min_depth_m or alt > v.altimeter_range_m:
            alt = -1.0
        if self._noisy:
            n, g = self.noise, self._rng.gauss
            if n.depth_m:
                depth = max(depth + g(0.0, n.depth_m), 0.0) if depth > 0 else depth
            if n.pitch_rad:
                pitch += g(0.0, n.pitch_rad)
            if n.roll_rad:
                roll += g(0.0, n.roll_rad)
            if n.heading_rad:
                heading = (heading + g(0.0, n.heading_rad)) % TWO_PI
            if n.altitude_m and alt >= 0:
                alt = max(alt + g(0.0, n.altitude_m), 0.0)
        if self.gps_on and self.z < v.gps_max_depth_m and self._gps_timer >= self.env.gps_acquire_s:
            gx, gy = self.x, self.y
            if self._noisy and self.noise.gps_m:
                gx += self._rng.gauss(0.0, self.noise.gps_m)
                gy += self._rng.gauss(0.0, self.noise.gps_m)
            lat, lon = self._latlon_deg(gx, gy)
            self._gps_lat, self._gps_lon = _ddmm(lat), _ddmm(lon)
            status = GPS_STATUS_VALID
        else:
            status = GPS_STATUS_NO_FIX
        pumped = self.pump.position
        return {
            "m_present_time": self.t,
            "m_depth": depth,
            "m_pressure": self._rho_g * depth * 1e-5,
            "m_pitch": pitch,
            "m_roll": roll,
            "m_heading": heading,
            "m_fin": fin_pos,
            "m_battpos": self.batt.position,
            "m_de_oil_vol": pumped,
            "m_ballast_pumped": pumped,
            "m_altitude": alt,
            "m_water_depth": depth + alt if alt >= 0 else -1.0,
            "m_gps_lat": self._gps_lat,
            "m_gps_lon": self._gps_lon,
            "m_gps_status": status,
            "m_gps_on": 1.0 if self.gps_on else 0.0,
            "m_air_pump": 1.0 if self.air_pump else 0.0,
            "m_vacuum": v.vacuum_inhg,
            "m_battery": v.battery_v,
        }

    #: The order of :meth:`truth_row` (the runner's record/observer columns).
    TRUTH_ROW_FIELDS: tuple[str, ...] = (
        "xs_lat", "xs_lon", "xs_x_lmc", "xs_y_lmc", "xs_depth", "xs_water_vx", "xs_water_vy",
        "xs_speed", "xs_w", "xs_heading", "xs_glide_angle", "xs_aoa")

    def truth_row(self) -> tuple[float, ...]:
        """The truth the runner records each cycle, as a tuple in :data:`TRUTH_ROW_FIELDS` order.

        Why: the runner reads these every cycle when something records or
        watches; building the 18-key :meth:`truth` dict and looking the values
        up again cost more than the rest of the observer path. Same values as
        :meth:`truth` (lat/lon in DDMM.mmm, x/y in m, speeds in m/s, angles in rad).
        """
        lat, lon = self._latlon_deg(self.x, self.y)
        return (_ddmm(lat), _ddmm(lon), self.x, self.y, self.z, self.uc, self.vc, self.U, self.w,
                self.psi, self.gamma, self.alpha)

    def truth(self) -> dict[str, float]:
        """Simulation-only truth (``xs_`` names)."""
        lat, lon = self._latlon_deg(self.x, self.y)
        return {
            "xs_present_time": self.t,
            "xs_lat": _ddmm(lat),
            "xs_lon": _ddmm(lon),
            "xs_x_lmc": self.x,
            "xs_y_lmc": self.y,
            "xs_depth": self.z,
            "xs_water_vx": self.uc,
            "xs_water_vy": self.vc,
            "xs_speed": self.U,
            "xs_u_horizontal": self.uh,
            "xs_w": self.w,
            "xs_pitch": self.pitch,
            "xs_heading": self.psi,
            "xs_glide_angle": self.gamma,
            "xs_aoa": self.alpha,
            "xs_net_buoyancy": self.net_buoyancy_n,
            "xs_water_depth": self.wd,
            "xs_altitude": self.wd - self.z,
        }
