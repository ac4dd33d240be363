"""nop_cmds: hold controls so that the behaviours below cannot use them.

A pilot puts ``nop_cmds`` above a behaviour to stop it steering (``nop_heading``),
pitching (``nop_pitch``) or pumping (``nop_bpump``): the held control keeps its
last command (the fin centred). It runs ``secs_to_run`` s (< 0: for ever) and
is then done. ``nop_threng`` / ``nop_air_pump`` are accepted (no thruster or
air-pump model to hold).
"""

from __future__ import annotations

from simstack.control.behaviors.base import Behavior
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel.state_table import bind

__all__ = ["NopCmds"]


class NopCmds(Behavior):
    name = "nop_cmds"

    def __init__(self, *a, **kw) -> None:
        super().__init__(*a, **kw)
        g = self.args.get
        self.heading, self.pitch, self.bpump = (int(g(k, 1)) != 0 for k in ("nop_heading", "nop_pitch", "nop_bpump"))
        self.secs = float(g("secs_to_run", -1.0))

    def step(self, fs) -> None:
        if 0.0 <= self.secs <= fs.t - self.t_started:
            self.complete(fs)
            return
        if self.heading:
            fs.want_fin(self, 0.0)
        if self.pitch:
            fs.want_pitch(self, 1, fs.c_battpos)
        if self.bpump:
            fs.want_bpump(self, fs.c_de_oil_vol)


bind(NopCmds, B.NC_T, "nop_cmds")
