"""abend: the mission's safety net; any check that fails aborts the mission.

Checked (each only when its argument is > 0):

* ``overtime`` (s): the mission lasts longer -> MS_ABORT_OVERTIME,
* ``overdepth`` (m, clipped to ``f_max_working_depth`` when that is set), every
  ``overdepth_sample_time``: deeper -> MS_ABORT_OVERDEPTH,
* ``samedepth_for`` (s), sampled every ``samedepth_for_sample_time``: under
  water and the depth has not changed by more than 0.5 m for that long (stuck
  on the seafloor, hovering by accident) -> MS_ABORT_SAMEDEPTH,
* ``max_wpt_distance`` (m): the active waypoint is farther -> MS_ABORT_WPT_TOOFAR,
* ``stalled_for`` (s), sampled every ``stalled_for_sample_time``: under water
  with the depth-rate speed below 0.05 m/s that long -> MS_ABORT_STALLED,
* ``undervolts`` (V), every ``undervolts_sample_time``: ``m_battery`` below it
  -> MS_ABORT_UNDERVOLTS,
* ``remaining_charge_min`` (%), every ``remaining_charge_sample_time``:
  ``m_lithium_battery_relative_charge`` below it -> MS_ABORT_CHARGE_MIN
  (both read from the driver's battery model, ``drivers.energy``).

Not modelled, so never triggered (documented, not ignored in silence):
``battery_min``, vacuum, leak, heap (``reqd_spare_heap``, ``reqd_free_heap``),
CPU (``max_allowable_busy_cpu_cycles``), GPS (``invalid_gps``) and watchdog
checks -- the simulator has no leak or computer model. Public missions give
them (``data/behavior_args_seen.csv``); they are accepted with their units
checked, and :data:`NOT_MODELLED` names them.
"""

from __future__ import annotations

from simstack.control.behaviors.base import Behavior
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel.state_table import bind

__all__ = ["Abend", "NOT_MODELLED"]

NOT_MODELLED = ("battery_min", "battery_sample_time", "vacuum_min", "vacuum_max",
                "vacuum_sample_time", "leakdetect_sample_time", "reqd_spare_heap", "no_cop_tickle_for",
                "no_cop_tickle_percent", "chk_sensor_reasonableness", "reqd_free_heap",
                "max_allowable_busy_cpu_cycles", "invalid_gps", "samedepth_for_surfacing", "use_thruster_for_ascent")


class Abend(Behavior):
    name = "abend"
    start_arg = None

    def __init__(self, *a, **kw) -> None:
        super().__init__(*a, **kw)
        g = self.args.get
        self.overtime = float(g("overtime", -1))
        self.overdepth = float(g("overdepth", -1))
        self.overdepth_dt = float(g("overdepth_sample_time", 10))
        self.samedepth = float(g("samedepth_for", -1))
        self.samedepth_dt = float(g("samedepth_for_sample_time", 30))
        self.max_wpt = float(g("max_wpt_distance", -1))
        self.stalled = float(g("stalled_for", -1))
        self.stalled_dt = float(g("stalled_for_sample_time", 150))
        self.t_next_depth = 0.0
        self.t_next_same = 0.0
        self.z_ref = 0.0
        self.t_ref = 0.0
        self.t_next_stall = 0.0
        self.t_moving = 0.0
        self.undervolts = float(g("undervolts", -1))
        self.undervolts_dt = float(g("undervolts_sample_time", 60))
        self.charge_min = float(g("remaining_charge_min", -1))
        self.charge_dt = float(g("remaining_charge_sample_time", 60))
        self.t_next_volts = 0.0
        self.t_next_charge = 0.0

    def on_activate(self, fs) -> None:
        # as the masterdata says: overdepth (when enabled) is clipped to the glider's F_MAX_WORKING_DEPTH
        if self.overdepth > 0.0 and fs.f_max_working_depth > 0.0:
            self.overdepth = min(self.overdepth, fs.f_max_working_depth)

    def step(self, fs) -> None:
        t = fs.t
        if self.overtime > 0.0 and t > self.overtime:
            fs.abort(self, "MS_ABORT_OVERTIME", {"overtime_s": self.overtime})
            return
        if self.overdepth > 0.0 and t >= self.t_next_depth:
            self.t_next_depth = t + self.overdepth_dt
            if fs.m_depth > self.overdepth:
                fs.abort(self, "MS_ABORT_OVERDEPTH", {"m_depth": fs.m_depth, "overdepth_m": self.overdepth})
                return
        if self.max_wpt > 0.0 and fs.m_dist_to_wpt > self.max_wpt:
            fs.abort(self, "MS_ABORT_WPT_TOOFAR", {"m_dist_to_wpt": fs.m_dist_to_wpt,
                                                   "max_wpt_distance_m": self.max_wpt})
            return
        under = fs.dr.state == 1
        if self.samedepth > 0.0 and t >= self.t_next_same:
            self.t_next_same = t + self.samedepth_dt
            z = fs.m_depth
            if not under or abs(z - self.z_ref) > 0.5:
                self.z_ref, self.t_ref = z, t
            elif t - self.t_ref >= self.samedepth:
                fs.abort(self, "MS_ABORT_SAMEDEPTH", {"m_depth": z, "samedepth_for_s": self.samedepth})
                return
        if self.stalled > 0.0 and t >= self.t_next_stall:
            self.t_next_stall = t + self.stalled_dt
            if not under or fs.dr.speed >= 0.05:
                self.t_moving = t
            elif t - self.t_moving >= self.stalled:
                fs.abort(self, "MS_ABORT_STALLED", {"stalled_for_s": self.stalled})
                return
        if self.undervolts > 0.0 and t >= self.t_next_volts:
            self.t_next_volts = t + max(self.undervolts_dt, 0.0)
            if fs.m_battery < self.undervolts:
                fs.abort(self, "MS_ABORT_UNDERVOLTS", {"m_battery": fs.m_battery, "undervolts_v": self.undervolts})
                return
        if self.charge_min > 0.0 and t >= self.t_next_charge:
            self.t_next_charge = t + max(self.charge_dt, 0.0)
            charge = fs.m_lithium_battery_relative_charge
            if charge < self.charge_min:
                fs.abort(self, "MS_ABORT_CHARGE_MIN", {"m_lithium_battery_relative_charge": charge,
                                                       "remaining_charge_min_pct": self.charge_min})


bind(Abend, B.AB_T, "abend")
