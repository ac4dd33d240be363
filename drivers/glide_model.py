"""The flight model's view for the driver: net buoyancy, trim pitch, the steady glide, turn rate.

:class:`GlideModel` is a mixin of :class:`drivers.simdrvr.SimDriver`: each method is one call of
the function that defines it (:mod:`drivers.kernel.glide_k`: the steady glide of Merckelbach et al.
2019 from a pitch-indexed table, the turn rate; :mod:`drivers.kernel.dynamic_k`: the dynamic glide)
over the driver's state arrays. It sets the glide flown now: ``U`` (m/s through the water),
``gamma`` (glide angle, rad, + climbing), ``alpha`` (angle of attack, rad), ``w`` (m/s, + down),
``uh`` (horizontal speed through the water, m/s), ``stalled``, ``net_buoyancy_n`` (N, + up), and
with the dynamic model ``u_dyn`` / ``w_up`` (its velocity state, m/s).
"""

from __future__ import annotations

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
        sub-step's midpoint values) (:func:`drivers.kernel.glide_k.flight`)."""
        D = self.D
        glide_k.flight(D, self.P, self.TA, self.TF, pitch, D[L.Z] if z_buoyancy is None else z_buoyancy,
                       D[L.PUMP_POS] if pumped_cc is None else pumped_cc)
