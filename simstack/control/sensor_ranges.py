"""The physical range of every sensor a mission or ``--set`` may set, checked before the first cycle.

Why: the sensor table (:mod:`simstack.control.sensors`, and every sensor a real glider knows,
:mod:`simstack.control.vocabulary`) gives names and units but no ranges, so ``--set
u_angle_of_attack=1e308`` flew (dead reckoning then divides by tan(1e308)). The settings
simstack models have a range of their own here, with the reason; every other sensor gets a
plausibility bound for its unit (a switch is 0 or 1, an angle within a full turn, a distance
within half the Earth's circumference, ...), and a sensor whose unit has no bound of its own the
general one: finite and within 1e12 (the largest real settings are Iridium phone numbers, ~1e11).

One check, :func:`setting_refusal`, serves the flight software's settings
(:func:`simstack.control.flight_settings.settings_from_overrides`, at the first cycle), and
``simstack run`` and the service before any work (:func:`check_settings`), so all three refuse the
same values in the same words.
"""

from __future__ import annotations

import math
from types import MappingProxyType
from typing import Any, Iterable, Mapping

from simstack.control.behavior_args import unit_family
from simstack.control.vocabulary import sensor_vocabulary
from simstack.errors import UserError
from simstack.limits import CYCLE_S, VEHICLE_SPEED_MPS, WATER_DEPTH_M, Limit

__all__ = ["SENSOR_LIMITS", "UNIT_BOUNDS", "GENERAL_BOUND", "sensor_limit", "setting_refusal", "check_settings"]

_PI = math.pi


def _s(name: str, lo: float, hi: float, unit: str, why: str) -> tuple[str, Limit]:
    return name, Limit(name, lo, hi, unit, why=why)


#: The settings simstack models (the u_/f_ sensors of its table, the shoebox simulator's s_ ones): name -> range.
SENSOR_LIMITS: Mapping[str, Limit] = MappingProxyType(dict([
    ("u_cycle_time", CYCLE_S),
    _s("u_use_current_correction", 0, 2, "nodim", "0 off; 1 on (2: newer firmware's algorithm, flown as 1)"),
    _s("u_reqd_depth_at_surface", 0.0, 100.0, "m", "the glider counts as surfaced above it; real missions use 2-5 m"),
    _s("u_dive_depth_underwater", 0.0, 100.0, "m", "just below the surface; simstack's default is 4 m"),
    _s("u_min_pitch_for_speed", 0.0, _PI / 2, "rad", "a pitch magnitude"),
    ("u_max_dr_speed", Limit("u_max_dr_speed", VEHICLE_SPEED_MPS.lo, VEHICLE_SPEED_MPS.hi, "m/s",
                             why=VEHICLE_SPEED_MPS.why)),
    _s("u_angle_of_attack", -0.5, 0.5, "rad", "a glider flies at 2-5 deg (comet 0.042-0.050 rad); dead reckoning's "
       "tan(|pitch| + |aoa|) breaks toward 90 deg"),
    _s("u_avg_speed_alpha", 0.0, 1.0, "nodim", "the weight of a new m_speed in a running mean"),
    _s("u_hd_fin_ap_gain", 0.0, 100.0, "1/rad", "fin per heading error; real gliders use ~1"),
    _s("u_hd_fin_ap_igain", 0.0, 100.0, "1/rad-sec", "fin per integrated heading error; real gliders use ~0.03"),
    _s("u_hd_fin_ap_dgain", 0.0, 100.0, "sec/rad", "fin per heading rate"),
    _s("u_hd_fin_ap_inflection_holdoff", -1.0, 3600.0, "sec", "seconds with the integrator frozen after an inflection"),
    _s("u_heading_deadband", 0.0, _PI, "rad", "a heading error"),
    _s("u_pitch_ap_gain", -100.0, 100.0, "in/rad", "battery inches per pitch error; real gliders use ~-1"),
    _s("u_pitch_ap_deadband", 0.0, _PI / 2, "rad", "a pitch error"),
    _s("u_pitch_max_delta_battpos", 0.0, 5.0, "in", "a Slocum's battery travels about +-1.5 in"),
    _s("u_pitch_ap_steady", 0.0, _PI / 2, "rad", "a change of pitch over one cycle"),
    _s("u_iridium_call_secs", 0.0, 86_400.0, "sec", "a day at the surface at most"),
    _s("u_pitch_surface_battpos", -5.0, 5.0, "in", "a Slocum's battery travels about +-1.5 in"),
    _s("f_fin_safety_max", 0.0, _PI / 2, "rad", "a fin deflection (comet: 0.47 rad)"),
    _s("f_battpos_safety_max", -5.0, 5.0, "in", "a Slocum's battery travels about +-1.5 in"),
    _s("f_battpos_safety_min", -5.0, 5.0, "in", "a Slocum's battery travels about +-1.5 in"),
    _s("f_ballast_pumped_safety_max", 0.0, 2000.0, "cc", "a Slocum's deep pump moves ~1000 cc"),
    _s("f_max_working_depth", -1.0, 11_000.0, "m", "< 0: none set; the deepest ocean is ~11 km"),
    _s("s_ini_lat", -9000.0, 9000.0, "deg", "degrees or DDMM.mmm"),
    _s("s_ini_lon", -18000.0, 18000.0, "deg", "degrees or DDMM.mmm"),
    ("s_water_depth_avg", Limit("s_water_depth_avg", WATER_DEPTH_M.lo, WATER_DEPTH_M.hi, "m", why=WATER_DEPTH_M.why)),
    _s("s_water_depth_delta", -11_000.0, 11_000.0, "m", "the bathymetry's amplitude; the deepest ocean is ~11 km"),
    _s("s_water_depth_wavelength", 1.0, 2.0e7, "m", "half the Earth's circumference at most"),
    _s("s_water_speed", -10.0, 10.0, "m/s", "the strongest ocean currents are ~3 m/s"),
    _s("s_water_direction", -2 * _PI, 2 * _PI, "rad", "a compass direction within a full turn"),
]))

#: A plausibility bound per unit (a spelling of the unit's family, :func:`unit_family`): (lo, hi, why).
UNIT_BOUNDS: Mapping[str, tuple[float, float, str]] = MappingProxyType({
    "bool": (0.0, 1.0, "a switch: 0 or 1"),
    "rad": (-2 * _PI, 2 * _PI, "an angle within a full turn"),
    "deg": (-360.0, 360.0, "an angle within a full turn"),
    "m": (-2.0e7, 2.0e7, "half the Earth's circumference at most"),
    "km": (-2.0e4, 2.0e4, "half the Earth's circumference at most"),
    "m/s": (-10.0, 10.0, "faster than any glider or ocean current"),
    "s": (-1.0e9, 1.0e9, "30 years at most"),
    "msec": (-1.0e12, 1.0e12, "30 years at most"),
    "timestamp": (-1.0, 1.0e10, "seconds since 1970, before the year 2286"),
    "%": (-100.0, 100.0, "a percentage"),
    "cc": (-2000.0, 2000.0, "a Slocum's deep pump moves ~1000 cc"),
    "in": (-20.0, 20.0, "a Slocum's battery travels about +-1.5 in"),
    "volts": (-100.0, 100.0, "a glider's pack gives 10-30 V"),
    "bar": (-10.0, 2000.0, "the deepest ocean is ~1100 bar"),
    "lat": (-9000.0, 9000.0, "DDMM.mmm"),
    "lon": (-18000.0, 18000.0, "DDMM.mmm"),
})

#: Any other unit (nodim, enum, int, digits, ...): finite and within +-1e12.
GENERAL_BOUND = (-1.0e12, 1.0e12, "no glider setting is larger (Iridium phone numbers are ~1e11)")


def _unit_bound(unit: str) -> tuple[float, float, str] | None:
    """The bound of ``unit`` or of a spelling of its family; None for plain numbers and ``X`` ("depends")."""
    u = unit.lower()
    if u in UNIT_BOUNDS:  # 'bool' only as written: its family is the plain numbers' (nodim, enum, int)
        return UNIT_BOUNDS[u]
    if u == "x":  # the unit of another setting: any of rad, in, cc, nodim
        return None
    return next((UNIT_BOUNDS[k] for k in UNIT_BOUNDS if k != "bool" and k in unit_family(u)), None)


def sensor_limit(name: str) -> Limit:
    """The range of sensor ``name`` (any case): its own, else its unit's plausibility bound, else the general one.

    A sensor real gliders log in several units (``timestamp|sec``) takes the loosest of their bounds.
    """
    low = name.lower()
    if low in SENSOR_LIMITS:
        return SENSOR_LIMITS[low]
    voc = sensor_vocabulary()
    units = voc[low].units if low in voc else ()
    bounds = [b for b in (_unit_bound(u) for u in units) if b is not None]
    if not bounds:
        lo, hi, why = GENERAL_BOUND
        return Limit(low, lo, hi, units[0] if units else "", why=f"plausibility bound: {why}")
    lo, hi = min(b[0] for b in bounds), max(b[1] for b in bounds)
    why = next(b[2] for b in bounds if b[0] == lo)
    return Limit(low, lo, hi, "|".join(units), why=f"plausibility bound for a sensor in {units[0]}: {why}")


def setting_refusal(name: str, value: object, where: str) -> str | None:
    """None if ``value`` is within sensor ``name``'s range, else '<where>: expected <name> >= lo and <= hi
    <unit> (<why>), got <value>'. ``where``: ``FILE:LINE: sensor NAME`` or ``--set NAME=VALUE``."""
    msg = sensor_limit(name).expected(value)
    return None if msg is None else f"{where}: {msg}"


def check_settings(settings: Iterable[tuple[str, float, str]] = (), mission: Any = None) -> None:
    """``--set`` settings (name, value, where) and every ``sensor:`` line of ``mission`` within their
    sensors' ranges; UserError naming the first that is not (``FILE:LINE: sensor NAME: expected ...``)."""
    lines = [(s.name, s.value, f"{s.file}:{s.line}: sensor {s.name}")
             for s in getattr(mission, "sensors", {}).values()] if mission is not None else []
    for name, v, where in [*settings, *lines]:
        refused = setting_refusal(name, v, where)
        if refused:
            raise UserError(refused)
