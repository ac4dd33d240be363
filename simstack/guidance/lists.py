"""DR waypoint lists (Table I) and timed heading lists (section II), and their files.

``create_dr_list`` is CREATE-DEAD-RECKONING-WAYPOINT-LIST of Table I. From the
start waypoint and start time of a ``simstack.path.PlannedPath`` it walks the
path element by element:

1. CALC-TRAVELTIME from the *simulated* position (not the planned waypoint)
   to the next planned waypoint: ``simstack.planner.traveltime.element_travel_time``
   at the simulation speed with ``n_segments`` dives;
2. DETECT-HEADING by CALC, SIM or OPT (``simstack.guidance.headings``);
3. the next DR waypoint ``WP_DR[i] = WP_DR[i-1] + (cos phi, sin phi) t_travel v_dr``
   with the *DR* speed -- the glider's dead reckoning (current correction
   off) believes it makes v_dr through still water, so it reaches the DR
   waypoint exactly when the plan says it should switch legs;
4. CALC-DESTINATION at the simulation speed gives where the vehicle really
   is then; that is the start of the next element.

The same run also yields the timed heading list: hold ``phi_i`` from the
element's start time.

Files (UTF-8 text; ``#`` lines before the header are ``# key: value`` metadata)
-------------------------------------------------------------------------------

DR waypoint list, CSV::

    # simstack dr list v1
    # start_time_s: 205459.2      field time (s) of the mission start (first row)
    # v_dr_mps: 0.342             DR speed the list was built with (eq 3 needs it)
    # v_sim_mps: 0.382            simulation speed (information)
    # origin: 36.0,-70.0          LMC origin lat,lon in decimal degrees (optional)
    # method: OPT                 (information; any further keys are kept as meta)
    x_m,y_m,t_s,heading_deg,climb_to_m,dive_to_m
    0.0,0.0,0.0,,,
    13074.2,-10411.9,45012.5,128.53,2.52,102.48
    ...

``x_m, y_m``: DR waypoint in local mission coordinates (m east, m north; the
first row is the start). ``t_s``: planned time since start at which the DR
position reaches the row. ``heading_deg``: compass heading (0 = north,
clockwise) of the leg that ends at the row. ``climb_to_m, dive_to_m``: dive
band of that leg. The first row has the last three empty.

Timed heading list, CSV::

    # simstack heading list v1
    # start_time_s: 205459.2      field time (s) of t_s = 0
    # end_t_s: 212473.6           when the last heading ends (s since start)
    # start_x_m: 0.0              start position in LMC (m)
    # start_y_m: 0.0
    # origin: 36.0,-70.0          optional
    t_s,heading_deg,climb_to_m,dive_to_m
    0.0,128.53,2.52,102.48
    45012.5,131.07,2.52,102.48
    ...

Row i: from ``t_s`` (seconds since mission start) on, hold the compass heading
``heading_deg`` (deg, 0 = north, clockwise) until the next row's ``t_s`` (the
last one until ``end_t_s``). ``climb_to_m, dive_to_m`` are optional columns.

For a glider, ``simstack.guidance.goto_ma`` writes the DR list as a Slocum
``goto_list`` behaviour file (``.ma``): the DR waypoints after the start as
``lon lat`` in signed DDDMM.mmmm about a lat/lon origin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field as dc_field
from pathlib import Path as FsPath

import numpy as np

from simstack.geo import LocalFrame
from simstack.guidance.common import (
    GuidanceError,
    check_depth_band,
    compass_deg_to_math,
    math_to_compass_deg,
)
from simstack.guidance.headings import (
    N_SEGMENTS,
    XTOL_RAD,
    HeadingResult,
    PathElement,
    detect_heading,
)
from simstack.guidance.simple_sim import DEFAULT_STEP_CONTROL, StepControl, calc_destination
from simstack.path import PlannedPath
from simstack.errors import UserError
from simstack.limits import POSITION_M, VEHICLE_SPEED_MPS, check_heading
from simstack.textio import TextFileError, read_commented_csv, read_lines
from simstack.planner.traveltime import element_travel_time
from simstack.tactics import Tactics

DR_HEADER = ["x_m", "y_m", "t_s", "heading_deg", "climb_to_m", "dive_to_m"]
HL_HEADER_MIN = ["t_s", "heading_deg"]
HL_HEADER = HL_HEADER_MIN + ["climb_to_m", "dive_to_m"]


class DRListFailed(GuidanceError):
    """The list cannot be built: the vehicle cannot hold a path element (paper: CALC for SP1)."""


@dataclass
class HeadingList:
    """A timed heading list: hold ``headings_rad[i]`` (math angle) from ``t_s[i]`` (s since start).

    The last heading is held until ``end_t_s``. ``start_xy`` is where the
    vehicle starts (LMC, m), ``start_time_s`` the field time of ``t_s = 0``.
    """

    t_s: np.ndarray
    headings_rad: np.ndarray
    end_t_s: float
    start_xy: np.ndarray
    start_time_s: float
    climb_to_m: np.ndarray | None = None
    dive_to_m: np.ndarray | None = None
    origin: LocalFrame | None = None
    meta: dict = dc_field(default_factory=dict)

    @property
    def durations_s(self) -> np.ndarray:
        return np.diff(np.append(self.t_s, self.end_t_s))

    @property
    def headings_deg(self) -> np.ndarray:
        """Compass headings (deg, 0 = north, clockwise), as the glider's c_heading wants them."""
        return np.atleast_1d(math_to_compass_deg(np.asarray(self.headings_rad, dtype=float)))

    def to_csv(self) -> str:
        lines = ["# simstack heading list v1", f"# start_time_s: {float(self.start_time_s)!r}",
                 f"# end_t_s: {float(self.end_t_s)!r}",
                 f"# start_x_m: {float(self.start_xy[0])!r}", f"# start_y_m: {float(self.start_xy[1])!r}"]
        if self.origin is not None:
            lines.append(f"# origin: {float(self.origin.lat0_deg)!r},{float(self.origin.lon0_deg)!r}")
        for k, v in self.meta.items():
            lines.append(f"# {k}: {v}")
        has_z = self.climb_to_m is not None and self.dive_to_m is not None
        lines.append(",".join(HL_HEADER if has_z else HL_HEADER_MIN))
        hd = math_to_compass_deg(np.asarray(self.headings_rad))
        for i, t in enumerate(self.t_s):
            row = f"{float(t)!r},{float(np.atleast_1d(hd)[i]):.9f}"
            if has_z:
                row += f",{float(self.climb_to_m[i])!r},{float(self.dive_to_m[i])!r}"
            lines.append(row)
        return "\n".join(lines) + "\n"

    def write(self, path: str | FsPath) -> None:
        FsPath(path).write_text(self.to_csv(), encoding="utf-8")


@dataclass
class DRList:
    """A DR waypoint list, scipy-style: the list plus how it was made.

    ``xy_dr`` (N, 2) DR waypoints (row 0 = start), ``t_s`` (N,) planned time
    since start at each, ``headings_rad`` / ``t_travel_s`` / ``climb_to_m`` /
    ``dive_to_m`` (N - 1,) per leg. From ``create_dr_list`` also:
    ``sim_end_xy`` (N - 1, 2) where CALC-DESTINATION puts the vehicle at each
    switch, ``path`` the planned path, ``heading_results`` per leg, and the
    totals ``nfev`` (error-function calls) and ``current_calls``.
    """

    xy_dr: np.ndarray
    t_s: np.ndarray
    headings_rad: np.ndarray
    t_travel_s: np.ndarray
    climb_to_m: np.ndarray
    dive_to_m: np.ndarray
    start_time_s: float
    v_dr_mps: float
    v_sim_mps: float | None = None
    origin: LocalFrame | None = None
    method: str | None = None
    sim_end_xy: np.ndarray | None = None
    path: PlannedPath | None = None
    heading_results: list[HeadingResult] = dc_field(default_factory=list)
    nfev: int = 0
    current_calls: int = 0
    meta: dict = dc_field(default_factory=dict)

    @property
    def n_legs(self) -> int:
        return len(self.xy_dr) - 1

    @property
    def position_error(self) -> float:
        """Distance (m) between the planned goal and where the vehicle ends (Table IX/XII)."""
        if self.path is None or self.sim_end_xy is None:
            raise GuidanceError("position error needs the planned path (only lists made by create_dr_list have it)")
        return float(np.hypot(*(self.sim_end_xy[-1] - self.path.xy_m[-1])))

    @property
    def time_delay_s(self) -> float:
        """Simulated minus planned travel time (s); negative = earlier than planned."""
        if self.path is None:
            raise GuidanceError("time delay needs the planned path (only lists made by create_dr_list have it)")
        return float(self.t_s[-1] - self.path.travel_time_s)

    def heading_list(self) -> HeadingList:
        """The timed heading list of the same run (section II, last paragraph)."""
        return HeadingList(
            t_s=self.t_s[:-1].copy(), headings_rad=self.headings_rad.copy(), end_t_s=float(self.t_s[-1]),
            start_xy=self.xy_dr[0].copy(), start_time_s=self.start_time_s,
            climb_to_m=self.climb_to_m.copy(), dive_to_m=self.dive_to_m.copy(), origin=self.origin,
            meta={**({"v_sim_mps": self.v_sim_mps} if self.v_sim_mps is not None else {}),
                  "v_dr_mps": self.v_dr_mps, **{k: v for k, v in self.meta.items()}},
        )

    def to_csv(self) -> str:
        lines = ["# simstack dr list v1", f"# start_time_s: {float(self.start_time_s)!r}", f"# v_dr_mps: {float(self.v_dr_mps)!r}"]
        if self.v_sim_mps is not None:
            lines.append(f"# v_sim_mps: {float(self.v_sim_mps)!r}")
        if self.origin is not None:
            lines.append(f"# origin: {float(self.origin.lat0_deg)!r},{float(self.origin.lon0_deg)!r}")
        if self.method is not None:
            lines.append(f"# method: {self.method}")
        for k, v in self.meta.items():
            if k not in ("method",):
                lines.append(f"# {k}: {v}")
        lines.append(",".join(DR_HEADER))
        hd = np.atleast_1d(math_to_compass_deg(self.headings_rad))
        for i, ((x, y), t) in enumerate(zip(self.xy_dr, self.t_s)):
            if i == 0:
                lines.append(f"{float(x)!r},{float(y)!r},{float(t)!r},,,")
            else:
                lines.append(f"{float(x)!r},{float(y)!r},{float(t)!r},{hd[i - 1]:.9f},"
                             f"{float(self.climb_to_m[i - 1])!r},{float(self.dive_to_m[i - 1])!r}")
        return "\n".join(lines) + "\n"

    def write(self, path: str | FsPath) -> None:
        FsPath(path).write_text(self.to_csv(), encoding="utf-8")


# ---------------------------------------------------------------------------
# Table I
# ---------------------------------------------------------------------------

def _leg_band(path: PlannedPath, i: int, tactics: Tactics) -> tuple[float, float]:
    """Dive band of the element ending at waypoint i: the path's own, else the tactics'."""
    zc, zd = tactics.climb_to_m, tactics.dive_to_m
    if path.climb_to_m is not None and path.dive_to_m is not None:
        c, d = float(path.climb_to_m[i]), float(path.dive_to_m[i])
        if math.isfinite(c) and math.isfinite(d):
            zc, zd = c, d
    return check_depth_band(zc, zd, where=f"path element {i}")


def create_dr_list(
    field,
    path: PlannedPath,
    tactics: Tactics,
    method: str = "OPT",
    *,
    bracket: str = "brent",
    xtol_rad: float = XTOL_RAD,
    n_segments: int = N_SEGMENTS,
    control: StepControl = DEFAULT_STEP_CONTROL,
    origin: LocalFrame | None = None,
    traveltime_accuracy: dict | None = None,
    sim_mean: str = "length",
) -> DRList:
    """CREATE-DEAD-RECKONING-WAYPOINT-LIST (Table I) for ``path`` from its first waypoint and time.

    ``sim_mean``: how SIM averages its heading sequence ("length", the mean
    along the element, default, or "samples", the plain mean; see
    ``headings.sim_heading``).
    Raises ``DRListFailed`` naming the element if the vehicle cannot hold it
    from where it really is (the paper's "a DR waypoint list cannot be generated").
    """
    if not isinstance(path, PlannedPath):
        raise GuidanceError(f"expected a PlannedPath, got {type(path).__name__}")
    acc = dict(traveltime_accuracy or {})
    v_sim, v_dr = tactics.v_sim_mps, tactics.v_dr_mps
    calls0 = field.calls
    x_start = path.xy_m[0].astype(float).copy()
    t0 = float(path.t_s[0])
    t_start = t0
    n = path.n_legs
    xy_dr = np.empty((n + 1, 2))
    xy_dr[0] = x_start
    ts = np.zeros(n + 1)
    heads = np.empty(n)
    tt = np.empty(n)
    zcs = np.empty(n)
    zds = np.empty(n)
    sim_end = np.empty((n, 2))
    results: list[HeadingResult] = []
    nfev = 0
    for i in range(1, n + 1):
        x_end_path = path.xy_m[i]
        zc, zd = _leg_band(path, i, tactics)
        if float(np.hypot(*(x_end_path - x_start))) == 0.0:
            raise DRListFailed(f"element {i}: the vehicle is already exactly at waypoint {i}; nothing to steer to")
        leg_tac = Tactics(v_sim_mps=v_sim, v_dr_mps=v_dr, climb_to_m=zc, dive_to_m=zd)
        tr = element_travel_time(field, x_start, x_end_path, t_start, leg_tac, n_segments, **acc)  # CALC-TRAVELTIME
        if not tr.passable:
            raise DRListFailed(
                f"element {i} ({x_start[0]:.6g}, {x_start[1]:.6g}) -> waypoint {i} "
                f"({x_end_path[0]:.6g}, {x_end_path[1]:.6g}) at t = {t_start:.6g} s: the vehicle cannot hold "
                f"the path ({tr.message}); no DR waypoint list with method {method}"
            )
        t_travel = float(tr.t_travel_s)
        t_end = t_start + t_travel
        el = PathElement(tuple(x_start), tuple(x_end_path), t_start, t_end, zc, zd)
        h = detect_heading(field, el, v_sim, method, bracket=bracket, xtol_rad=xtol_rad,
                           n_segments=n_segments, control=control, mean=sim_mean, **acc)
        phi = h.heading_rad
        xy_dr[i] = xy_dr[i - 1] + np.array([math.cos(phi), math.sin(phi)]) * t_travel * v_dr
        d = calc_destination(field, x_start[0], x_start[1], t_start, phi, t_travel, zc, zd, v_sim, control)
        x_start = np.array([d.x, d.y])
        t_start = t_end
        ts[i] = t_end - t0
        heads[i - 1], tt[i - 1], zcs[i - 1], zds[i - 1] = phi, t_travel, zc, zd
        sim_end[i - 1] = x_start
        results.append(h)
        nfev += h.nfev
    meta = {"method": method.upper()}
    if method.upper() == "OPT":
        meta["bracket"] = bracket
    if method.upper() == "SIM":
        meta["sim_mean"] = sim_mean
    return DRList(
        xy_dr=xy_dr, t_s=ts, headings_rad=heads, t_travel_s=tt, climb_to_m=zcs, dive_to_m=zds,
        start_time_s=t0, v_dr_mps=v_dr, v_sim_mps=v_sim, origin=origin, method=method.upper(),
        sim_end_xy=sim_end, path=path, heading_results=results, nfev=nfev,
        current_calls=field.calls - calls0, meta=meta,
    )


# ---------------------------------------------------------------------------
# Readers
# ---------------------------------------------------------------------------

def _read_table(path: FsPath, kind: str, headers: list[list[str]], optional_cols: set[str]):
    t = read_commented_csv(path, kind, headers, optional_cols, GuidanceError)
    return t.header, t.rows, t.meta


def _meta_float(path: FsPath, meta, key: str, required: bool = True, positive: bool = False) -> float | None:
    if key not in meta:
        if required:
            raise GuidanceError(f"{path}: missing '# {key}: ...' line before the header")
        return None
    v, lineno = meta[key]
    try:
        f = float(v)
    except ValueError:
        raise GuidanceError(f"{path}:{lineno}: {key} must be a number, got {v!r}") from None
    if not math.isfinite(f) or (positive and f <= 0):
        raise GuidanceError(f"{path}:{lineno}: {key} must be a {'positive ' if positive else ''}finite number, got {v!r}")
    return f


def _meta_origin(path: FsPath, meta) -> LocalFrame | None:
    if "origin" not in meta:
        return None
    v, lineno = meta["origin"]
    try:
        lat, lon = (float(p) for p in v.split(","))
        return LocalFrame(lat, lon)
    except ValueError as e:
        raise GuidanceError(f"{path}:{lineno}: origin must be LAT,LON in decimal degrees ({e}), got {v!r}") from None


_KNOWN_DR_META = {"start_time_s", "v_dr_mps", "v_sim_mps", "origin", "method"}
_KNOWN_HL_META = {"start_time_s", "end_t_s", "start_x_m", "start_y_m", "origin"}


def read_dr_list(path: str | FsPath) -> DRList:
    """Read a DR list CSV (format in the module docstring); errors name file and line."""
    path = FsPath(path)
    header, rows, meta = _read_table(path, "DR list", [DR_HEADER], {"heading_deg", "climb_to_m", "dive_to_m"})
    if len(rows) < 2:
        raise GuidanceError(f"{path}: a DR list needs the start and at least one waypoint, found {len(rows)} row(s)")
    a = np.array([r for _, r in rows])
    xy = a[:, :2]
    for (lineno, _), (prev, cur) in zip(rows[1:], zip(xy[:-1], xy[1:])):
        if prev[0] == cur[0] and prev[1] == cur[1]:
            raise GuidanceError(f"{path}:{lineno}: DR waypoint repeats the previous one (a leg of zero length)")
    for lineno, r in rows:
        for v, col in ((r[0], "x_m"), (r[1], "y_m")):
            if not POSITION_M.ok(v):  # (fuzz) 1e308 overflowed the leg lengths
                raise GuidanceError(f"{path}:{lineno}: {col}: expected {POSITION_M.describe()} "
                                    f"({POSITION_M.why}), got {v!r}")
    for lineno, r in rows[1:]:
        if any(math.isnan(v) for v in r[3:]):
            raise GuidanceError(f"{path}:{lineno}: heading_deg, climb_to_m and dive_to_m must be given after the first row")
        try:
            check_depth_band(r[4], r[5])
            check_heading(r[3], "heading_deg")
        except (GuidanceError, UserError) as e:
            raise GuidanceError(f"{path}:{lineno}: {e}") from None
    t = a[:, 2]
    if np.any(np.diff(t) <= 0):
        i = int(np.argmax(np.diff(t) <= 0)) + 1
        raise GuidanceError(f"{path}:{rows[i][0]}: t_s must increase strictly")
    v_dr = _meta_float(path, meta, "v_dr_mps", positive=True)
    for key in ("v_dr_mps", "v_sim_mps"):  # (fuzz) 1e-300 m/s made every leg last forever
        v = _meta_float(path, meta, key, required=False, positive=True)
        if v is not None and not VEHICLE_SPEED_MPS.ok(v):
            raise GuidanceError(f"{path}:{meta[key][1]}: {key}: expected {VEHICLE_SPEED_MPS.describe()} "
                                f"({VEHICLE_SPEED_MPS.why}), got {v!r}")
    heads = np.asarray(compass_deg_to_math(a[1:, 3]), dtype=float).reshape(-1)
    d = np.diff(xy, axis=0)
    return DRList(
        xy_dr=xy, t_s=t, headings_rad=heads, t_travel_s=np.hypot(d[:, 0], d[:, 1]) / v_dr,
        climb_to_m=a[1:, 4], dive_to_m=a[1:, 5], start_time_s=_meta_float(path, meta, "start_time_s"),
        v_dr_mps=v_dr, v_sim_mps=_meta_float(path, meta, "v_sim_mps", required=False, positive=True),
        origin=_meta_origin(path, meta), method=meta.get("method", (None, 0))[0],
        meta={k: v for k, (v, _) in meta.items() if k not in _KNOWN_DR_META},
    )


def read_heading_list(path: str | FsPath) -> HeadingList:
    """Read a timed heading list CSV (format in the module docstring); errors name file and line."""
    path = FsPath(path)
    header, rows, meta = _read_table(path, "heading list", [HL_HEADER_MIN, HL_HEADER], set())
    if not rows:
        raise GuidanceError(f"{path}: the heading list has no rows")
    a = np.array([r for _, r in rows])
    t = a[:, 0]
    if t[0] != 0.0:
        raise GuidanceError(f"{path}:{rows[0][0]}: the first heading must start at t_s = 0 (mission start), got {t[0]}")
    if np.any(np.diff(t) <= 0):
        i = int(np.argmax(np.diff(t) <= 0)) + 1
        raise GuidanceError(f"{path}:{rows[i][0]}: t_s must increase strictly")
    for lineno, r in rows:
        try:
            check_heading(r[1], "heading_deg")  # 720 or 1e9 deg: the glider never commands those
        except UserError as e:
            raise GuidanceError(f"{path}:{lineno}: {e}") from None
    end_t = _meta_float(path, meta, "end_t_s")
    if end_t <= t[-1]:
        raise GuidanceError(f"{path}:{meta['end_t_s'][1]}: end_t_s ({end_t}) must be after the last row's t_s ({t[-1]})")
    zc = zd = None
    if header == HL_HEADER:
        for lineno, r in rows:
            try:
                check_depth_band(r[2], r[3])
            except GuidanceError as e:
                raise GuidanceError(f"{path}:{lineno}: {e}") from None
        zc, zd = a[:, 2], a[:, 3]
    return HeadingList(
        t_s=t, headings_rad=np.asarray(compass_deg_to_math(a[:, 1]), dtype=float).reshape(-1), end_t_s=end_t,
        start_xy=np.array([_meta_float(path, meta, "start_x_m"), _meta_float(path, meta, "start_y_m")]),
        start_time_s=_meta_float(path, meta, "start_time_s"), climb_to_m=zc, dive_to_m=zd,
        origin=_meta_origin(path, meta),
        meta={k: v for k, (v, _) in meta.items() if k not in _KNOWN_HL_META},
    )


def meta_line(path: str | FsPath, key: str) -> int:
    """Line number of the ``# key: value`` metadata line of a list file (1 if not found), for error messages."""
    try:
        for lineno, line in enumerate(read_lines(path), start=1):
            body = line.strip()[1:].strip() if line.strip().startswith("#") else ""
            if body.split(":", 1)[0].strip() == key:
                return lineno
    except TextFileError:
        pass
    return 1


def sniff_list_kind(path: str | FsPath) -> str:
    """'dr' or 'heading' from the first line of a list file (its '# simstack ... v1' tag or header)."""
    path = FsPath(path)
    try:
        lines = read_lines(path)
    except TextFileError as e:
        raise GuidanceError(f"cannot read list file: {e}") from None
    for line in lines:
        s = line.strip().lower()
        if not s:
            continue
        if s.startswith("# simstack dr list"):
            return "dr"
        if s.startswith("# simstack heading list"):
            return "heading"
        if s.startswith("# simstack path") or s.replace(" ", "") in ("x_m,y_m,t_s", "x_m,y_m,t_s,climb_to_m,dive_to_m"):
            raise GuidanceError(f"{path} is a planned path, not a list: make one with 'simstack dr-list' first")
        if s.startswith("#"):
            continue
        if s.startswith("x_m,"):
            return "dr"
        if s.startswith("t_s,"):
            return "heading"
        break
    raise GuidanceError(f"{path}: neither a simstack DR list nor a heading list (see 'simstack dr-list --help')")
