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

import numpy as np

from simstack.control.behaviors.base import Behavior
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel.state_table import bind
from simstack.control.kernel import fs_layout as FL
from simstack.control.kernel.behavior_kinds_k import leg_once_step, start_leg, yo_step
from simstack.control.kernel.events_k import kernel_events

__all__ = ["Yo", "DiveTo", "ClimbTo"]

DIVING = 1
CLIMBING = -1
_EV = np.zeros((FL.EV_CAP, FL.EV_COLS))  #: the yo's inflections, as the kernel writes them (drained at once)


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
        """The leg's arguments become the current ones (:func:`~simstack.control.kernel.behavior_kinds_k.start_leg`)."""
        start_leg(fs.F, self._BS, self._j, float(direction))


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
        """The legs (:func:`~simstack.control.kernel.behavior_kinds_k.yo_step`): its inflections are the
        kernel's events, reported; the end reported."""
        done = yo_step(fs.F, self._BS, _EV, self._j)
        for _, kind, detail in kernel_events(_EV, fs.F, fs):  # (at fs.t: the kernel's t is F[T])
            fs.event(kind, detail)
        if done:
            self.complete(fs)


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
        """The leg (:func:`~simstack.control.kernel.behavior_kinds_k.leg_once_step`); its end reported."""
        if leg_once_step(fs.F, self._BS, self._j):
            fs.inflection(self, fs.m_depth, "end")
            self.complete(fs)


class ClimbTo(DiveTo):
    name = "climb_to"
    direction = CLIMBING


bind(_Legs, B.LG_T, "legs")
bind(Yo, B.LG_T, "yo")
