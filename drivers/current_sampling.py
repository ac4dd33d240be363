"""Environment sampling: the true current along the glider's track, from a plan of one field call.

Why: a scalar ``CurrentField.velocity`` call costs tens of µs (the paper's jet
is ~30 numpy operations), as much as a vectorised call on 16 points. So the
driver plans: it predicts its own track ``current_plan_s`` ahead (present
glide, heading and turn rate, depth clamped to the surface and seafloor) at
``current_plan_points`` times, evaluates the field there in ONE vectorised
call, and takes the current at each sub-step's midpoint time by linear
interpolation along that plan; the same call evaluates every point
``PLAN_DZ_M`` deeper too, so the plan carries the current's depth gradient and
corrects for the glider being off the planned depth (first order: exact for
the paper's wind layer, which varies 0.5 m/s over 15 m). The plan is redone
when it runs out or when the true state leaves it by more than
``current_tol_z_m`` in depth or ``current_tol_xy_m`` horizontally: in steady
flight one field call per minute, around inflections a few. A uniform current
is exact whatever the plan.

:class:`CurrentSampling` is a mixin of :class:`drivers.simdrvr.SimDriver`
(it reads the true state and sets ``uc`` / ``vc``, the true current, m/s east /
north). The seafloor (``water_depth_m``) and the GPS are sampled in
:mod:`drivers.simdrvr` and :mod:`drivers.sensing`.
"""

from __future__ import annotations

import math

import numpy as np

PLAN_DZ_M = 0.25  #: m: the current plan's depth offset for the gradient


class CurrentSampling:
    """The current plan (``_plan_*``) and the current at a sub-step's midpoint from it."""

    def _plan_current(self) -> None:
        """Predict the track ``current_plan_s`` ahead and evaluate the field on it in one call.

        The call also takes every point ``PLAN_DZ_M`` m deeper: the plan then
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
        floor_m = self.water_depth_m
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
            za(0.0 if zk < 0.0 else (floor_m if zk > floor_m else zk))
        ft = t0 + self._field_dt
        ts = [ft + dt * k for k in range(n)]
        dz = PLAN_DZ_M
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
            # |e| > tol as e > tol or e < -tol, |e| as e or -e: the same decisions without abs() calls
            ez, tol = self.z - (pzi + f * (pz[i + 1] - pzi)), self.current_tol_z_m
            if ez > tol or ez < -tol:
                self._plan_current()
            else:
                px, py = self._plan_x, self._plan_y
                pxi, pyi = px[i], py[i]
                ex = self.x - (pxi + f * (px[i + 1] - pxi))
                ey = self.y - (pyi + f * (py[i + 1] - pyi))
                if (ex if ex >= 0.0 else -ex) + (ey if ey >= 0.0 else -ey) > self.current_tol_xy_m:
                    self._plan_current()
        s = (t_mid - self._plan_t0) * self._plan_inv_dt
        i = int(s)
        if i > n2:
            i = n2
        f = s - i
        pz = self._plan_z
        pzi = pz[i]
        ez = z_mid - (pzi + f * (pz[i + 1] - pzi))  # true minus planned depth
        u, v, uz, vz = self._plan_u, self._plan_v, self._plan_uz, self._plan_vz
        ui, vi, uzi, vzi = u[i], v[i], uz[i], vz[i]
        self.uc = ui + f * (u[i + 1] - ui) + ez * (uzi + f * (uz[i + 1] - uzi))
        self.vc = vi + f * (v[i + 1] - vi) + ez * (vzi + f * (vz[i + 1] - vzi))
