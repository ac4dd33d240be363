"""The flight model: net buoyancy, trim pitch, the steady glide and the dynamic glide, turn rate.

Why a module of its own: this is the vehicle's hydrodynamics over the driver's
true state, apart from how the state is stepped in time
(:mod:`drivers.integrator`) and where the current comes from
(:mod:`drivers.current_sampling`). The glide itself is solved in
:mod:`drivers.flight` (Merckelbach et al. 2019: the steady glide from a
pitch-indexed table; the dynamic model's accelerations).

:class:`GlideModel` is a mixin of :class:`drivers.simdrvr.SimDriver`: its
methods read the true state the driver holds (``z``, ``water_depth_m``,
``pump`` ...) and set the glide it flies now: ``U`` (m/s through the water),
``gamma`` (glide angle, rad, + climbing), ``alpha`` (angle of attack, rad),
``w`` (m/s, + down), ``uh`` (horizontal speed through the water, m/s),
``stalled``, ``net_buoyancy_n`` (N, + up), and with the dynamic model
``u_dyn`` / ``w_up`` (its velocity state, m/s).

The dynamic glide (:meth:`GlideModel._dyn_step`): RK4 over a sub-step whose
inputs vary (motors move, the pitch swings): the stages take pitch and net
buoyancy interpolated (quadratically) through their start (p0, b0), midpoint
(pm, bm) and end (p1, b1) values, as gliderflight's integrator takes them at
the step's ends and middle. The inner step keeps lambda h <= 1.5 for the fast
(angle of attack) mode, lambda = rho S U (a_w + a_h) / (2 m (1 + k2)) (RK4 is
stable to 2.8; the step study shows no gain below 1.5). The mass matrix is
taken at each inner step's middle pitch. The same RK4 weights give the step's
mean flow speed past the fin (``_dyn_fin_speed``, the stall rule of
:meth:`GlideModel._turn_rate` at every stage) and that speed signed by climb /
dive (``_dyn_fin_speed_signed``, for the heel's turn): the heading then
integrates the turn rate of the changing speed, not of the step's end speed
(which put ~1 m of track error into every inflection of a heeled glider at the
default sub-step).
"""

from __future__ import annotations

import math

from drivers.flight import dynamic_accel, inverse_mass_matrix
from drivers.kernel import glide_k, motors_k
from drivers.kernel import layout as L


class GlideModel:
    """Buoyancy, trim pitch, steady and dynamic glide, heading rate over the driver's true state."""

    def _static_pitch(self) -> float:
        """Trim pitch (rad) at the present motor positions: atan(T1 V_bp + T2 battpos + T3)."""
        return glide_k.static_pitch(self.D, self.P)

    def _buoyancy(self, z: float, pumped_cc: float) -> float:
        """Net buoyancy F_B - F_g (N, + up) at depth ``z`` (m) with ``pumped_cc`` (cc) pumped."""
        return glide_k.buoyancy(self.P, z, pumped_cc)

    def _static_pitch_in(self, tau: float, p_bar: float) -> float:
        """Trim pitch (rad) ``tau`` s ahead with the pump and battery moving on at their speeds
        (``tau`` within the present sub-step, which ends before a motor stops)."""
        return motors_k.static_pitch_in(self.D, self.P, tau, p_bar)

    def _node_turn_rate(self, U: float, uh: float, gamma: float, stalled: bool, fin: float) -> float:
        """:meth:`_turn_rate` for a glide (U, uh, gamma, stalled) and fin angle (rad) given."""
        return glide_k.node_turn_rate(self.P, U, uh, gamma, 1.0 if stalled else 0.0, fin)

    def _turn_rate(self, fin: float | None = None) -> float:
        """Heading rate (rad/s, + clockwise): U (K_fin fin + K_roll sin(roll) sign(gamma)); 0 when not
        gliding (:func:`drivers.kernel.glide_k.node_turn_rate`). ``fin`` (rad): the fin angle to use
        (None: the present one)."""
        D = self.D
        return glide_k.node_turn_rate(self.P, D[L.U], D[L.UH], D[L.GAMMA], D[L.STALLED],
                                      D[L.FIN_POS] if fin is None else fin)

    def _steady_transient(self, h: float, pump0: float, p0: float, p1: float, fin0: float,
                          fin_mid: float) -> tuple[float, float, float, float, float]:
        """Mean (uh, w, uh sin(psi), uh cos(psi)) over a sub-step of the steady glide in a transient, and
        the heading at its end (:func:`drivers.kernel.glide_k.steady_transient`)."""
        return glide_k.steady_transient(self.D, self.P, self.TA, self.TF, h, pump0, p0, p1, fin0, fin_mid)

    def _flight(self, pitch: float, z_buoyancy: float | None = None, pumped_cc: float | None = None) -> None:
        """Steady glide at ``pitch`` (rad), pump volume ``pumped_cc`` (None: the present one), hull
        compressed at ``z_buoyancy`` (m; None: the present depth; the integrator passes the
        sub-step's midpoint values) (:func:`drivers.kernel.glide_k.flight`); the dynamic glide at
        rest on the surface or seafloor."""
        D = self.D
        glide_k.flight(D, self.P, self.TA, self.TF, pitch, D[L.Z] if z_buoyancy is None else z_buoyancy,
                       D[L.PUMP_POS] if pumped_cc is None else pumped_cc)
        self._dynamic_at_rest(pitch)

    def _dynamic_at_rest(self, pitch: float) -> None:
        """The dynamic glide stops where the glider floats or rests on the seafloor."""
        if self.dyn_active and (self.at_surface or self.on_bottom):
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

    def _dyn_substep(self, h: float, moving: bool, pump0: float, pump_mid: float, p0: float, pm: float,
                     p1: float) -> tuple[float, float]:
        """:meth:`_dyn_step` over a sub-step of ``h`` s whose glide :meth:`_flight` just took at its
        middle (pitch ``pm``, pump ``pump_mid`` cc), the buoyancy at its start and end from the pumped
        volume (``pump0`` cc at the start, the pump's position at the end) and hull compression."""
        rho_g = self._rho_g
        bm = self.net_buoyancy_n
        dbz = rho_g * self._vg_eff * self._eps * rho_g * (0.5 * h) * self.w
        if moving:
            b0 = bm + rho_g * (pump0 - pump_mid) * 1e-6 + dbz
            b1 = bm + rho_g * (self.pump.position - pump_mid) * 1e-6 - dbz
        else:
            b0, b1 = bm + dbz, bm - dbz
        return self._dyn_step(h, p0, pm, p1, b0, bm, b1)

    def _dyn_step(self, h: float, p0: float, pm: float, p1: float, b0: float, bm: float,
                  b1: float) -> tuple[float, float]:
        """Integrate the dynamic model over ``h`` s with RK4; returns the step's mean (horizontal,
        vertical + down) velocity (RK4 weights). See the module docstring ("The dynamic glide")."""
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

