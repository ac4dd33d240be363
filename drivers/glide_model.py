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

from drivers.flight import dynamic_accel, glide_tuple, inverse_mass_matrix


class GlideModel:
    """Buoyancy, trim pitch, steady and dynamic glide, heading rate over the driver's true state."""

    def _static_pitch(self) -> float:
        """Trim pitch (rad) at the present motor positions: atan(T1 V_bp + T2 battpos + T3)."""
        return math.atan(self._t1 * self.pump.position + self._t2 * self.batt.position + self._t3)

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
                pos = pos + r if err > 0.0 else pos - r
            if j == 0:
                v0 = pos
            else:
                v1 = pos
        return math.atan(self._t1 * v0 + self._t2 * v1 + self._t3)

    def _node_turn_rate(self, U: float, uh: float, gamma: float, stalled: bool, fin: float) -> float:
        """:meth:`_turn_rate` for a glide (U, uh, gamma, stalled) and fin angle (rad) given."""
        if uh == 0.0:
            return 0.0
        if stalled:
            sp = uh * self._inv_cos_g0
            U = sp if sp < U else U
        r = self._k_turn * fin
        if self._k_roll != 0.0:
            # the heel's gain K_roll sin(roll) of this fin angle: the fin holds still for most sub-steps,
            # so it is kept for the last angle (a nonzero float equal to the key is the key, bit for bit;
            # a zero fin, whose sign could differ, is taken afresh)
            c = self._roll_turn
            if fin != c[0] or fin == 0.0:
                c = self._roll_turn = (fin, self._k_roll * math.sin(self._roll0 + self._roll_fin * fin))
            r += c[1] if gamma > 0.0 else -c[1]  # K_roll sin(roll) sign(gamma): x * -1.0 is -x exactly
        return U * r

    def _turn_rate(self, fin: float | None = None) -> float:
        """Heading rate (rad/s, + clockwise): U (K_fin fin + K_roll sin(roll) sign(gamma)); 0 when not gliding.

        ``fin`` (rad): the fin angle to use (None: the present one; the integrator passes the
        sub-step's midpoint). Stalled, the flow past the fin is taken as the horizontal speed
        over cos(gamma) of the flattest steady glide: that is U where the stall begins and 0
        when sinking broadside, so the heading rate fades out continuously (a jump to 0 at
        the stall would make the heading depend on where a sub-step happens to end).
        """
        return self._node_turn_rate(self.U, self.uh, self.gamma, self.stalled,
                                    self.fin.position if fin is None else fin)

    def _steady_transient(self, h: float, pump0: float, p0: float, p1: float, fin0: float,
                          fin_mid: float) -> tuple[float, float, float, float, float]:
        """Mean (uh, w, uh sin(psi), uh cos(psi)) over a sub-step of the steady glide in a transient, and
        the heading at its end: Simpson's rule on the glide at the sub-step's start (pitch ``p0``, pump
        ``pump0``, fin ``fin0``), middle (:meth:`_flight`'s glide, fin ``fin_mid``) and end (``p1``, now).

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
        z0, floor_m = self.z, self.water_depth_m
        z1 = z0 + h * self.w
        z1 = 0.0 if z1 < 0.0 else (floor_m if z1 > floor_m else z1)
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
        g1 = glide_tuple(tab, sg, p1, rho, S, Sv)
        self._node_cache = (self.t + h, p1, sg, g1)
        # a node just across a zero of B (the crossing's rounding) counts as 0
        a0 = b0 * sg if b0 * sg > 0.0 else 0.0
        a1 = b1 * sg if b1 * sg > 0.0 else 0.0
        am = bm * sg
        q0, qm, q1 = math.sqrt(a0), math.sqrt(am), math.sqrt(a1)  # sqrt|B| at the nodes, each taken once
        # the middle node: the glide _flight just computed at (pm, bm), per sqrt(N)
        ss = self._ss
        qi = 1.0 / qm
        U_m, w_m, uh_m = ss[0] * qi, ss[3] * qi, ss[4] * qi
        d = a1 - a0
        big = a1 if a1 > a0 else a0
        if d * d > 0.0025 * big * big:
            # moments m_j = int_0^1 sqrt(a0 + d tau) tau^j dtau (exact), then the weights of
            # the parabola through the nodes (Lagrange basis at 0, 1/2, 1)
            r0, r1 = q0, q1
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
            w0 = q0 / 6.0
            wm = 4.0 * qm / 6.0
            w1 = q1 / 6.0
        r0 = self._node_turn_rate(q0 * g0[0], q0 * g0[4], g0[1], g0[5], fin0)
        rm = self._node_turn_rate(qm * U_m, qm * uh_m, ss[1], ss[5], fin_mid)
        r1 = self._node_turn_rate(q1 * g1[0], q1 * g1[4], g1[1], g1[5], self.fin.position)
        psi0 = self.psi
        psim = psi0 + h * (5.0 * r0 + 8.0 * rm - r1) / 24.0
        psi1 = psi0 + h * (r0 + 4.0 * rm + r1) / 6.0
        u0, um, u1 = w0 * g0[4], wm * uh_m, w1 * g1[4]
        # sin / cos of the start heading: those of the previous transient's end heading when the
        # heading has not moved since (the same nonzero float: the same values)
        c = self._psi_trig
        if psi0 == c[0] and psi0 != 0.0:
            s0, c0 = c[1], c[2]
        else:
            s0, c0 = math.sin(psi0), math.cos(psi0)
        s1, c1 = math.sin(psi1), math.cos(psi1)
        self._psi_trig = (psi1, s1, c1)
        return (u0 + um + u1, w0 * g0[3] + wm * w_m + w1 * g1[3],
                u0 * s0 + um * math.sin(psim) + u1 * s1, u0 * c0 + um * math.cos(psim) + u1 * c1, psi1)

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
        on_bottom = self.on_bottom = w > 0.0 and z >= self.water_depth_m  # heavy on the seafloor: rests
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
                w_down = ss[3] + lag_w
                self.uh, self.w = uh, w_down
                self.U = math.sqrt(uh * uh + w_down * w_down)
                self.gamma = math.atan2(-w_down, uh)
                self.alpha = self.gamma - pitch
                self.stalled = ss[5]
                self.u_dyn, self.w_up = uh, -w_down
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

