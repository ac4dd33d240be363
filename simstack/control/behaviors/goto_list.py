"""goto_list: fly a list of waypoints, one leg at a time.

The heading is the bearing from the glider's *believed* position (dead
reckoning) to the active waypoint: the flight software never knows the true
position, which is why a DR waypoint list (paper, Table I) works at all.
With ``u_use_current_correction`` 1 the heading is turned into the estimated
current so that the track over ground points at the waypoint (the
line-circle intersection of the paper's CALC method with the glider's own
current estimate and mean speed).

Arguments: ``initial_wpt`` (0..N-1; -1 the one after the last achieved,
which is the first at mission start; -2 the closest), ``list_stop_when`` 7
(a waypoint is reached within ``list_when_wpt_dist`` m; the only rule
simstack flies), ``num_legs_to_run`` (-1 loop forever, -2 traverse the list
once, N > 0 that many legs), ``end_action`` (0 done: heading goes idle,
2 start over). Waypoints: the ``waypoints`` block, lon/lat DDMM.mmm.
"""

from __future__ import annotations


from simstack.control.behaviors.base import Behavior
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel.state_table import bind
from simstack.control.kernel.behavior_api_k import heading_to
from simstack.control.kernel.behavior_kinds_k import END, goto_list_step

__all__ = ["GotoList", "heading_to"]  # heading_to: behavior_api_k's, re-exported


class GotoList(Behavior):
    name = "goto_list"

    def __init__(self, *a, **kw) -> None:
        super().__init__(*a, **kw)
        rows = self.blocks.get("waypoints") or []
        # MIT-LL's inline form: wpt_units_N (0 LMC m, 2 DDMM.mmm), wpt_x_N, wpt_y_N b_args instead of a block
        self.inline: list[tuple[int, float, float]] = []
        k = 0
        while not rows and f"wpt_x_{k}" in self.args:
            self.inline.append((int(self.args.get(f"wpt_units_{k}", 0)), float(self.args[f"wpt_x_{k}"]),
                                float(self.args.get(f"wpt_y_{k}", 0.0))))
            k += 1
        n_given = int(self.args.get("num_waypoints", 0))
        if self.inline and 0 < n_given < len(self.inline):
            del self.inline[n_given:]
        rows = rows or [(x, y) for _, x, y in self.inline]
        if not rows:
            self.config_error("num_waypoints", "needs a <start:waypoints> block with at least one waypoint")
        self.wpt_ddmm = [(float(r[0]), float(r[1])) for r in rows]  # (lon, lat) DDMM.mmm
        self.xy: list[tuple[float, float]] = []
        # 7: within list_when_wpt_dist; 8, 12, 15: within it or past the waypoint along the leg
        self.passing = int(self.args.get("list_stop_when", 7)) in (8, 12, 15)
        self.leg_from: tuple[float, float] = (0.0, 0.0)
        self.radius = float(self.args.get("list_when_wpt_dist", 10.0))
        self.num_legs = int(self.args.get("num_legs_to_run", -1))
        self.initial = int(self.args.get("initial_wpt", -2))
        if self.initial >= len(rows):
            self.config_error("initial_wpt", f"initial_wpt {self.initial} but the list has {len(rows)} waypoints")
        self.end_action = int(self.args.get("end_action", 0))
        self.i = -1
        self.last_achieved = -1
        self.legs = 0
        self.F[B.N_ROWS] = float(len(self.wpt_ddmm))
        self.own_row(self._BS, 0)  # its waypoints into a BD of its own

    def data_rows(self) -> list[tuple[float, ...]]:
        """The waypoints (x, y m LMC: 0 until the first activation; lon, lat DDMM.mmm)."""
        wpt = self.__dict__.get("wpt_ddmm", [])  # (none while Behavior.__init__ runs)
        xy = self.__dict__.get("xy") or [(0.0, 0.0)] * len(wpt)
        return [(x, y, lon, lat) for (x, y), (lon, lat) in zip(xy, wpt)]

    @property
    def leg_from(self) -> tuple[float, float]:
        """(x, y) m LMC where the leg to the active waypoint started."""
        return self._Fitem(B.GL_LEG_FROM_X), self._Fitem(B.GL_LEG_FROM_Y)

    @leg_from.setter
    def leg_from(self, xy: tuple[float, float]) -> None:
        self.F[B.GL_LEG_FROM_X], self.F[B.GL_LEG_FROM_Y] = xy

    def on_activate(self, fs) -> None:
        if not self.xy and self.inline:
            from simstack.geo import deg_to_ddmm_scalar
            self.xy = [fs.ddmm_to_lmc(y, x) if u == 2 else (x, y) for u, x, y in self.inline]
            self.wpt_ddmm = [(deg_to_ddmm_scalar(lo), deg_to_ddmm_scalar(la))
                             for la, lo in (fs.lmc_to_deg(x, y) for x, y in self.xy)]
        if not self.xy:
            self.xy = [fs.ddmm_to_lmc(lat, lon) for lon, lat in self.wpt_ddmm]
        n = len(self.xy)
        self.F[B.GL_N_XY] = float(n)
        self._BD[self._j, :n] = self.data_rows()
        if self.initial >= 0:
            self.i = self.initial
        elif self.initial == -1:
            self.i = (self.last_achieved + 1) % n
        else:
            x, y = fs.dr.x, fs.dr.y
            self.i = min(range(n), key=lambda k: (self.xy[k][0] - x) ** 2 + (self.xy[k][1] - y) ** 2)
        self.legs = 0
        self._announce(fs)

    def _announce(self, fs) -> None:
        self.leg_from = (fs.dr.x, fs.dr.y)
        wx, wy = self.xy[self.i]
        lon, lat = self.wpt_ddmm[self.i]
        fs.set_waypoint(self.i, wx, wy, lat, lon)

    def step(self, fs) -> None:
        """Steer to the active waypoint (:func:`~simstack.control.kernel.behavior_kinds_k.goto_list_step`,
        which also announces the next one); a waypoint reached reported, the list's end done."""
        r = goto_list_step(fs.F, self._BS, self._BD, self._j)
        if not r:
            return
        k = self.last_achieved
        wx, wy = self.xy[k]
        fs.event("waypoint", {"index": k, "x_lmc": wx, "y_lmc": wy, "dist_m": self.dist_hit,
                              "lat": self.wpt_ddmm[k][1], "lon": self.wpt_ddmm[k][0]})
        if r & END:
            fs.clear_waypoint()
            if self.end_action == 2:
                self.complete(fs, cycle=True)
                self.start_when = 0
            else:
                self.complete(fs)


bind(GotoList, B.GL_T, "goto_list")
