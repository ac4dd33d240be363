"""goto_wpt: steer to one waypoint, from the believed (dead-reckoned) position.

``wpt_units`` 0: ``wpt_x`` / ``wpt_y`` are metres east / north of the LMC
origin (the mission start; 1, UTM, is flown the same way), 2: longitude /
latitude DDMM.mmm. ``stop_when`` 7 (default): reached within ``when_wpt_dist``
m; 8, 12 and 15 count passing the waypoint too. ``end_action`` 0: done
(heading idle), 2: wait for the start condition again. With
``u_use_current_correction`` 1 the heading is turned into the estimated
current as in goto_list.
"""

from __future__ import annotations

from simstack.control.behaviors.base import Behavior
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel.state_table import bind
from simstack.control.kernel.behavior_kinds_k import goto_wpt_step

__all__ = ["GotoWpt"]


class GotoWpt(Behavior):
    name = "goto_wpt"

    def __init__(self, *a, **kw) -> None:
        super().__init__(*a, **kw)
        g = self.args.get
        self.units = int(g("wpt_units", 0))
        self.wx_arg, self.wy_arg = float(g("wpt_x", 0.0)), float(g("wpt_y", 0.0))
        self.stop_when = int(g("stop_when", 7))
        self.radius = float(g("when_wpt_dist", 10.0))
        self.end_action = int(g("end_action", 2))
        self.d0 = 0.0

    @property
    def xy(self) -> tuple[float, float] | None:
        """The waypoint (x, y) m LMC; None until the first activation."""
        return (self._Fitem(B.GW_WX), self._Fitem(B.GW_WY)) if self._Fitem(B.GW_HAS_XY) else None

    @xy.setter
    def xy(self, xy: tuple[float, float] | None) -> None:
        self.F[B.GW_HAS_XY] = 0.0 if xy is None else 1.0
        self.F[B.GW_WX], self.F[B.GW_WY] = (0.0, 0.0) if xy is None else xy

    @property
    def start_xy(self) -> tuple[float, float]:
        """(x, y) m LMC where the leg started (at the activation)."""
        if not self._Fitem(B.GW_HAS_START):
            raise AttributeError("start_xy: goto_wpt was not activated yet")
        return self._Fitem(B.GW_START_X), self._Fitem(B.GW_START_Y)

    @start_xy.setter
    def start_xy(self, xy: tuple[float, float]) -> None:
        self.F[B.GW_HAS_START] = 1.0
        self.F[B.GW_START_X], self.F[B.GW_START_Y] = xy

    def on_activate(self, fs) -> None:
        if self.xy is None:
            self.xy = (fs.ddmm_to_lmc(self.wy_arg, self.wx_arg) if self.units == 2
                       else (self.wx_arg, self.wy_arg))
        wx, wy = self.xy
        lat, lon = fs.lmc_to_deg(wx, wy)
        from simstack.geo import deg_to_ddmm_scalar
        fs.set_waypoint(0, wx, wy, deg_to_ddmm_scalar(lat), deg_to_ddmm_scalar(lon))
        self.start_xy = (fs.dr.x, fs.dr.y)

    def step(self, fs) -> None:
        """Steer to it (:func:`~simstack.control.kernel.behavior_kinds_k.goto_wpt_step`); reaching it reported."""
        if goto_wpt_step(fs.F, self._BS, self._j):
            wx, wy = self.xy
            fs.event("waypoint", {"index": 0, "x_lmc": wx, "y_lmc": wy, "dist_m": fs.m_dist_to_wpt})
            fs.clear_waypoint()
            self.complete(fs, cycle=self.end_action == 2)


bind(GotoWpt, B.GW_T, "goto_wpt")
