"""prepare_to_dive: stay at the surface until a GPS fix (or ``wait_time``), then let the dive begin.

On a real glider this is the first thing a mission does: the mission starts
at the surface and must not leave it without knowing where it is. It holds
the glider buoyant with the battery forward, the fin centred and the GPS on;
after the first valid fix since it became active (or ``wait_time`` s) it is
done, dead reckoning goes awaiting_dive and the behaviours below (the yo)
take over.
"""

from __future__ import annotations

from simstack.control.behaviors.base import Behavior
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel.state_table import bind
from simstack.control.kernel.behavior_kinds_k import prepare_step

__all__ = ["PrepareToDive"]


class PrepareToDive(Behavior):
    name = "prepare_to_dive"

    def __init__(self, *a, **kw) -> None:
        super().__init__(*a, **kw)
        self.wait_time = float(self.args.get("wait_time", 720.0))

    def step(self, fs) -> None:
        """The hold (:func:`~simstack.control.kernel.behavior_kinds_k.prepare_step`); its end reported."""
        if prepare_step(fs.F, self._BS, self._j):
            if not fs.gps_fix:
                fs.event("gps_fix", {"valid": False, "waited_s": self.wait_time})
            fs.surface_done(self)
            self.complete(fs)


bind(PrepareToDive, B.PD_T, "prepare_to_dive")
