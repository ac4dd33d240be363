"""yo, dive_to, climb_to: the saw-tooth, and its single legs.

A dive leg pumps to ``d_bpump_value`` (cc, clipped: -1000 means "full
down") and sets the pitch (``d_use_pitch`` 1: battery position in inches,
3: servo on ``d_pitch_value`` rad); it ends at ``d_target_depth`` or, if
``d_target_altitude`` > 0 and the altimeter is valid, at that height above
the seafloor; or when the depth has not progressed by 0.5 m for
``d_stop_when_hover_for`` or ``d_stop_when_stalled_for`` s, whichever is
shorter and enabled (a glider on the seafloor, hovering or stalled). The climb
leg mirrors it with the ``c_`` arguments. The depth overshoot beyond the
targets is not added anywhere: it is the pump's travel time in the driver.

``num_half_cycles_to_do``: dives + climbs, < 0 never done; ``end_action``
0 done (pitch/pump go idle), 2 start over.
"""

from __future__ import annotations

from simstack.control.behaviors.base import Behavior
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel.state_table import bind

__all__ = ["Yo", "DiveTo", "ClimbTo"]

DIVING = 1
CLIMBING = -1
_PROGRESS_M = 0.5  # depth progress that counts as "not hovering"


class _Legs(Behavior):
    """Shared leg logic: arguments of a dive leg (prefix ``d_``) and a climb leg (``c_``)."""

    def _leg_args(self, p: str) -> tuple[float, float, int, float, int, float, float]:
        a = self.args
        # hovering and stalling both show as no depth progress (the glider has no speed sensor): the leg
        # ends after the shorter of the two enabled times
        limits = [v for v in (float(a[f"{p}stop_when_hover_for"]), float(a[f"{p}stop_when_stalled_for"])) if v > 0]
        return (float(a[f"{p}target_depth"]), float(a[f"{p}target_altitude"]), int(a[f"{p}use_bpump"]),
                float(a[f"{p}bpump_value"]), int(a[f"{p}use_pitch"]), float(a[f"{p}pitch_value"]),
                min(limits) if limits else -1.0)

    def _check_thruster(self, p: str) -> None:
        """A thruster setting is accepted (hybrid gliders use it); simstack's gliders fly on the pump alone."""

    def _leg_cols(self, base: int) -> tuple[float, float, int, float, int, float, float]:
        t, ta, ub, bp, up, p, h = self.F[base:base + B.LEG_N].tolist()
        return t, ta, int(ub), bp, int(up), p, h

    @property
    def dive(self) -> tuple[float, float, int, float, int, float, float]:
        """The dive leg's arguments (:meth:`_leg_args`' tuple), held in its row."""
        return self._leg_cols(B.LG_DIVE)

    @dive.setter
    def dive(self, leg: tuple[float, ...]) -> None:
        self.F[B.LG_DIVE:B.LG_DIVE + B.LEG_N] = leg

    @property
    def climb(self) -> tuple[float, float, int, float, int, float, float]:
        """The climb leg's arguments."""
        return self._leg_cols(B.LG_CLIMB)

    @climb.setter
    def climb(self, leg: tuple[float, ...]) -> None:
        self.F[B.LG_CLIMB:B.LG_CLIMB + B.LEG_N] = leg

    def _start_leg(self, fs, direction: int) -> None:
        self.dir = direction
        self.t_leg = fs.t
        self.z_ref = fs.m_depth
        self.t_ref = fs.t
        self.F[B.LG_HAS_LEG] = 1.0
        leg = self.dive if direction == DIVING else self.climb
        self.target, self.target_alt, self.use_bpump, self.bpump, self.use_pitch, self.pitch, self.hover = leg

    def _leg_step(self, fs) -> bool:
        """Requests for the leg; True when the leg's end is reached this cycle."""
        if self.use_bpump != 0:  # 1 and 3 are flown as 2 (absolute cc)
            fs.want_bpump(self, self.bpump)
        fs.want_pitch(self, self.use_pitch, self.pitch)
        z = fs.m_depth
        if self.dir == DIVING:
            if z >= self.target:
                return True
            alt = fs.m_altitude
            if self.target_alt > 0.0 and 0.0 <= alt <= self.target_alt:
                return True
            if z - self.z_ref >= _PROGRESS_M:
                self.z_ref, self.t_ref = z, fs.t
        else:
            if z <= self.target:
                return True
            if self.z_ref - z >= _PROGRESS_M:
                self.z_ref, self.t_ref = z, fs.t
        if self.hover > 0.0 and fs.t - self.t_ref >= self.hover:
            return True
        return False


class Yo(_Legs):
    name = "yo"

    def __init__(self, *a, **kw) -> None:
        super().__init__(*a, **kw)
        self.dive = self._leg_args("d_")
        self.climb = self._leg_args("c_")
        for p in ("d_", "c_"):
            self._check_thruster(p)
        if self.dive[0] < self.climb[0] and self.dive[0] < 1e5:  # >= 1e5: set by a backseat driver
            self.config_error("d_target_depth", f"d_target_depth {self.dive[0]:g} m must not be shallower than "
                                                f"c_target_depth {self.climb[0]:g} m")
        self.n_half = int(self.args.get("num_half_cycles_to_do", -1))
        self.end_action = int(self.args.get("end_action", 0))
        self.start_diving = int(self.args.get("start_diving", 1)) == 1
        self.half_done = 0
        self.dir = DIVING

    def on_activate(self, fs) -> None:
        self.half_done = 0
        self._start_leg(fs, DIVING if self.start_diving else CLIMBING)

    def step(self, fs) -> None:
        owned = fs.prev_bpump_owner is self or fs.cycle_index == 0
        if not owned:  # overridden (e.g. by a surfacing): no hover timing, no counting
            self.z_ref, self.t_ref = fs.m_depth, fs.t
        if self._leg_step(fs):
            new = CLIMBING if self.dir == DIVING else DIVING
            if owned:
                self.half_done += 1
                fs.inflection(self, fs.m_depth, "climb" if new == CLIMBING else "dive")
            if 0 < self.n_half <= self.half_done:
                if self.end_action == 2:
                    self.half_done = 0
                else:
                    self.complete(fs)
                    return
            self._start_leg(fs, new)
            self._leg_step(fs)


class DiveTo(_Legs):
    """A single dive leg (arguments without prefix); done at the target."""

    name = "dive_to"
    direction = DIVING

    def __init__(self, *a, **kw) -> None:
        super().__init__(*a, **kw)
        self._check_thruster("")
        leg = self._leg_args("")
        self.dive = self.climb = leg

    def on_activate(self, fs) -> None:
        self._start_leg(fs, self.direction)

    def step(self, fs) -> None:
        if self._leg_step(fs):
            fs.inflection(self, fs.m_depth, "end")
            self.complete(fs)


class ClimbTo(DiveTo):
    name = "climb_to"
    direction = CLIMBING


bind(_Legs, B.LG_T, "legs")
bind(Yo, B.LG_T, "yo")
