"""What a behaviour may read from and ask of the flight software: its declared interface.

Why: behaviours used to reach into :class:`simstack.control.flight.FlightSoftware`
for whatever they needed, so any change to the flight software could break
one in silence. This Protocol is the whole contract -- the readings and
state a behaviour reads (glider units: s, m, rad), the requests it makes
(``want_*``: the first request of a cycle wins the control) and the
events it reports. ``FlightSoftware`` implements it; a test checks that
every ``fs.NAME`` a behaviour uses is declared here.
"""

from __future__ import annotations

from typing import Any, Mapping, Protocol, runtime_checkable

__all__ = ["FlightInterface"]


@runtime_checkable
class FlightInterface(Protocol):
    # --- time and readings (this cycle) ------------------------------------
    t: float                  #: s since the mission started
    dt: float                 #: s since the last cycle
    cycle_index: int          #: cycles since the mission started (0: the first)
    m_present_time: float     #: s since 1970 (UTC)
    m_depth: float            #: m, + down
    m_heading: float          #: rad, compass
    m_altitude: float         #: m above the seafloor, -1 when the altimeter has none
    m_battery: float          #: V, the battery voltage
    m_lithium_battery_relative_charge: float  #: %, the fuel gauge
    gps_fix: bool             #: a valid GPS fix arrived this cycle
    u_reqd_depth_at_surface: float  #: m: shallower counts as at the surface
    u_iridium_call_secs: float  #: s the Iridium session after a surface fix lasts
    f_max_working_depth: float  #: m, the depth rating (< 0: none)
    use_cc: bool              #: u_use_current_correction
    dr: Any                   #: dead reckoning (x, y LMC m; water_vx/vy, speed, avg_speed m/s; state)
    F: Any                    #: the state array all of the above are views of (fs_layout), for the kernel steps
    # --- shared mission state ----------------------------------------------
    m_dist_to_wpt: float      #: m to the active waypoint, -1 if none
    x_hit_a_waypoint: bool    #: set for the cycle a waypoint is reached
    t_last_comms: float       #: s into the mission of the last surface "comms"
    c_battpos: float          #: in, the battery command in force
    c_de_oil_vol: float       #: cc, the pump command in force
    prev_hdg_owner: Any       #: who held each control in the previous cycle (None: idle)
    prev_pitch_owner: Any
    prev_bpump_owner: Any

    # --- requests (first request of the cycle wins the control) ------------
    def want_heading(self, b: Any, heading_rad: float) -> None: ...
    def want_fin(self, b: Any, fin_rad: float) -> None: ...
    def want_pitch(self, b: Any, mode: int, value: float) -> None: ...
    def want_bpump(self, b: Any, cc: float) -> None: ...
    def hold_at_surface(self, b: Any) -> None: ...

    # --- waypoints and coordinates ------------------------------------------
    def set_waypoint(self, i: int, x: float, y: float, lat_ddmm: float, lon_ddmm: float) -> None: ...
    def clear_waypoint(self) -> None: ...
    def ddmm_to_lmc(self, lat_ddmm: float, lon_ddmm: float) -> tuple[float, float]: ...
    def lmc_to_deg(self, x: float, y: float) -> tuple[float, float]: ...

    # --- what happened --------------------------------------------------------
    def event(self, kind: str, detail: dict[str, Any]) -> None: ...
    def inflection(self, b: Any, depth: float, to: str) -> None: ...
    def surface_reached(self, b: Any) -> None: ...
    def surface_done(self, b: Any) -> None: ...
    def end_mission(self, b: Any, reason: str) -> None: ...
    def abort(self, b: Any, reason: str, detail: Mapping[str, Any] | None = None) -> None: ...
