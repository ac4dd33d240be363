"""Yo-profile statistics of a glider's depth record: one code path for real and simulated logs.

A simulator is only worth its speed if it flies like the real glider, and the
only fair comparison runs the real glider's logs (read with ``dbdreader``) and
the simulator's arrays through the SAME functions. This module holds them:

- :func:`find_inflections` splits a depth record into dives and climbs at its
  turning points (with a hysteresis, so sensor noise does not make turns),
  and tells yo inflections from surfacings;
- :func:`profile_stats` measures, on the steady middle part of every dive and
  climb, the vertical speed, pitch, ``m_battpos`` and ``m_ballast_pumped``, plus
  the inflection depths, the cycle time and the time between inflections;
- :func:`compare_stats` / :func:`format_table` put two such results side by
  side with the relative difference of their medians;
- the quick figures of the vehicle fit and of the paper's speed measurement are in
  :mod:`simstack.dinkum.yo_figures`.

Units: depth m (positive down), time s, vertical speed m/s (+ down), pitch
reported in degrees (the logs hold rad; nose down negative), battpos in, ballast cc.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

__all__ = [
    "Inflections",
    "ProfileStats",
    "StatRow",
    "find_inflections",
    "profile_stats",
    "compare_stats",
    "format_table",
]


@dataclass(frozen=True)
class Inflections:
    """Turning points of a depth record.

    ``index`` are indices into the (NaN-free) record, ``kind`` is +1 for a
    dive inflection (a depth maximum, where the glider turns to climb), -1 for
    a climb inflection (a minimum under water, where it turns to dive) and 0
    for a minimum that is a surfacing (the glider stayed near the surface).
    """

    index: np.ndarray
    kind: np.ndarray
    t_s: np.ndarray
    depth_m: np.ndarray


@dataclass
class ProfileStats:
    """Distributions measured on one depth record (each an array of samples).

    ``n_dives`` / ``n_climbs`` count the full dives and climbs measured (between
    two turning points), ``n_surfacings`` the surfacings; every array may be empty when the record
    holds no full dive or climb (then its median is NaN and the table says so).
    """

    dive_inflection_depth_m: np.ndarray
    climb_inflection_depth_m: np.ndarray
    dive_w_m_s: np.ndarray
    climb_w_m_s: np.ndarray
    dive_pitch_deg: np.ndarray
    climb_pitch_deg: np.ndarray
    dive_battpos_in: np.ndarray
    climb_battpos_in: np.ndarray
    dive_ballast_cc: np.ndarray
    climb_ballast_cc: np.ndarray
    cycle_s: np.ndarray
    inflection_interval_s: np.ndarray
    dive_duration_s: np.ndarray
    climb_duration_s: np.ndarray
    #: depth where ``x_inflecting`` came on before each dive / climb inflection (empty without it)
    dive_onset_depth_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    climb_onset_depth_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    n_dives: int = 0
    n_climbs: int = 0
    n_surfacings: int = 0
    inflections: Inflections | None = field(default=None, repr=False)

    #: (attribute, label, unit) in the order the table prints them.
    QUANTITIES = (
        ("dive_inflection_depth_m", "dive inflection depth", "m"),
        ("climb_inflection_depth_m", "climb inflection depth", "m"),
        ("dive_w_m_s", "vertical speed, dives", "m/s"),
        ("climb_w_m_s", "vertical speed, climbs", "m/s"),
        ("dive_pitch_deg", "pitch, dives", "deg"),
        ("climb_pitch_deg", "pitch, climbs", "deg"),
        ("dive_battpos_in", "m_battpos, dives", "in"),
        ("climb_battpos_in", "m_battpos, climbs", "in"),
        ("dive_ballast_cc", "m_ballast_pumped, dives", "cc"),
        ("climb_ballast_cc", "m_ballast_pumped, climbs", "cc"),
        ("cycle_s", "cycle time", "s"),
        ("inflection_interval_s", "time between inflections", "s"),
        ("dive_duration_s", "dive duration (climb->dive infl.)", "s"),
        ("climb_duration_s", "climb duration (dive->climb infl.)", "s"),
        ("dive_onset_depth_m", "dive: depth at x_inflecting onset", "m"),
        ("climb_onset_depth_m", "climb: depth at x_inflecting onset", "m"),
    )

    def medians(self) -> dict[str, float]:
        """Median of every distribution (NaN where it is empty)."""
        return {name: _median(getattr(self, name)) for name, _, _ in self.QUANTITIES}


@dataclass(frozen=True)
class StatRow:
    """One line of the sim-vs-real table: medians, 10-90 % ranges and the relative difference."""

    name: str
    label: str
    unit: str
    sim_median: float
    real_median: float
    sim_p10_p90: tuple[float, float]
    real_p10_p90: tuple[float, float]
    n_sim: int
    n_real: int

    @property
    def rel_diff(self) -> float:
        """(sim - real) / |real|; NaN when either is missing or real is 0."""
        if not np.isfinite(self.sim_median) or not np.isfinite(self.real_median) or self.real_median == 0:
            return float("nan")
        return (self.sim_median - self.real_median) / abs(self.real_median)


def _median(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(np.median(x)) if x.size else float("nan")


def _p10_p90(x: np.ndarray) -> tuple[float, float]:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if not x.size:
        return (float("nan"), float("nan"))
    lo, hi = np.percentile(x, [10, 90])
    return (float(lo), float(hi))


def _clean(t_s: np.ndarray, depth_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Finite, time-ordered samples; returns (keep_index, t, z)."""
    t = np.asarray(t_s, dtype=float)
    z = np.asarray(depth_m, dtype=float)
    if t.shape != z.shape or t.ndim != 1:
        raise ValueError(f"t_s and depth_m must be 1-D arrays of one length, got {t.shape} and {z.shape}")
    keep = np.flatnonzero(np.isfinite(t) & np.isfinite(z))
    order = np.argsort(t[keep], kind="stable")
    keep = keep[order]
    return keep, t[keep], z[keep]


def find_inflections(
    t_s: np.ndarray,
    depth_m: np.ndarray,
    *,
    min_excursion_m: float = 2.0,
    surface_depth_m: float = 0.5,
    surface_dwell_s: float = 60.0,
) -> Inflections:
    """Turning points of a depth record, with hysteresis ``min_excursion_m``.

    A maximum is kept once the depth has come back up by more than
    ``min_excursion_m`` (and a minimum once it went down by as much), so the
    jitter of a pressure sensor never counts as a turn. A minimum is a
    *surfacing* (kind 0), not a climb inflection, when the glider spent more
    than ``surface_dwell_s`` in a row shallower than ``surface_depth_m``
    around it: a yo that overshoots its climb target up to 0.9 m is still a yo.
    Indices refer to the record after dropping NaNs and sorting by time.
    """
    _, t, z = _clean(t_s, depth_m)
    n = z.size
    if n < 3:
        return Inflections(np.zeros(0, int), np.zeros(0, int), np.zeros(0), np.zeros(0))

    idx: list[int] = []
    kinds: list[int] = []
    h = min_excursion_m
    direction = 0  # +1 going down (tracking a max), -1 going up (tracking a min), 0 not known yet
    i_max = i_min = 0
    for i in range(1, n):
        if direction == 0:
            if z[i] > z[i_max]:
                i_max = i
            if z[i] < z[i_min]:
                i_min = i
            if z[i] - z[i_min] > h:
                if z[0] - z[i_min] > h:  # it came down before: a real turn
                    idx.append(i_min)
                    kinds.append(-1)
                direction, i_max = +1, i
            elif z[i_max] - z[i] > h:
                if z[i_max] - z[0] > h:
                    idx.append(i_max)
                    kinds.append(+1)
                direction, i_min = -1, i
        elif direction == +1:
            if z[i] > z[i_max]:
                i_max = i
            elif z[i_max] - z[i] > h:
                idx.append(i_max)
                kinds.append(+1)
                direction, i_min = -1, i
        else:
            if z[i] < z[i_min]:
                i_min = i
            elif z[i] - z[i_min] > h:
                idx.append(i_min)
                kinds.append(-1)
                direction, i_max = +1, i

    index = np.asarray(idx, dtype=int)
    kind = np.asarray(kinds, dtype=int)
    # Surface dwell: a run of samples shallower than surface_depth_m lasting > surface_dwell_s.
    shallow = z < surface_depth_m
    is_surface = np.zeros(n, dtype=bool)
    if shallow.any():
        edges = np.diff(np.concatenate(([0], shallow.astype(np.int8), [0])))
        starts = np.flatnonzero(edges == 1)
        ends = np.flatnonzero(edges == -1)  # exclusive
        for a, b in zip(starts, ends):
            if t[b - 1] - t[a] > surface_dwell_s:
                is_surface[a:b] = True
    for k, i in enumerate(index):
        if kind[k] == -1 and is_surface[i]:
            kind[k] = 0
    return Inflections(index=index, kind=kind, t_s=t[index], depth_m=z[index])


def profile_stats(
    t_s: np.ndarray,
    depth_m: np.ndarray,
    pitch_rad: np.ndarray | None = None,
    battpos_in: np.ndarray | None = None,
    ballast_cc: np.ndarray | None = None,
    *,
    inflecting: np.ndarray | None = None,
    cycle_t_s: np.ndarray | None = None,
    steady_fraction: float = 0.2,
    min_excursion_m: float = 2.0,
    surface_depth_m: float = 0.5,
    surface_dwell_s: float = 60.0,
    max_gap_s: float = 60.0,
) -> ProfileStats:
    """Distributions of a yo record: inflection depths, and steady-flight dive/climb values.

    ``pitch_rad``, ``battpos_in`` and ``ballast_cc`` are sampled at ``t_s``
    (NaN where not logged; pass ``None`` if absent). A dive or climb is the
    part between two consecutive turning points; its *steady* part leaves out
    ``steady_fraction`` of the depth span at each end, where the glider is
    still inflecting. Vertical speed is the centred depth rate on those
    samples. With ``inflecting`` (``x_inflecting``, 0/1 per sample) the depth
    where it came on before each inflection is kept too: the glider's
    decision, so the overshoot past it is the vehicle's, not the software's.
    The cycle time comes from ``cycle_t_s`` (every cycle's
    ``m_present_time``; defaults to ``t_s``), ignoring gaps over ``max_gap_s``
    (between files). Time between inflections counts only inflection pairs
    with no surfacing in between.
    """
    if not 0 <= steady_fraction < 0.5:
        raise ValueError(f"steady_fraction must be in [0, 0.5), got {steady_fraction}")
    keep, t, z = _clean(t_s, depth_m)

    def pick(a: np.ndarray | None) -> np.ndarray:
        if a is None:
            return np.full(t.size, np.nan)
        a = np.asarray(a, dtype=float)
        if a.shape != np.shape(t_s):
            raise ValueError(f"sensor array of shape {a.shape} does not match t_s {np.shape(t_s)}")
        return a[keep]

    pitch_deg = np.degrees(pick(pitch_rad))
    battpos = pick(battpos_in)
    ballast = pick(ballast_cc)
    infl = find_inflections(
        t, z, min_excursion_m=min_excursion_m, surface_depth_m=surface_depth_m, surface_dwell_s=surface_dwell_s
    )
    w = _depth_rate(t, z, max_gap_s)
    legs = _legs(t, z, w, infl, steady_fraction)
    dive_onset, climb_onset = _onsets(z, infl, None if inflecting is None else pick(inflecting))
    dive_sel, climb_sel = legs.dive_sel, legs.climb_sel
    return ProfileStats(
        dive_inflection_depth_m=infl.depth_m[infl.kind == 1],
        climb_inflection_depth_m=infl.depth_m[infl.kind == -1],
        dive_w_m_s=w[dive_sel],
        climb_w_m_s=w[climb_sel],
        dive_pitch_deg=pitch_deg[dive_sel],
        climb_pitch_deg=pitch_deg[climb_sel],
        dive_battpos_in=battpos[dive_sel],
        climb_battpos_in=battpos[climb_sel],
        dive_ballast_cc=ballast[dive_sel],
        climb_ballast_cc=ballast[climb_sel],
        cycle_s=_cycle_times(t_s if cycle_t_s is None else cycle_t_s, max_gap_s),
        inflection_interval_s=np.asarray(legs.intervals),
        dive_duration_s=np.asarray(legs.dive_dur),
        climb_duration_s=np.asarray(legs.climb_dur),
        dive_onset_depth_m=np.asarray(dive_onset),
        climb_onset_depth_m=np.asarray(climb_onset),
        n_dives=legs.n_dives,
        n_climbs=legs.n_climbs,
        n_surfacings=int(np.sum(infl.kind == 0)),
        inflections=infl,
    )


def _depth_rate(t: np.ndarray, z: np.ndarray, max_gap_s: float) -> np.ndarray:
    """Depth rate (m/s, + down), centred per sample; NaN at the ends and across gaps between files."""
    w = np.full(t.size, np.nan)
    if t.size >= 3:
        dt = t[2:] - t[:-2]
        with np.errstate(divide="ignore", invalid="ignore"):
            w[1:-1] = np.where(dt > 0, (z[2:] - z[:-2]) / dt, np.nan)
        w[1:-1][dt > 2 * max_gap_s] = np.nan
    return w


@dataclass
class _Legs:
    """The steady samples of the dives and climbs between turning points, and their durations."""

    dive_sel: np.ndarray
    climb_sel: np.ndarray
    dive_dur: list[float]
    climb_dur: list[float]
    intervals: list[float]
    n_dives: int
    n_climbs: int


def _legs(t: np.ndarray, z: np.ndarray, w: np.ndarray, infl: Inflections, steady_fraction: float) -> _Legs:
    """Each dive or climb between two turning points, its steady part leaving out ``steady_fraction``
    of the depth span at each end (the glider is still inflecting there)."""
    legs = _Legs(np.zeros(t.size, dtype=bool), np.zeros(t.size, dtype=bool), [], [], [], 0, 0)
    for k in range(len(infl.index) - 1):
        i0, i1 = int(infl.index[k]), int(infl.index[k + 1])
        z0, z1 = z[i0], z[i1]
        lo, hi = min(z0, z1), max(z0, z1)
        margin = steady_fraction * (hi - lo)
        seg = np.arange(i0, i1 + 1)
        steady = seg[(z[seg] >= lo + margin) & (z[seg] <= hi - margin)]
        going_down = z1 > z0
        if going_down:
            legs.n_dives += 1
            legs.dive_sel[steady] = True
        else:
            legs.n_climbs += 1
            legs.climb_sel[steady] = True
        k0, k1 = int(infl.kind[k]), int(infl.kind[k + 1])
        if k0 != 0 and k1 != 0:  # both yo inflections: no surfacing in between
            d = float(t[i1] - t[i0])
            legs.intervals.append(d)
            (legs.dive_dur if going_down else legs.climb_dur).append(d)
    # a dive from the surface before the first inflection / a climb after the last one
    legs.dive_sel &= np.isfinite(w)
    legs.climb_sel &= np.isfinite(w)
    return legs


def _onsets(z: np.ndarray, infl: Inflections, inflecting: np.ndarray | None) -> tuple[list[float], list[float]]:
    """The depths where ``x_inflecting`` came on before each dive / climb inflection: the glider's
    decision, so the overshoot past it is the vehicle's, not the software's."""
    dive_onset: list[float] = []
    climb_onset: list[float] = []
    if inflecting is None:
        return dive_onset, climb_onset
    on = inflecting > 0.5
    rising = np.flatnonzero(on[1:] & ~on[:-1]) + 1
    prev_i = 0
    for i, kd in zip(infl.index, infl.kind):
        r = rising[(rising > prev_i) & (rising <= i)]
        if kd != 0 and r.size:
            (dive_onset if kd == 1 else climb_onset).append(float(z[r[-1]]))
        prev_i = int(i)
    return dive_onset, climb_onset


def _cycle_times(cycle_t_s: np.ndarray, max_gap_s: float) -> np.ndarray:
    """Cycle durations (s) from every cycle's ``m_present_time``, gaps over ``max_gap_s`` left out."""
    ct = np.asarray(cycle_t_s, dtype=float)
    ct = np.sort(ct[np.isfinite(ct)])
    cyc = np.diff(ct)
    return cyc[(cyc > 0) & (cyc <= max_gap_s)]


def compare_stats(sim: ProfileStats | None, real: ProfileStats) -> list[StatRow]:
    """Rows of the sim-vs-real table (``sim`` None prints the real column alone)."""
    rows = []
    for name, label, unit in ProfileStats.QUANTITIES:
        r = getattr(real, name)
        s = getattr(sim, name) if sim is not None else np.zeros(0)
        rows.append(
            StatRow(
                name=name,
                label=label,
                unit=unit,
                sim_median=_median(s),
                real_median=_median(r),
                sim_p10_p90=_p10_p90(s),
                real_p10_p90=_p10_p90(r),
                n_sim=int(np.isfinite(np.asarray(s, float)).sum()),
                n_real=int(np.isfinite(np.asarray(r, float)).sum()),
            )
        )
    return rows


def _fmt(x: float, unit: str) -> str:
    if not np.isfinite(x):
        return "-"
    if unit == "m/s":
        return f"{x:.3f}"
    if unit in ("in",):
        return f"{x:.3f}"
    return f"{x:.1f}" if abs(x) < 1000 else f"{x:.0f}"


def format_table(rows: Sequence[StatRow], *, sim_label: str = "sim", real_label: str = "comet") -> str:
    """A plain-text table: quantity, sim median [p10..p90], real median [p10..p90], relative difference."""
    head = (
        f"{'quantity':36s} {'unit':4s} | {sim_label + ' median':>12s} {'[p10 .. p90]':>20s} | "
        f"{real_label + ' median':>12s} {'[p10 .. p90]':>20s} | {'rel diff':>8s}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        sr = f"[{_fmt(r.sim_p10_p90[0], r.unit)} .. {_fmt(r.sim_p10_p90[1], r.unit)}]"
        rr = f"[{_fmt(r.real_p10_p90[0], r.unit)} .. {_fmt(r.real_p10_p90[1], r.unit)}]"
        rd = f"{100 * r.rel_diff:+.1f} %" if np.isfinite(r.rel_diff) else "-"
        lines.append(
            f"{r.label:36s} {r.unit:4s} | {_fmt(r.sim_median, r.unit):>12s} {sr:>20s} | "
            f"{_fmt(r.real_median, r.unit):>12s} {rr:>20s} | {rd:>8s}"
        )
    return "\n".join(lines)


def stats_from_arrays(arrays: Mapping[str, np.ndarray], **kwargs) -> ProfileStats:
    """:func:`profile_stats` on a dict of per-cycle glider arrays (``m_present_time``, ``m_depth`` ...)."""
    t = np.asarray(arrays["m_present_time"], dtype=float)

    def get(name: str) -> np.ndarray | None:
        return np.asarray(arrays[name], dtype=float) if name in arrays else None

    return profile_stats(
        t, np.asarray(arrays["m_depth"], dtype=float), get("m_pitch"), get("m_battpos"), get("m_ballast_pumped"),
        inflecting=get("x_inflecting"), **kwargs
    )
