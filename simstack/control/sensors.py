"""The flight software's sensor table: every name it reads, writes or logs.

A Slocum glider keeps all its state in "sensors" named by prefix: ``m_``
measured, ``c_`` commanded, ``u_`` user setting, ``x_`` computed by the
software, ``f_`` factory setting. The simulation's truth (``xs_``) is not here: the
driver defines it (``drivers.sensing.TRUTH_FIELDS``), the flight software never sees it. Keeping the table explicit lets a
mission's ``sensor:`` lines be checked (an unknown name is reported, never
ignored), gives the dinkum writer its byte widths, and gives every observer the
units. Units follow Teledyne's masterdata: angles rad, compass headings
(0 = north, clockwise), battery position in inches (+ forward, nose down),
pump volumes in cc (+ buoyant), lat/lon signed DDMM.mmm.

``nbytes`` is the width a dinkum ``.dbd`` file stores the sensor in (1, 2, 4,
8); 0 marks a value that is not a number (``x_behavior``) and so is not in dbd
files.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

__all__ = ["SensorDef", "SENSORS", "settable", "DR_STATES"]


@dataclass(frozen=True)
class SensorDef:
    """One sensor: glider name, unit (masterdata spelling), default, dbd width, meaning."""

    name: str
    unit: str
    default: float | str
    nbytes: int
    doc: str


#: ``x_dr_state`` values, as on real gliders.
DR_STATES: Mapping[int, str] = MappingProxyType({
    0: "mission_start: no fix yet",
    1: "underwater: dead reckoning",
    2: "awaiting_fix: at the surface, waiting for the first GPS fix",
    3: "awaiting_postfix: fixed; water velocity estimated; waiting to dive",
    4: "awaiting_dive: surface behaviour done, about to dive",
})

_NAN = float("nan")

_TABLE: tuple[tuple[str, str, float | str, int, str], ...] = (
    # --- measured (from the driver's sensors, or derived from them) ---------
    ("m_present_time", "timestamp", 0.0, 8, "time of this cycle, s since 1970 (UTC)"),
    ("m_present_secs_into_mission", "sec", 0.0, 4, "seconds since the mission started"),
    ("m_depth", "m", 0.0, 4, "depth from the pressure sensor, positive down"),
    ("m_pressure", "bar", 0.0, 4, "pressure sensor reading"),
    ("m_depth_rate", "m/s", 0.0, 4, "depth rate over the last cycle, + down"),
    ("m_pitch", "rad", 0.0, 4, "pitch from the attitude sensor, + nose up"),
    ("m_roll", "rad", 0.0, 4, "roll from the attitude sensor, + starboard down"),
    ("m_heading", "rad", 0.0, 4, "compass heading, 0 = north, clockwise, [0, 2pi)"),
    ("m_hdg_rate", "rad/sec", 0.0, 4, "heading rate over the last cycle"),
    ("m_fin", "rad", 0.0, 4, "fin (rudder) position, + turns to starboard"),
    ("m_battpos", "in", 0.0, 4, "pitch battery position, + forward (nose down)"),
    ("m_de_oil_vol", "cc", 0.0, 4, "buoyancy engine oil volume, + buoyant (deep pump)"),
    ("m_ballast_pumped", "cc", 0.0, 4, "ballast pumped, + buoyant (shallow pump)"),
    ("m_altitude", "m", -1.0, 4, "altimeter: height above the seafloor; -1 when out of range"),
    ("m_water_depth", "m", -1.0, 4, "m_depth + m_altitude when the altimeter is valid, else -1"),
    ("m_gps_lat", "lat", _NAN, 8, "last GPS fix latitude, DDMM.mmm (NaN before the first fix)"),
    ("m_gps_lon", "lon", _NAN, 8, "last GPS fix longitude, DDMM.mmm"),
    ("m_gps_status", "enum", 1.0, 1, "0 = valid fix this cycle, else no fix"),
    ("m_vacuum", "inHg", 7.0, 4, "internal vacuum"),
    ("m_battery", "volts", 15.0, 4, "battery voltage"),
    ("m_coulomb_amphr_total", "amp-hrs", 0.0, 4, "charge drawn from the pack (the coulomb counter)"),
    ("m_lithium_battery_relative_charge", "%", 100.0, 4, "charge left in the pack (the fuel gauge)"),
    ("m_lat", "lat", _NAN, 8, "position the glider believes, DDMM.mmm (GPS at the surface, DR below)"),
    ("m_lon", "lon", _NAN, 8, "position the glider believes, DDMM.mmm"),
    ("m_x_lmc", "m", 0.0, 4, "believed position east of the LMC origin (the mission start)"),
    ("m_y_lmc", "m", 0.0, 4, "believed position north of the LMC origin"),
    ("m_speed", "m/s", 0.0, 4, "horizontal speed through water from depth rate and pitch"),
    ("m_avg_speed", "m/s", 0.0, 4, "running mean of m_speed while flying (current correction uses it)"),
    ("m_water_vx", "m/s", 0.0, 4, "depth-averaged current east, estimated at the surface"),
    ("m_water_vy", "m/s", 0.0, 4, "depth-averaged current north, estimated at the surface"),
    ("m_dr_time", "sec", 0.0, 4, "time since the last GPS fix used by dead reckoning"),
    ("m_dr_surf_x_lmc", "m", 0.0, 4, "dead-reckoned x when the glider reached the surface"),
    ("m_dr_surf_y_lmc", "m", 0.0, 4, "dead-reckoned y when the glider reached the surface"),
    ("m_gps_fix_x_lmc", "m", 0.0, 4, "x of the first fix after surfacing"),
    ("m_gps_fix_y_lmc", "m", 0.0, 4, "y of the first fix after surfacing"),
    ("m_dist_to_wpt", "m", -1.0, 4, "distance from the believed position to the active waypoint"),
    ("m_tot_num_inflections", "nodim", 0.0, 4, "inflections since the mission started"),
    ("m_cycle_number", "nodim", 0.0, 4, "cycles since the mission started"),
    # --- commanded ---------------------------------------------------------
    ("c_heading", "rad", 0.0, 4, "heading the active heading behaviour asks for"),
    ("c_fin", "rad", 0.0, 4, "fin position sent to the driver"),
    ("c_pitch", "rad", 0.0, 4, "pitch the pitch servo aims at (use_pitch 3)"),
    ("c_battpos", "in", 0.0, 4, "battery position sent to the driver"),
    ("c_de_oil_vol", "cc", 0.0, 4, "oil volume sent to the driver"),
    ("c_ballast_pumped", "cc", 0.0, 4, "same as c_de_oil_vol (shallow-pump name)"),
    ("c_gps_on", "bool", 0.0, 1, "GPS receiver power"),
    ("c_air_pump", "bool", 0.0, 1, "air bladder pump (inflates at the surface)"),
    ("c_wpt_lat", "lat", _NAN, 8, "active waypoint, DDMM.mmm"),
    ("c_wpt_lon", "lon", _NAN, 8, "active waypoint, DDMM.mmm"),
    ("c_wpt_x_lmc", "m", _NAN, 4, "active waypoint east of the LMC origin"),
    ("c_wpt_y_lmc", "m", _NAN, 4, "active waypoint north of the LMC origin"),
    # --- user settings (a mission may set them with sensor: lines) -----------
    ("u_cycle_time", "sec", 4.0, 4, "nominal length of one flight-software cycle"),
    ("u_use_current_correction", "nodim", 0.0, 1,
     "1: add the estimated current to dead reckoning and steer against it; 0: assume still water"),
    ("u_reqd_depth_at_surface", "m", 2.0, 4, "shallower than this the glider counts as at the surface"),
    ("u_dive_depth_underwater", "m", 4.0, 4,
     "simstack: deeper than this after a surfacing x_dr_state goes awaiting_dive -> underwater"),
    ("u_min_pitch_for_speed", "rad", 0.05, 4,
     "below this |pitch| (3 deg: mid-inflection) the depth-rate speed would blow up: m_speed = 0, as when the "
     "depth does not change (comet computes it at 7.5 deg and logs 0 when the depth stands still)"),
    ("u_max_dr_speed", "m/s", 1.0, 4, "cap on the depth-rate speed estimate"),
    ("u_angle_of_attack", "rad", 0.0, 4,
     "angle of attack dead reckoning assumes: m_speed = |dz/dt| / tan(|pitch| + |u_angle_of_attack|); "
     "0 takes the body axis for the path (comet logged 0.042-0.050)"),
    ("u_avg_speed_alpha", "nodim", 0.05, 4, "weight of a new m_speed in m_avg_speed"),
    ("u_hd_fin_ap_gain", "1/rad", 1.0, 4, "heading autopilot: fin per heading error"),
    ("u_hd_fin_ap_igain", "1/rad-sec", 0.03, 4, "heading autopilot: fin per integrated error"),
    ("u_hd_fin_ap_dgain", "sec/rad", 0.0, 4, "heading autopilot: fin per heading rate (damping)"),
    ("u_hd_fin_ap_inflection_holdoff", "sec", 0.0, 4,
     "heading autopilot: seconds after an inflection with the integrator frozen"),
    ("u_heading_deadband", "rad", 0.0, 4, "heading errors below this leave the fin alone"),
    ("u_pitch_ap_gain", "in/rad", -1.0, 4,
     "pitch servo: battery move per pitch error (< 0: battery aft raises the nose)"),
    ("u_pitch_ap_deadband", "rad", 0.0524, 4, "pitch servo: errors below this leave the battery alone"),
    ("u_pitch_max_delta_battpos", "in", 0.4, 4, "pitch servo: largest battery step per adjustment"),
    ("u_pitch_ap_steady", "rad", 0.0175, 4,
     "pitch servo: adjust only when the pitch changed less than this over the last cycle (the pitch "
     "lags the pump; correcting a swinging pitch overshoots)"),
    ("u_iridium_call_secs", "sec", 0.0, 4,
     "simstack: how long the Iridium session after a surfacing's GPS fix keeps the glider at the surface "
     "before the surface behaviour's end_action (0: no call; a real call takes minutes and depends on the data)"),
    ("u_pitch_surface_battpos", "in", 1.21, 4,
     "battery position at the surface (forward: nose down lifts the antenna); comet's logs show 1.21"),
    # --- factory settings (the vehicle; the runner fills them from the driver's preset) --
    ("f_fin_safety_max", "rad", 0.4712, 4, "largest fin command (27 deg)"),
    ("f_battpos_safety_max", "in", 1.25, 4, "battery forward limit"),
    ("f_battpos_safety_min", "in", -1.25, 4, "battery aft limit"),
    ("f_ballast_pumped_safety_max", "cc", 233.0, 4, "pump limit either side of neutral (comet: +-233)"),
    ("f_max_working_depth", "m", -1.0, 4,
     "the glider's depth rating: abend's overdepth is clipped to it (< 0: none set)"),
    # --- computed ----------------------------------------------------------
    ("x_dr_state", "enum", 0.0, 1, "dead-reckoning state, see DR_STATES"),
    ("x_behavior", "str", "", 0, "name of the behaviour that commands heading/pitch/pump (top of the stack)"),
    ("x_wpt_index", "nodim", -1.0, 2, "index of the active waypoint in its goto_list"),
    ("x_hit_a_waypoint", "bool", 0.0, 1, "set for one cycle when a waypoint is reached"),
    ("x_inflecting", "bool", 0.0, 1, "the yo is between dive and climb"),
    ("x_cycle_time", "sec", 4.0, 4, "length of the last cycle"),
    ("x_cycle_overrun_in_ms", "msec", 0.0, 4, "how much the cycle ran over u_cycle_time"),
    ("x_mission_status", "enum", 0.0, 1, "0 running, 1 done, 2 aborted"),
    # --- accepted mission settings that change nothing in the simulation ----
    ("u_dbd_sensor_list_xmit_control", "enum", 0.0, 1, "telemetry: how sensor lists are sent (no effect here)"),
    ("u_sci_dbd_sensor_list_xmit_control", "enum", 0.0, 1, "telemetry (no effect here)"),
    ("c_ctd41cp_num_fields_to_send", "nodim", 0.0, 1, "science CTD output fields (no effect here)"),
    ("c_science_all_on_enabled", "bool", 1.0, 1, "science master switch (no effect here)"),
    ("c_science_all_on", "sec", 0.0, 4, "science sampling of all sensors (no effect here)"),
    ("c_profile_on", "sec", 0.0, 4, "science CTD sampling (sensors_in/sample set it; no effect here)"),
    ("c_att_time", "sec", 0.0, 4, "attitude sampling (sensors_in; the simulator samples every cycle)"),
    ("c_pressure_time", "sec", 0.0, 4, "pressure sampling (sensors_in; every cycle here)"),
    ("c_alt_time", "sec", 0.0, 4, "altimeter sampling (sensors_in; every cycle here)"),
    ("u_battery_time", "sec", 0.0, 4, "battery sampling (sensors_in; no effect here)"),
    ("u_vacuum_time", "sec", 0.0, 4, "vacuum sampling (sensors_in; no effect here)"),
)

#: name -> SensorDef, in table order.
SENSORS: Mapping[str, SensorDef] = MappingProxyType(
    {n: SensorDef(n, u, d, b, doc) for n, u, d, b, doc in _TABLE}
)

def settable(name: str) -> bool:
    """True if a mission may set ``name`` with a ``sensor:`` line (u_, c_, f_, and x_ never)."""
    s = SENSORS.get(name)
    return s is not None and name[:2] in ("u_", "c_", "f_")
