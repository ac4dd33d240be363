"""A DR list as a Slocum ``goto_list`` behaviour file (``.ma``), the file a pilot sends the glider."""

from __future__ import annotations

import math

import numpy as np

from simstack.geo import LocalFrame, format_ddmm
from simstack.guidance.common import GuidanceError
from simstack.guidance.lists import DRList

__all__ = ["default_wpt_dist_m", "goto_list_ma"]


def default_wpt_dist_m(xy_dr: np.ndarray) -> float:
    """list_when_wpt_dist: 1 % of the shortest DR leg, clamped to [10, 500] m.

    The glider switches to the next waypoint when its DR position comes
    within this radius, i.e. ``d / v_dr`` early; 1 % of a leg keeps that
    below 1 % of the leg time, while 10 m stays well above the DR's
    resolution per ~4 s cycle (v_dr * 4 s ~ 1.4 m) so the glider does not
    circle a waypoint it keeps missing.
    """
    legs = np.hypot(*np.diff(np.asarray(xy_dr, dtype=float), axis=0).T)
    return float(min(500.0, max(10.0, round(0.01 * float(np.min(legs))))))


def goto_list_ma(dr: DRList, origin: LocalFrame | None = None, list_when_wpt_dist_m: float | None = None) -> str:
    """The DR list as a Slocum ``goto_list`` behaviour file (``.ma``).

    Waypoints are the DR waypoints after the start (the glider dives at the
    start), as ``lon lat`` in signed DDDMM.mmmm about ``origin`` (lat/lon of
    the LMC origin). num_legs_to_run = number of legs, initial_wpt 0,
    list_stop_when 7 (BAW_WHEN_WPT_DIST: a waypoint is reached within
    list_when_wpt_dist; after the last one the behaviour is done).
    """
    origin = origin or dr.origin
    if origin is None:
        raise GuidanceError("a .ma file needs the lat/lon of the local origin (--origin LAT,LON)")
    wd = default_wpt_dist_m(dr.xy_dr) if list_when_wpt_dist_m is None else float(list_when_wpt_dist_m)
    if not (math.isfinite(wd) and wd > 0):
        raise GuidanceError(f"list_when_wpt_dist must be a positive distance in m, got {list_when_wpt_dist_m!r}")
    lat, lon = origin.to_latlon(dr.xy_dr[:, 0], dr.xy_dr[:, 1])
    lat_dm = [format_ddmm(v) for v in np.atleast_1d(lat)]
    lon_dm = [format_ddmm(v) for v in np.atleast_1d(lon)]
    n = dr.n_legs
    lines = [
        "behavior_name=goto_list",
        "# simstack dr-list: dead-reckoning waypoint list (Eichhorn, Woithe & Kremer, Table I)",
        f"# method {dr.method or '?'}; DR speed {dr.v_dr_mps} m/s"
        + (f", simulation speed {dr.v_sim_mps} m/s" if dr.v_sim_mps is not None else ""),
        f"# LMC origin lat {origin.lat0_deg} lon {origin.lon0_deg} (decimal degrees)",
        f"# start (dive here, current correction off): lon {lon_dm[0]} lat {lat_dm[0]}",
        f"# planned leg switch times since start (s): {' '.join(f'{t:.0f}' for t in dr.t_s[1:])}",
        "<start:b_arg>",
        "\tb_arg: start_when(enum) 0          # BAW_IMMEDIATELY",
        f"\tb_arg: num_waypoints(nodim) {n}",
        f"\tb_arg: num_legs_to_run(nodim) {n}",
        "\tb_arg: initial_wpt(enum) 0         # first waypoint in the list",
        "\tb_arg: list_stop_when(enum) 7      # BAW_WHEN_WPT_DIST: reached within list_when_wpt_dist",
        f"\tb_arg: list_when_wpt_dist(m) {wd:g}",
        "<end:b_arg>",
        "<start:waypoints>",
    ]
    for i in range(1, n + 1):
        lines.append(f"{lon_dm[i]} {lat_dm[i]}")
    lines.append("<end:waypoints>")
    return "\n".join(lines) + "\n"
