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
from simstack.control.kernel import behavior_kinds_k as K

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
        """The checks (:func:`~simstack.control.kernel.behavior_kinds_k.abend_step`); the first that fails aborts."""
        code = K.abend_step(fs.F, self._BS, self._j)
        if code:
            reason, detail = self._why(fs, code)
            fs.abort(self, reason, detail)

    def _why(self, fs, code: int) -> tuple[str, dict[str, float]]:
        """The abort's reason and detail of a failed check (its code, K.AB_*)."""
        if code == K.AB_OVERTIME:
            return "MS_ABORT_OVERTIME", {"overtime_s": self.overtime}
        if code == K.AB_OVERDEPTH:
            return "MS_ABORT_OVERDEPTH", {"m_depth": fs.m_depth, "overdepth_m": self.overdepth}
        if code == K.AB_WPT_TOOFAR:
            return "MS_ABORT_WPT_TOOFAR", {"m_dist_to_wpt": fs.m_dist_to_wpt, "max_wpt_distance_m": self.max_wpt}
        if code == K.AB_SAMEDEPTH:
            return "MS_ABORT_SAMEDEPTH", {"m_depth": fs.m_depth, "samedepth_for_s": self.samedepth}
        if code == K.AB_STALLED:
            return "MS_ABORT_STALLED", {"stalled_for_s": self.stalled}
        if code == K.AB_UNDERVOLTS:
            return "MS_ABORT_UNDERVOLTS", {"m_battery": fs.m_battery, "undervolts_v": self.undervolts}
        return "MS_ABORT_CHARGE_MIN", {"m_lithium_battery_relative_charge": fs.m_lithium_battery_relative_charge,
                                       "remaining_charge_min_pct": self.charge_min}


bind(Abend, B.AB_T, "abend")
