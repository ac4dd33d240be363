"""The emulated Slocum flight software: one cycle = sensors in, motor commands out.

The flight software sees only what a glider sees: the driver's sensor
readings (``m_`` names, see :mod:`simstack.control.sensors`), the mission and
its own state. It never imports ``drivers``; it does not know the true
position or the current -- only its dead-reckoned position and its own
current estimate. The runner (:mod:`simstack.glidersim.runner`) wires it to
a driver.

One cycle (``u_cycle_time``, 4 s by default), as on the glider:

1. read the sensors; a valid GPS fix at the surface resets the position,
2. dead reckoning over the last cycle (:mod:`simstack.control.dead_reckoning`),
3. layered behaviours in mission order; the first request for a control
   (heading, pitch, buoyancy) wins it (:mod:`simstack.control.behaviors`),
4. dynamic control: heading PID on the fin, battery for pitch, pump for
   buoyancy (:mod:`simstack.control.autopilot`),
5. the actuator commands are returned for the driver.

Hot path: flat floats and ``math``; no dicts are built per cycle except the
one reused command dict. Events (behaviour changes, waypoints, surfacings,
fixes, inflections, aborts, mission end) are appended to :attr:`events` for
the runner to hand to observers.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from simstack.control.autopilot import HeadingAutopilot, PitchServo
from simstack.control.behaviors import Behavior
from simstack.control.behaviors.base import ACTIVE, WAITING
from simstack.control.flight_api import ABORTED, COMPLETED, RUNNING, BehaviorInterface
from simstack.control.dead_reckoning import MISSION_START, UNDERWATER, DeadReckoning
from simstack.control.kernel.behavior_api_k import count_idle, hold_at_surface, reset_requests
from simstack.control.kernel.cycle_k import (DIVING, GPS_SEEN, READS, abort_climb, abort_wait, begin_cycle, control,
                                             gps_xy)
from simstack.control.kernel.dr_k import dr_step
from simstack.control.kernel.behavior_rows import behavior_rows
from simstack.control.kernel.fs_layout import FS, F_SIZE, HOLDER, NO_OWNER, WANT_FIN_VALUE
from simstack.control.kernel.state_table import OWNER, attach, bind
from drivers.protocol import C_SIZE, R_SIZE, READINGS
from simstack.control.flight_settings import (MissionConfigError, behaviors_from_mission, mission_settings,
                                              settings_from_overrides)
from simstack.control.vocabulary import SIMULATOR_SETTINGS, sensor_vocabulary
from simstack.ddmm_k import ddmm_to_deg_scalar, deg_to_ddmm_scalar  # noqa: F401 (re-exported)
from simstack.geo import metres_per_degree

__all__ = ["FlightSoftware", "MissionConfigError", "ddmm_to_deg_scalar", "deg_to_ddmm_scalar",
           "RUNNING", "COMPLETED", "ABORTED"]

_GPS_INVALID = 69696969.0
_READS = np.array(READS, dtype=np.int64)  #: the readings the cycle reads (the others of R stay 0)
_READ_NAMES = tuple(READINGS[i] for i in READS)


class FlightSoftware(BehaviorInterface):
    """The glider's flight code: sensor table in, motor commands out, one cycle at a time.

    ``behaviors``: instances in priority order (use :meth:`from_mission`).
    ``settings``: (name, value, where) overrides of ``u_`` / ``f_`` / ``c_``
    sensors (a mission's ``sensor:`` lines, then the caller's).
    ``initial_fix``: (lat_deg, lon_deg) of the fix GliderDOS had when the
    mission was started (a real glider will not start a mission without one);
    it is the LMC origin. None: the glider holds at the surface until the
    driver's GPS gives the first fix.
    """

    def __init__(self, behaviors: Sequence[Behavior], settings: Iterable[tuple[str, float, str]] = (), *,
                 initial_fix: tuple[float, float] | None = None, name: str = "mission") -> None:
        self.name = name
        self.behaviors = list(behaviors)
        self.cycle_list = [b for b in self.behaviors if not b.passive]
        self.u, self.kept_settings, self.given_settings = settings_from_overrides(settings)
        #: sensors the mission (or caller) set that simstack keeps but does not model, each once
        self.not_modelled: tuple[str, ...] = tuple(sorted(n for n in self.kept_settings
                                                          if n not in SIMULATOR_SETTINGS))
        #: the state array (fs_layout): this object's numbers and those of its dead reckoning, autopilot and
        #: servo are views of it, and the compiled cycle flies it
        attach(self, np.zeros(F_SIZE))
        self._R = np.zeros(R_SIZE)  #: this cycle's readings (drivers.protocol.READINGS order)
        self._C = np.zeros(C_SIZE)  #: the commands (drivers.protocol.COMMANDS order)
        #: the behaviours' kinds and state rows (behaviors_layout): each behaviour's numbers are views of its row
        self.BK, self.BS, self.BD = behavior_rows(self.cycle_list)
        for j, b in enumerate(self.cycle_list):
            b.owner_code = float(j)  # a control's owner in F: its position in the cycle list
        #: the owner of each code + 2 (HOLDER, NO_OWNER, then the cycle list)
        self._by_code: tuple[Any, ...] = (_Holder, None, *self.cycle_list)
        self._init_controllers(self.u)
        self._init_origin(initial_fix)
        self._init_readings()
        self._init_behavior_interface()
        self._init_outputs()

    def _init_controllers(self, u: Mapping[str, float]) -> None:
        """The settings the cycle reads, copied to attributes (the hot path reads no dicts), and the
        dead reckoning, heading autopilot and pitch servo built from them."""
        self.u_cycle_time = u["u_cycle_time"]
        self.use_cc = u["u_use_current_correction"] != 0.0
        self.u_reqd_depth_at_surface = u["u_reqd_depth_at_surface"]
        self.u_iridium_call_secs = max(u["u_iridium_call_secs"], 0.0)
        self.f_max_working_depth = u["f_max_working_depth"]
        self.u_dive_depth = u["u_dive_depth_underwater"]
        self.pump_max = u["f_ballast_pumped_safety_max"]
        self.batt_lo, self.batt_hi = u["f_battpos_safety_min"], u["f_battpos_safety_max"]
        self.surface_battpos = min(max(u["u_pitch_surface_battpos"], self.batt_lo), self.batt_hi)
        F = self.F
        self.dr = DeadReckoning(u["u_min_pitch_for_speed"], u["u_max_dr_speed"], u["u_avg_speed_alpha"],
                                u["u_angle_of_attack"], F=F)
        self.ap = HeadingAutopilot(u["u_hd_fin_ap_gain"], u["u_hd_fin_ap_igain"], u["u_hd_fin_ap_dgain"],
                                   u["f_fin_safety_max"], u["u_heading_deadband"], F=F)
        self.holdoff = u["u_hd_fin_ap_inflection_holdoff"]
        self.pitch_steady = u["u_pitch_ap_steady"]
        self._pitch_prev = 0.0
        self.servo = PitchServo(u["u_pitch_ap_gain"], u["u_pitch_ap_deadband"], u["u_pitch_max_delta_battpos"],
                                self.batt_lo, self.batt_hi, F=F)

    def _init_origin(self, initial_fix: tuple[float, float] | None) -> None:
        """The LMC origin: GliderDOS's fix at mission start, or none until the first GPS fix."""
        self.lat0 = self.lon0 = float("nan")
        self.m_per_lat = self.m_per_lon = 1.0
        self.has_origin = False
        if initial_fix is not None:
            self.set_origin(float(initial_fix[0]), float(initial_fix[1]))
            self.dr.fix(0.0, 0.0, 0.0, self.use_cc)

    def _init_readings(self) -> None:
        """Clock and last sensor readings, before the first cycle has read any."""
        # time
        self.cycle_index = 0
        self.t0_abs = 0.0
        self.m_present_time = 0.0
        self.t = 0.0
        self.dt = 0.0
        # last readings
        self.m_depth = 0.0
        self.m_pitch = 0.0
        self.m_heading = 0.0
        self.m_roll = 0.0
        self.m_altitude = -1.0
        self.m_battery = math.nan  # V, and the fuel gauge (%): read each cycle, checked by abend
        self.m_lithium_battery_relative_charge = math.nan
        self.m_battpos = 0.0
        self.m_oil = 0.0
        self.m_fin = 0.0
        self.m_hdg_rate = 0.0
        self.m_gps_lat = float("nan")
        self.m_gps_lon = float("nan")
        self.gps_fix = False

    def _init_behavior_interface(self) -> None:
        """What the behaviours request each cycle (the control owners) and what they read back."""
        self.m_dist_to_wpt = -1.0
        self.x_hit_a_waypoint = False
        self.t_last_comms = 0.0
        self.hdg_owner: Behavior | None = None
        self.pitch_owner: Behavior | None = None
        self.bpump_owner: Behavior | None = None
        self.prev_hdg_owner: Behavior | None = None
        self.prev_pitch_owner: Behavior | None = None
        self.prev_bpump_owner: Behavior | None = None
        self.want_c_heading = 0.0
        self.want_fin_value: float | None = None
        self.pitch_mode = 1
        self.pitch_value = 0.0
        self.bpump_value = 0.0
        self.surface_kit = False

    def _init_outputs(self) -> None:
        """Commands, mission status and the event list; the command dict is built once and reused."""
        self.c_heading = 0.0
        self.c_fin = 0.0
        self.c_pitch = 0.0
        self.c_battpos = float("nan")
        self.c_de_oil_vol = float("nan")
        self.c_gps_on = 0.0
        self.c_air_pump = 0.0
        self.x_inflecting = False
        self.t_inflection = -1e30
        self.x_wpt_index = -1
        self.c_wpt_x = self.c_wpt_y = float("nan")
        self.c_wpt_lat = self.c_wpt_lon = float("nan")
        self.m_tot_num_inflections = 0
        self.status = RUNNING
        self.end_reason: str | None = None
        self.abort_reason: str | None = None
        self.surfacings = 0
        self.events: list[tuple[float, str, dict[str, Any]]] = []
        self._idle_cycles = 0
        self._abort_phase = 0
        self._abort_t_surface = 0.0
        self.commands: dict[str, float] = {"c_fin": 0.0, "c_battpos": 0.0, "c_de_oil_vol": 0.0,
                                           "c_gps_on": 0.0, "c_air_pump": 0.0}

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_mission(cls, mission: Any, settings: Iterable[tuple[str, float, str]] = (), *,
                     initial_fix: tuple[float, float] | None = None,
                     vehicle_settings: Iterable[tuple[str, float, str]] = ()) -> "FlightSoftware":
        """Build from a parsed :class:`simstack.control.mission_file.Mission`.

        Precedence, lowest first: the sensor table's defaults, ``vehicle_settings``
        (the glider's factory / autoexec values), the mission's ``sensor:``
        lines, then ``settings`` (e.g. the command line's ``--cycle``). A behaviour simstack has no class
        for, or an argument it cannot fly, raises :class:`MissionConfigError`
        naming file and line.
        """
        behs = behaviors_from_mission(mission)
        return cls(behs, [*vehicle_settings, *mission_settings(mission), *settings], initial_fix=initial_fix,
                   name=getattr(mission, "name", "mission"))

    # ------------------------------------------------------------------ coordinates
    def set_origin(self, lat_deg: float, lon_deg: float) -> None:
        """Set the LMC origin (decimal degrees) without touching the dead reckoning: what the
        first GPS fix does, or the runner for a FlightSoftware handed to it without one."""
        self.lat0, self.lon0 = lat_deg, lon_deg
        self.m_per_lat, self.m_per_lon = metres_per_degree(lat_deg)
        self.has_origin = True

    def deg_to_lmc(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        return (lon_deg - self.lon0) * self.m_per_lon, (lat_deg - self.lat0) * self.m_per_lat

    def ddmm_to_lmc(self, lat_ddmm: float, lon_ddmm: float) -> tuple[float, float]:
        return self.deg_to_lmc(ddmm_to_deg_scalar(lat_ddmm), ddmm_to_deg_scalar(lon_ddmm))

    def lmc_to_deg(self, x: float, y: float) -> tuple[float, float]:
        return self.lat0 + y / self.m_per_lat, self.lon0 + x / self.m_per_lon

    # ------------------------------------------------------------------ the cycle
    def cycle(self, s: Mapping[str, float]) -> dict[str, float]:
        """One flight-software cycle on the sensor readings ``s``; returns the actuator commands.

        Steps (each the compiled cycle's own function, :mod:`simstack.control.kernel.cycle_k`): the
        clock and readings (:func:`begin_cycle`), the GPS (:meth:`_gps`, only when the receiver reports a
        fix with the GPS on), the dive, dead reckoning over the last cycle, the behaviours
        (:meth:`_behaviors_step`), control and the commands (:meth:`_control`); the events around them
        are made here.
        """
        F, R = self.F, self._R
        R[_READS] = [s[k] for k in _READ_NAMES]
        flags, depth_prev, pitch_prev, hd_prev = begin_cycle(F, R, self.cycle_index == 0)
        if flags:  # (else the dead reckoning is flown)
            if flags & GPS_SEEN:
                self._gps(s)
            depth = s["m_depth"]
            if flags & DIVING:
                dr = self.dr
                dr.ready_to_dive()
                dr.dived()
                self.event("dive", {"m_depth": depth})
            dr_step(F, self.dt, depth_prev, depth, pitch_prev, s["m_pitch"], hd_prev, s["m_heading"], self.use_cc)
        self._behaviors_step()
        return self._control()

    def _gps(self, s: Mapping[str, float]) -> None:
        """The receiver reports a fix and the GPS is on (the cycle checks that): a valid fix while the
        glider is not under water resets the DR position (the first fix ever also sets the LMC origin)."""
        self.gps_fix = False
        glat, glon = s["m_gps_lat"], s["m_gps_lon"]
        if glat == _GPS_INVALID or glon == _GPS_INVALID:
            return
        if not self.has_origin:
            self.set_origin(ddmm_to_deg_scalar(glat), ddmm_to_deg_scalar(glon))
        x, y = gps_xy(self.F, glat, glon)
        dr = self.dr
        if dr.state != UNDERWATER:
            self.gps_fix = True
            self.m_gps_lat, self.m_gps_lon = glat, glon
            was_state = dr.state
            first_after_dive = dr.fix(self.t, x, y, self.use_cc)
            if first_after_dive or was_state == MISSION_START:
                self.event("gps_fix", {"valid": True, "lat": glat, "lon": glon, "x_lmc": x, "y_lmc": y,
                                       "dr_error_m": math.hypot(x - dr.surf_x, y - dr.surf_y)
                                       if first_after_dive else 0.0,
                                       "m_water_vx": dr.water_vx, "m_water_vy": dr.water_vy,
                                       "dr_time_s": dr.last_dr_time})

    def _behaviors_step(self) -> None:
        """The layered behaviours in mission order (or the first-fix wait / the abort sequence); the first
        request for a control wins it. Three idle cycles in a row end the mission."""
        reset_requests(self.F)
        if not self.has_origin:
            self.c_heading = self.m_heading
            hold_at_surface(self.F, HOLDER)  # until the first fix
        elif self._abort_phase:
            self._abort_step()
        elif not self.cycle_list:
            # a mission of sensor settings only (ctdon.mi): the glider applies them and the mission is done
            self.end_mission(None, "no behaviour to fly: the mission's sensor settings are applied, mission done")
        else:
            for b in self.cycle_list:
                st = b.state
                if st == WAITING:
                    if b.ready(self):
                        b.activate(self)
                        st = ACTIVE
                if st == ACTIVE:
                    b.step(self)
                    if self.status != RUNNING:  # only a step can end or abort the mission
                        break
            if count_idle(self.F) and self.status == RUNNING:
                self.end_mission(None, "no behaviour left active (stack idle)")

    def _abort_step(self) -> None:
        """The abort sequence: climb at full buoyancy, then wait at the surface for a fix (<= 300 s)."""
        F = self.F
        if self._abort_phase == 1:
            if abort_climb(F):
                return
            self._abort_phase = 2
            self._abort_t_surface = self.t
            self.surfacings += 1
            self.dr.surfaced(self.t)
            self.event("surfacing", {"behavior": "abort", "index": -1, "m_depth": self.m_depth,
                                     "dr_x_lmc": self.dr.x, "dr_y_lmc": self.dr.y, "number": self.surfacings})
        if abort_wait(F):
            self.status = ABORTED

    def _control(self) -> dict[str, float]:
        """Control and the cycle closed (:func:`simstack.control.kernel.cycle_k.control`), the mission's
        end reported; returns the commands in force (the command dict, built once and reused)."""
        control(self.F, self._C, self.dt)
        if self.status != RUNNING:
            self.event("mission_end", {"reason": self.abort_reason or self.end_reason,
                                       "aborted": self.status == ABORTED})
        c = self.commands
        c["c_fin"], c["c_battpos"], c["c_de_oil_vol"], c["c_gps_on"], c["c_air_pump"] = self._C.tolist()
        return c

    @property
    def x_behavior(self) -> str:
        """The behaviour on top of the stack: of those that won a control in the last cycle, the one
        first in the mission ("abort" in the abort sequence, "" when none did).

        Why a property: only the record and the observers read it, so it is found when read, not built
        every cycle; the last cycle's owners are kept (``prev_*_owner``) until the next one.
        """
        top = None
        for o in (self.prev_hdg_owner, self.prev_pitch_owner, self.prev_bpump_owner):
            if o is not None and o is not _Holder and (top is None or o.index < top.index):
                top = o
        return top.name if top is not None else ("abort" if self._abort_phase else "")

    # ------------------------------------------------------------------ reporting
    def kept_sensors(self) -> dict[str, tuple[float, str, int]]:
        """Every sensor setting made (vehicle, autoexec, mission, caller): name -> (value, unit, dbd bytes).

        A glider logs every sensor it knows, modelled here or not; the Dinkum logger writes these as
        sensors that hold their value (those the per-cycle state carries are logged from it instead).
        """
        voc = sensor_vocabulary()
        out = {}
        for n, v in self.given_settings.items():
            k = voc[n] if n in voc else None
            out[n] = (v, k.units[0] if k and k.units else "nodim", k.nbytes if k and k.nbytes in (1, 2, 4, 8) else 4)
        return out

    def position_deg(self) -> tuple[float, float]:
        """The believed position (lat, lon) in decimal degrees."""
        return self.lmc_to_deg(self.dr.x, self.dr.y)

    def drain_events(self) -> list[tuple[float, str, dict[str, Any]]]:
        ev, self.events = self.events, []
        return ev


class _HolderType(Behavior):
    """Stand-in owner for the flight software's own requests (first fix wait, abort)."""

    name = "flight_software"
    passive = True
    start_arg = None


_Holder = _HolderType({}, index=-1)
_Holder.owner_code = HOLDER


class _OwnerView:
    """A control's owner (a behaviour of the cycle list, the flight software's holder, None) that is
    the position code ``F[i]`` (fs_layout: NO_OWNER, HOLDER, the position in ``fs.cycle_list``)."""

    __slots__ = ("i",)

    def __init__(self, i: int) -> None:
        self.i = i

    def __get__(self, fs: Any, cls: Any = None) -> Any:
        return self if fs is None else fs._by_code[int(fs._Fitem(self.i)) + 2]

    def __set__(self, fs: Any, b: Any) -> None:
        fs.F[self.i] = NO_OWNER if b is None else b.owner_code


class _FinView:
    """want_fin_value: the fin a behaviour set (rad), None (nan in F) while the autopilot steers."""

    def __get__(self, fs: Any, cls: Any = None) -> Any:
        if fs is None:
            return self
        w = fs._Fitem(WANT_FIN_VALUE)
        return None if w != w else w

    def __set__(self, fs: Any, w: float | None) -> None:
        fs.F[WANT_FIN_VALUE] = math.nan if w is None else w


bind(FlightSoftware, FS, "fs")
for _f in FS.of("fs", (OWNER,)):
    setattr(FlightSoftware, _f.attr, _OwnerView(_f.index))
FlightSoftware.want_fin_value = _FinView()  # type: ignore[assignment]
