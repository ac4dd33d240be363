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
from simstack.control.kernel.behavior_kinds_k import nop_step

__all__ = ["NopCmds"]


class NopCmds(Behavior):
    name = "nop_cmds"

    def __init__(self, *a, **kw) -> None:
        super().__init__(*a, **kw)
        g = self.args.get
        self.heading, self.pitch, self.bpump = (int(g(k, 1)) != 0 for k in ("nop_heading", "nop_pitch", "nop_bpump"))
        self.secs = float(g("secs_to_run", -1.0))

    def step(self, fs) -> None:
        """The holds (:func:`~simstack.control.kernel.behavior_kinds_k.nop_step`); its time up: done."""
        if nop_step(fs.F, self._BS, self._j):
            self.complete(fs)


bind(NopCmds, B.NC_T, "nop_cmds")
