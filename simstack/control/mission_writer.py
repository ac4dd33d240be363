"""Wrap a guidance DR waypoint list or timed heading list into a Slocum mission.

The paper (section II) flies its lists with the current correction off and no
GPS update until the goal, diving between the commanded climb-to and dive-to
depths ([5, 100] m). The missions written here do exactly that, in Teledyne
syntax a pilot can read and that :func:`simstack.control.mission_file.load_mission`
parses back:

1. ``abend`` -- safety aborts (``overtime`` optional);
2. ``surface`` with ``start_when 3`` (heading idle): nothing commands heading
   any more once the list is done, so the glider surfaces there and quits
   (``end_action 0``). There is no periodic or no-comms surfacing, so the
   glider stays down for the whole list;
3. ``goto_list`` (the DR waypoints, ``num_legs_to_run -2``: once through,
   ``initial_wpt 0``, reached within ``list_when_wpt_dist``) -- or
   ``heading_list``, simstack's timed heading list (**not in Teledyne's
   firmware**: rows ``t_s heading_deg``, seconds since mission start and
   compass degrees, each heading held until the next row's time, the last one
   until ``end_secs``);
4. ``yo`` between ``c_target_depth`` = climb-to and ``d_target_depth`` = dive-to,
   forever (``num_half_cycles_to_do -1``), servo pitch;
5. ``prepare_to_dive`` and ``sensors_in``;

and ``sensor: u_use_current_correction(nodim) 0``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike

from simstack.control.behavior_args import ma_file_name
from simstack.geo import DDMM_DECIMALS, LocalFrame, format_ddmm  # noqa: F401 (DDMM_DECIMALS re-exported)

__all__ = ["dr_list_mission", "heading_list_mission", "write_mission", "format_ddmm"]

_NAME_RE = re.compile(r"^[A-Za-z0-9_\-]{1,64}$")

def _check_name(name: str) -> str:
    if not _NAME_RE.match(name):
        raise ValueError(f"mission name must be letters, digits, _ or - (no path), got {name!r}")
    return name


def _check_depths(climb_to_m: float, dive_to_m: float) -> None:
    if not (math.isfinite(climb_to_m) and math.isfinite(dive_to_m)):
        raise ValueError("climb_to_m and dive_to_m must be finite")
    if not 0.0 <= climb_to_m < dive_to_m:
        raise ValueError(f"need 0 <= climb_to_m < dive_to_m, got climb_to {climb_to_m} m, dive_to {dive_to_m} m")


def _num(v: float) -> str:
    return f"{float(v):.10g}"


def _behavior(name: str, args: list[tuple[str, str, float, str]]) -> str:
    lines = [f"behavior: {name}"]
    for aname, unit, value, comment in args:
        text = f"    b_arg: {aname}({unit})"
        text = f"{text:<44} {_num(value):>10}"
        lines.append(f"{text}   # {comment}" if comment else text)
    return "\n".join(lines) + "\n"


def _ma(behavior: str, args: list[tuple[str, str, float, str]], block: str, rows: list[str],
        header: str) -> str:
    out = [f"behavior_name={behavior}", *(f"# {h}" for h in header.splitlines()), "<start:b_arg>"]
    for aname, unit, value, comment in args:
        text = f"    b_arg: {aname}({unit}) {_num(value)}"
        out.append(f"{text:<48} # {comment}" if comment else text)
    out += ["<end:b_arg>", f"<start:{block}>", *rows, f"<end:{block}>"]
    return "\n".join(out) + "\n"


def _mission(name: str, kind: str, list_behavior: str, file_number: int, *, climb_to_m: float,
             dive_to_m: float, pitch_deg: float, d_target_altitude_m: float, overtime_s: float,
             prepare_to_dive_wait_s: float, header: str) -> str:
    pitch = math.radians(pitch_deg)
    if not 0.0 < pitch_deg < 60.0:
        raise ValueError(f"pitch_deg must be in (0, 60), got {pitch_deg}")
    parts = [
        f"# {name}.mi -- {kind}, written by simstack\n"
        + "".join(f"# {h}\n" for h in header.splitlines())
        + "#\n# Settings of Eichhorn, Woithe & Kremer (guidance modes): current correction off,\n"
        "# no surfacing until the list is done (surface on heading idle, then quit).\n",
        "sensor: u_use_current_correction(nodim) 0   # dead reckoning assumes no current\n",
        _behavior("abend", [
            ("overtime", "s", overtime_s, "< 0 disables"),
            ("samedepth_for", "s", 600, "abort if stuck at one depth"),
            ("samedepth_for_sample_time", "s", 30, ""),
            ("max_wpt_distance", "m", -1, "< 0 disables"),
        ]),
        "# The list behaviour below completes when done; then nothing commands heading.\n"
        + _behavior("surface", [
            ("start_when", "enum", 3, "3 heading idle: when the list is done"),
            ("end_action", "enum", 0, "0 quit the mission"),
            ("gps_wait_time", "s", 300, "how long to wait for gps"),
            ("keystroke_wait_time", "sec", 300, ""),
            ("c_use_bpump", "enum", 2, ""),
            ("c_bpump_value", "X", 1000, "cc, full up"),
            ("c_use_pitch", "enum", 3, "servo on pitch"),
            ("c_pitch_value", "X", round(pitch, 4), f"{pitch_deg:g} deg"),
        ]),
        _behavior(list_behavior, [
            ("args_from_file", "enum", file_number, f"read from mafiles/{ma_file_name(list_behavior, file_number)}"),
        ]),
        _behavior("yo", [
            ("start_when", "enum", 2, "pitch idle"),
            ("num_half_cycles_to_do", "nodim", -1, "never finishes"),
            ("d_target_depth", "m", dive_to_m, "dive-to depth"),
            ("d_target_altitude", "m", d_target_altitude_m, "<= 0 disables"),
            ("d_use_bpump", "enum", 2, ""),
            ("d_bpump_value", "X", -1000, "cc, full down (clipped)"),
            ("d_use_pitch", "enum", 3, "servo on pitch"),
            ("d_pitch_value", "X", round(-pitch, 4), f"-{pitch_deg:g} deg"),
            ("c_target_depth", "m", climb_to_m, "climb-to depth"),
            ("c_target_altitude", "m", -1, ""),
            ("c_use_bpump", "enum", 2, ""),
            ("c_bpump_value", "X", 1000, "cc, full up (clipped)"),
            ("c_use_pitch", "enum", 3, "servo on pitch"),
            ("c_pitch_value", "X", round(pitch, 4), f"{pitch_deg:g} deg"),
            ("end_action", "enum", 2, "resume"),
        ]),
        _behavior("prepare_to_dive", [
            ("start_when", "enum", 0, "immediately"),
            ("wait_time", "s", prepare_to_dive_wait_s, "how long to wait for gps"),
        ]),
        _behavior("sensors_in", [
            ("c_att_time", "sec", 0, "as fast as possible"),
            ("c_pressure_time", "sec", 0, "as fast as possible"),
            ("c_alt_time", "sec", 0 if d_target_altitude_m > 0 else -1, "altimeter"),
            ("u_battery_time", "sec", 60, ""),
            ("u_vacuum_time", "sec", 60, ""),
        ]),
    ]
    return "\n".join(parts)


def dr_list_mission(
    waypoints: ArrayLike,
    frame: LocalFrame | None = None,
    *,
    name: str = "drlist",
    list_when_wpt_dist_m: float = 10.0,
    dive_to_m: float = 100.0,
    climb_to_m: float = 5.0,
    pitch_deg: float = 26.0,
    d_target_altitude_m: float = -1.0,
    overtime_s: float = -1.0,
    prepare_to_dive_wait_s: float = 300.0,
    file_number: int = 10,
    header: str = "",
) -> tuple[str, dict[str, str]]:
    """A mission flying a DR waypoint list: returns (.mi text, {.ma name: text}).

    ``waypoints`` is (N, 2): with ``frame`` None, (lon, lat) in signed
    DDMM.mmm as on the glider; with a :class:`~simstack.geo.LocalFrame`,
    local (x east, y north) in metres, converted through the frame. The
    glider's start position is not a waypoint: pass the DR waypoints to reach.
    """
    _check_name(name)
    _check_depths(climb_to_m, dive_to_m)
    if not (math.isfinite(list_when_wpt_dist_m) and list_when_wpt_dist_m > 0):
        raise ValueError(f"list_when_wpt_dist_m must be > 0 m, got {list_when_wpt_dist_m}")
    w = np.asarray(waypoints, dtype=float)
    if w.ndim != 2 or w.shape[1] != 2 or len(w) == 0:
        raise ValueError(f"waypoints must be (N >= 1, 2), got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError("waypoints contain NaN or infinite values")
    if frame is not None:
        lat, lon = frame.to_latlon(w[:, 0], w[:, 1])
        rows = [f"{format_ddmm(lo)} {format_ddmm(la)}" for lo, la in zip(np.ravel(lon), np.ravel(lat))]
        note = f"waypoints from local x/y (m) about lat {frame.lat0_deg:g}, lon {frame.lon0_deg:g}"
    else:
        from simstack.geo import ddmm_to_deg

        try:
            deg = ddmm_to_deg(w)
        except ValueError as e:
            raise ValueError(f"waypoints: {e}") from None
        if np.any(np.abs(deg[:, 0]) > 180) or np.any(np.abs(deg[:, 1]) > 90):
            raise ValueError("waypoints must be (lon, lat) DDMM.mmm within +-180 / +-90 degrees")
        rows = [f"{format_ddmm(lo)} {format_ddmm(la)}" for lo, la in deg]
        note = "waypoints given as lon/lat DDMM.mmm"
    ma_name = ma_file_name("goto_list", file_number)
    ma = _ma("goto_list", [
        ("start_when", "enum", 0, "immediately"),
        ("num_legs_to_run", "nodim", -2, "traverse the list once"),
        ("initial_wpt", "enum", 0, "start with the first waypoint"),
        ("list_stop_when", "enum", 7, "reached within list_when_wpt_dist"),
        ("list_when_wpt_dist", "m", list_when_wpt_dist_m, ""),
        ("end_action", "enum", 0, "done after the last waypoint"),
        ("num_waypoints", "nodim", len(rows), ""),
    ], "waypoints", rows, f"DR waypoint list for {name}.mi, written by simstack\n{note}\nLONGITUDE LATITUDE (DDMM.mmmm)")
    mi = _mission(name, "DR waypoint list", "goto_list", file_number, climb_to_m=climb_to_m,
                  dive_to_m=dive_to_m, pitch_deg=pitch_deg, d_target_altitude_m=d_target_altitude_m,
                  overtime_s=overtime_s, prepare_to_dive_wait_s=prepare_to_dive_wait_s, header=header)
    return mi, {ma_name: ma}


def heading_list_mission(
    t_s: ArrayLike,
    headings_deg: ArrayLike,
    end_s: float,
    *,
    name: str = "hdglist",
    dive_to_m: float = 100.0,
    climb_to_m: float = 5.0,
    pitch_deg: float = 26.0,
    d_target_altitude_m: float = -1.0,
    overtime_s: float = -1.0,
    prepare_to_dive_wait_s: float = 300.0,
    file_number: int = 10,
    header: str = "",
) -> tuple[str, dict[str, str]]:
    """A mission flying a timed heading list: returns (.mi text, {.ma name: text}).

    ``t_s`` (s since mission start, >= 0, strictly increasing) and
    ``headings_deg`` (compass: 0 = north, clockwise) of the same length;
    heading i is held from ``t_s[i]`` to ``t_s[i+1]``, the last until
    ``end_s``; then the behaviour completes and the glider surfaces.
    Times are written to the millisecond, headings to 1e-4 degree.
    """
    _check_name(name)
    _check_depths(climb_to_m, dive_to_m)
    t = np.asarray(t_s, dtype=float).reshape(-1)
    h = np.asarray(headings_deg, dtype=float).reshape(-1)
    if len(t) == 0 or len(t) != len(h):
        raise ValueError(f"need as many times as headings (>= 1), got {len(t)} and {len(h)}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(h)) and math.isfinite(end_s)):
        raise ValueError("heading list times, headings and end_s must be finite")
    tr = np.round(t, 3)
    edges = np.append(tr, round(float(end_s), 3))
    if tr[0] < 0 or np.any(np.diff(edges) <= 0):
        raise ValueError("heading list times must be >= 0 and increase strictly (to the ms), "
                         "with end_s after the last time")
    hr = np.mod(np.round(np.mod(h, 360.0), 4), 360.0)
    rows = [f"{ti:.3f} {hi:.4f}" for ti, hi in zip(tr, hr)]
    ma_name = ma_file_name("heading_list", file_number)
    ma = _ma("heading_list", [
        ("start_when", "enum", 0, "immediately"),
        ("time_base", "enum", 0, "t_s counts from mission start"),
        ("end_secs", "s", edges[-1], "the last heading ends here; then heading idle"),
        ("num_headings", "nodim", len(rows), ""),
    ], "headings", rows,
        f"timed heading list for {name}.mi, written by simstack\n"
        "heading_list is a simstack extension, not a Teledyne behaviour\n"
        "T_S (s since mission start)  HEADING (deg, 0 = north, clockwise)")
    mi = _mission(name, "timed heading list (simstack extension heading_list)", "heading_list",
                  file_number, climb_to_m=climb_to_m, dive_to_m=dive_to_m, pitch_deg=pitch_deg,
                  d_target_altitude_m=d_target_altitude_m, overtime_s=overtime_s,
                  prepare_to_dive_wait_s=prepare_to_dive_wait_s, header=header)
    return mi, {ma_name: ma}


def write_mission(directory: str | Path, name: str, mi_text: str, mafiles: Mapping[str, str],
                  *, overwrite: bool = False) -> Path:
    """Write ``directory/missions/NAME.mi`` and ``directory/mafiles/*.ma``; return the .mi path.

    Refuses to replace existing files unless ``overwrite``; file names must be
    plain (no directories), as on the glider.
    """
    _check_name(name)
    d = Path(directory)
    targets = {d / "missions" / f"{name}.mi": mi_text}
    for fname, text in mafiles.items():
        if not re.match(r"^[a-z0-9_]{1,8}\.ma$", fname):
            raise ValueError(f"a .ma file name must be 8.3 lower case like goto_l10.ma, got {fname!r}")
        targets[d / "mafiles" / fname] = text
    if not overwrite:
        existing = [str(p) for p in targets if p.exists()]
        if existing:
            raise FileExistsError(f"would overwrite {', '.join(existing)} (pass overwrite=True)")
    for p, text in targets.items():
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text, encoding="utf-8")
    return d / "missions" / f"{name}.mi"
