"""The sub-step integrator: one ``advance`` of the truth as sub-steps that end at every kink.

Each sub-step: motors to the midpoint and the end, pitch there (the exact
oscillator, :mod:`drivers.pitch`), glide at the midpoint
(:mod:`drivers.glide_model`); in steady flight heading and position with the
midpoint velocity (the chord of a steady turn exact), in the steady glide's
transients Simpson's rule on the start, middle and end
(:meth:`drivers.glide_model.GlideModel._steady_transient`). Sub-steps end at
the surface or the seafloor, where a motor stops, where B crosses zero, where
the pitch crosses a stall kink and where the pitch swing may be snapped: so
the truth converges with the sub-step (``tests/test_drivers_convergence.py``).

Sub-step lengths: while a motor moves at most ``max_substep_s`` (the buoyancy
and pitch change); while the pitch swings out and the dynamic glide relaxes,
at most ``max_dynamic_step_s`` (the pitch is exact, the dynamic model takes
RK4 inner steps as its fast mode needs); in steady flight at most
``max_steady_step_s`` (the glide is constant, the midpoint heading makes turns
second order).

:class:`SubStepIntegrator` is a mixin of :class:`drivers.simdrvr.SimDriver`.
"""

from __future__ import annotations

import math

from drivers.current_sampling import answer_plan
from drivers.kernel import layout as L
from drivers.kernel import substeps_k

TWO_PI = 2.0 * math.pi
#: sub-steps in a row with a settled gap before the dynamic glide snaps to the steady one
SNAP_CALM_STEPS = 3


class SubStepIntegrator:
    """``_integrate(h)``: the sub-step loop over the driver's true state."""

    def _integrate(self, h_total: float) -> None:
        """Sub-steps over ``h_total`` s (current from the plan at each sub-step's midpoint): those of
        :func:`drivers.kernel.substeps_k.substep`; a re-plan that needs the field's call is answered
        and its sub-step flown again."""
        if self._dynamic:
            self._integrate_dynamic(h_total)
            return
        D, P, TA, TF, PLAN = self.D, self.P, self.TA, self.TF, self.PLAN
        replan = P[L.FIELD_KIND] != 0.0
        points0 = self.current_points
        rem = h_total
        d0 = p0 = D
        while rem > 1e-9:
            if replan:
                d0, p0 = D.copy(), PLAN[:L.PLAN_ROWS].copy()
            h = substeps_k.substep(D, P, TA, TF, PLAN, rem)
            if h < 0.0:  # the field's own call, then the sub-step again from its start
                answer_plan(self._field, PLAN)
                D[:] = d0
                PLAN[:L.PLAN_ROWS] = p0
                continue
            rem -= h
        D[L.PITCH] = D[L.PITCH_END]
        self._count_uniform(points0)

    def _integrate_dynamic(self, h_total: float) -> None:
        """The sub-step loop of the dynamic flight model."""
        pump, batt, fin = self.pump, self.batt, self.fin
        max_steady = self.max_steady_step_s
        rem = h_total
        while rem > 1e-9:
            moving = pump.moving or batt.moving or fin.moving
            if not (moving or self.pitch_settling or self.dyn_active):
                # steady flight, the usual sub-step: no motor, pitch swing or dynamic glide to end at
                rem -= self._steady_substep(rem if rem < max_steady else max_steady)
                continue
            # the glide itself changes only while the pump or battery move or the pitch swings (a
            # fin-only move turns the glider but leaves the glide constant: the cheap path is exact)
            transient = pump.moving or batt.moving or self.pitch_settling
            if (moving or self.pitch_settling) and self._dynamic and not self.dyn_active:
                self.dyn_active = True  # from the steady glide: (u_dyn, w_up) hold it
            dyn = self.dyn_active
            if moving:
                hmax = self.max_substep_s
            elif self.pitch_settling:
                # only the pitch swings: exact oscillator, and Simpson's rule for the steady glide
                # (fourth order) affords the longer step; the dynamic glide follows the swing
                hmax = self.max_substep_s if dyn else self.max_dynamic_step_s
            elif dyn:
                hmax = self.max_dynamic_step_s  # only the glide's velocity still relaxes
            else:
                hmax = self.max_steady_step_s
            h, p_bar, pitch_nodes = self._substep_length(rem if rem < hmax else hmax, moving, transient, dyn)
            self._substep(h, p_bar, pitch_nodes, moving, transient, dyn)
            if dyn:
                self._settle_dynamic_glide(h)
            rem -= h
        self.pitch = self.pitch_end

    def _substep_length(self, h: float, moving: bool, transient: bool,
                        dyn: bool) -> tuple[float, float, tuple[float, float, float, float] | None]:
        """The sub-step (s, <= ``h``) ending at the next event; the pump's pressure (bar) at its middle;
        the pitch nodes at its middle and end if the stall-kink search computed them."""
        pump, batt = self.pump, self.batt
        rho_g = self._rho_g
        h = self._until_surface_or_floor(h)
        p_bar = 0.0
        if moving:
            h = self._motor_event(h, dyn)
        if self.pitch_settling and self._wn_pos and not (pump.moving or batt.moving):
            # end the sub-step where the pitch swing's envelope falls below the snap
            # tolerances: the snap then happens at the same instant whatever the sub-step
            pe, qe, ps = self.pitch_end, self.pitch_rate, self.pitch_static
            ts = self.osc.time_to_snap(pe - ps, qe)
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
        if transient and not dyn and self._wn_pos:
            # ... and where the pitch crosses a kink of the steady glide (the stall's blend
            # starts at |pitch| = min_pitch_rad and ends at 0): Simpson needs it smooth
            tk, pitch_nodes = self._time_to_stall_kink(h, p_bar if moving else 0.0)
            if 1e-6 < tk < h:
                h = tk
                pitch_nodes = None  # computed for the longer sub-step
                if moving:
                    zp = self.z + 0.5 * h * self.w
                    p_bar = rho_g * (zp if zp > 0.0 else 0.0) * 1e-5
        return h, p_bar, pitch_nodes

    def _until_surface_or_floor(self, h: float) -> float:
        """``h`` (s) shortened to where the glider reaches the surface or the seafloor at its present
        vertical speed (not below 1 ms: a glider already there is not stopped by it)."""
        w0, z = self.w, self.z
        if w0 < 0.0 and z > 0.0:
            th = z / -w0
            if 1e-3 < th < h:
                h = th
        elif w0 > 0.0 and z < self.water_depth_m:
            th = (self.water_depth_m - z) / w0
            if 1e-3 < th < h:
                h = th
        return h

    def _steady_substep(self, h: float) -> float:
        """One sub-step of steady flight, at most ``h`` s; returns its length (s).

        Steady: no motor moves, the pitch rests on the static pitch, the steady glide (no
        dynamic one). :meth:`_substep_length` and :meth:`_substep` then only end the sub-step at
        the surface or seafloor and fly the glide at the midpoint depth; this is that, without
        their branches for events that cannot happen (the same arithmetic: the records are
        bit for bit those of the general path)."""
        h = self._until_surface_or_floor(h)
        hh = 0.5 * h
        floor_m = self.water_depth_m
        z_mid = self.z + hh * self.w
        if z_mid < 0.0:
            z_mid = 0.0
        elif z_mid > floor_m:
            z_mid = floor_m
        ps = self.pitch_static
        self._flight(ps, z_mid, self.pump.position)
        self._move(h, self.fin.position, None, self.uh, self.w, False)
        self.pitch_end, self.pitch_rate = ps, 0.0
        return h

    def _motor_event(self, h: float, dyn: bool) -> float:
        """``h`` (s) shortened to where a moving motor stops or the net buoyancy crosses zero."""
        pump = self.pump
        rho_g = self._rho_g
        zp = self.z + 0.5 * h * self.w  # first guess: the depth now
        p_bar = rho_g * (zp if zp > 0.0 else 0.0) * 1e-5
        # end the sub-step where a motor stops: the buoyancy and pitch kink there
        for m in (pump, self.batt, self.fin):
            if m.moving:
                ts = m.time_to_target(p_bar)
                if 1e-6 < ts < h:
                    h = ts
        if pump.moving and not dyn:
            # ... and where the net buoyancy crosses zero: the glide goes as sqrt|B|
            # (not smooth there) and turns round; split, each side is integrated exactly
            b_now = self._buoyancy(self.z, pump.position)
            err = pump.target - pump.position
            bdot = (rho_g * 1e-6 * (pump.rate_at(err, p_bar) if err > 0.0 else -pump.rate_at(err, p_bar))
                    - self._db_dz * self.w)
            if b_now * bdot < 0.0:
                tb = -b_now / bdot
                if 1e-6 < tb < h:
                    h = tb
        return h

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
            nodes = self.osc.parabola_nodes(p0, q0, T0, Tm, T1, h)
        else:
            nodes = self.osc.free_swing(p0, q0, T0, hh)
        pm, qm, p1, q1 = nodes
        lo_p = p0 if p0 < pm else pm
        lo_p = lo_p if lo_p < p1 else p1
        hi_p = p0 if p0 > pm else pm
        hi_p = hi_p if hi_p > p1 else p1
        reach = self._kinks[-1]
        if not (lo_p < reach and hi_p > -reach):
            return h, nodes  # no kink in reach (the usual case: a swing at +-26 deg)
        return self._first_kink_crossing(h, p0, q0, T0, (Tm, T1) if ramp else None, nodes, lo_p, hi_p), nodes

    def _first_kink_crossing(self, h: float, p0: float, q0: float, T0: float, ramp_to: tuple[float, float] | None,
                             nodes: tuple[float, float, float, float], lo_p: float, hi_p: float) -> float:
        """Seconds (<= h) until the pitch (from ``p0``, ``q0``; static pitch ``T0`` constant, or the
        parabola through T0 and ``ramp_to``'s two at h/2 and h) first crosses a stall kink within
        [lo_p, hi_p]: regula falsi (Illinois) in the half sub-step that brackets it. (Apart from
        :meth:`_time_to_stall_kink` so that its closure does not make that hot function's locals
        cells.)"""
        osc = self.osc
        hh = 0.5 * h
        pm, p1 = nodes[0], nodes[2]

        def pitch(tau: float) -> float:
            if ramp_to is not None:
                return osc.after_parabola(p0, q0, T0, ramp_to[0], ramp_to[1], h, tau)[0]
            return osc.after_ramp(p0, q0, T0, T0, tau)[0]
        best = h
        for k in self._kinks:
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
        return best


    def _substep(self, h: float, p_bar: float, pitch_nodes: tuple[float, float, float, float] | None,
                 moving: bool, transient: bool, dyn: bool) -> None:
        """One sub-step of ``h`` s: motors, pitch, glide at the midpoint, then heading and position."""
        pump, batt, fin = self.pump, self.batt, self.fin
        hh = 0.5 * h
        pump0 = pump.position
        fin0 = fin.position
        t_start = self.pitch_static
        tr = None
        # the static pitch moves with the pump and battery only (a fin-only move leaves it, and
        # the positions it is the atan of, exactly as they were: no need to take it again)
        ramp = pump.moving or batt.moving
        settle = moving or self.pitch_settling or pitch_nodes is not None
        if moving:
            # (Motor.step does nothing for a motor at rest: the calls are skipped for those)
            pump_on, batt_on, fin_on = pump.moving, batt.moving, fin.moving
            if pump_on:
                pump.step(hh, p_bar)
            if batt_on:
                batt.step(hh, p_bar)
            if fin_on:
                fin.step(hh, p_bar)
            pump_mid = pump.position
            fin_mid = fin.position
            t_mid = self._static_pitch() if ramp else t_start
            if pump_on:
                pump.step(hh, p_bar)
            if batt_on:
                batt.step(hh, p_bar)
            if fin_on:
                fin.step(hh, p_bar)
            t_end = self.pitch_static = self._static_pitch() if ramp else t_start
        else:
            pump_mid = pump0
            fin_mid = fin.position
            t_mid = t_end = t_start
        floor_m = self.water_depth_m
        z_mid = self.z + hh * self.w
        if z_mid < 0.0:
            z_mid = 0.0
        elif z_mid > floor_m:
            z_mid = floor_m
        if pitch_nodes is not None:
            # the kink search's pitch at the middle and end of this very sub-step
            p_start = self.pitch_end
            p_mid, q_mid, p_end, q_end = pitch_nodes
        elif self._wn_pos and (self.pitch_settling or moving):
            p_start = self.pitch_end
            if not (ramp or self.pitch_settling) and p_start == t_end and self.pitch_rate == 0.0:
                # only the fin moves and the pitch rests on its constant static pitch: it stays there
                # (after_parabola's arithmetic gives exactly t_end + 0.0 and a zero rate; settled)
                p_mid = p_end = t_end + 0.0
                q_end = 0.0
                settle = False
            elif moving:
                p_mid, q_mid, p_end, q_end = self.osc.parabola_nodes(p_start, self.pitch_rate, t_start, t_mid,
                                                                     t_end, h)
            else:
                p_mid, q_mid, p_end, q_end = self.osc.free_swing(p_start, self.pitch_rate, t_start, hh)
        else:
            p_start = p_mid = p_end = t_end
            q_end = 0.0
        self._flight(p_mid, z_mid, pump_mid)
        if dyn:
            uh_step, w_step = self._dyn_substep(h, moving, pump0, pump_mid, p_start, p_mid, p_end)
        else:
            uh_step, w_step = self.uh, self.w
            if (transient and not (self.at_surface or self.on_bottom) and self.net_buoyancy_n != 0.0
                    and self._lag_u == 0.0 and self._lag_w == 0.0):
                tr = self._steady_transient(h, pump0, p_start, p_end, fin0, fin_mid)
                uh_step, w_step = tr[0], tr[1]
        if settle:
            p_end, q_end = self._settle_pitch(p_end, q_end)
        else:  # steady: the pitch sits on the static pitch (what _settle_pitch finds, without the call)
            p_end, q_end = self.pitch_static, 0.0
        self._move(h, fin_mid, tr, uh_step, w_step, dyn)
        self.pitch_end, self.pitch_rate = p_end, q_end

    def _settle_pitch(self, p_end: float, q_end: float) -> tuple[float, float]:
        """(pitch, rate) at the sub-step's end, snapped to the static pitch once the swing has settled
        below a Slocum pitch sensor's resolution (comet logs 0.1 deg); sets ``pitch_settling``."""
        if self._wn_pos:
            # (at rest on the static pitch the envelope is 0: the usual steady sub-step skips it)
            ps_ = self.pitch_static
            if self.pump.moving or self.batt.moving:
                settling = True
            elif p_end == ps_ and q_end == 0.0:
                settling = False
            else:
                settling = self.osc.snap_envelope(p_end - ps_, q_end) > 1.0 + 1e-9
            if not settling:
                p_end, q_end = self.pitch_static, 0.0
            self.pitch_settling = settling
        else:
            p_end, q_end = self.pitch_static, 0.0
        return p_end, q_end

    def _move(self, h: float, fin_mid: float, tr: tuple[float, float, float, float, float] | None,
              uh_step: float, w_step: float, dyn: bool) -> None:
        """Heading, position and time over the sub-step: the glide's mean velocity (``uh_step`` m/s
        horizontal, ``w_step`` m/s + down; ``tr``: the transient's Simpson sums) plus the current at
        the midpoint; stopped at the surface, resting (no drift) on the seafloor."""
        hh = 0.5 * h
        floor_m = self.water_depth_m
        z, t = self.z, self.t
        zm = z + hh * w_step
        self._current_at(t + hh, t, 0.0 if zm < 0.0 else (floor_m if zm > floor_m else zm))
        if tr is None:
            if dyn:
                r = self._k_turn * fin_mid * self._dyn_fin_speed
                if self._k_roll != 0.0:
                    r += self._k_roll * math.sin(self._roll0 + self._roll_fin * fin_mid) * self._dyn_fin_speed_signed
            else:
                r = self._node_turn_rate(self.U, self.uh, self.gamma, self.stalled, fin_mid)  # _turn_rate(fin_mid)
            psi = self.psi
            rh = r * hh
            psi_mid = psi + rh
            self.psi = (psi + r * h) % TWO_PI
            # a constant turn rate over the sub-step: the chord of the arc is the midpoint
            # heading times sinc(r h / 2) (exact; without it second order on long steady turns)
            a2 = rh ** 2
            uc_ = uh_step * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0)) if a2 < 1e-2 else uh_step * math.sin(rh) / rh
            sx, cy = uc_ * math.sin(psi_mid), uc_ * math.cos(psi_mid)
        else:
            sx, cy = tr[2], tr[3]
            self.psi = tr[4] % TWO_PI
        w = w_step
        z_new = z + w * h
        if 0.0 <= z_new <= floor_m and not self.on_bottom:
            # in mid-water (the usual case): the whole sub-step flown and drifted (frac = drift = 1,
            # by which the general case below multiplies exactly)
            self.z = z_new
            self.x += (sx + self.uc) * h
            self.y += (cy + self.vc) * h
            self.t = t + h
            return
        frac = 1.0
        drift = 0.0 if self.on_bottom else 1.0
        if z_new < 0.0:
            frac = z / (-w * h) if w < 0.0 else 0.0
            z_new = 0.0
        elif z_new > floor_m:
            frac = (floor_m - z) / (w * h) if w > 0.0 else 0.0
            drift = frac
            z_new = floor_m
        self.z = z_new
        self.x += (sx * frac + self.uc * drift) * h
        self.y += (cy * frac + self.vc * drift) * h
        self.t = t + h

    def _settle_dynamic_glide(self, h: float) -> None:
        """After a dynamic sub-step: once the transient has died out (the gap to the steady glide no
        longer changes) carry on with the steady glide plus that (lag) gap, in long steps again."""
        if not (self.pump.moving or self.batt.moving or self.fin.moving or self.pitch_settling):
            ss = self._ss
            gu = self.u_dyn - ss[4]
            gw = -self.w_up - ss[3]
            if (abs(gu) + abs(gw) < self._snap_gap and self._snap_tol > 0.0
                    and abs(gu - self._gap_u) + abs(gw - self._gap_w) < self._snap_tol * h):
                # calm for SNAP_CALM_STEPS sub-steps in a row: one calm sub-step may be the turning
                # point of a swing of the glide (rate 0, gap not settled), whose instant depends
                # on where the sub-steps fall
                self._snap_calm += 1
                if self._snap_calm >= SNAP_CALM_STEPS:
                    self.dyn_active = False
                    self._lag_u, self._lag_w = gu, gw
                    self._snap_calm = 0
            else:
                self._snap_calm = 0
            self._gap_u, self._gap_w = gu, gw
        else:
            self._gap_u = self._gap_w = math.inf
            self._snap_calm = 0
