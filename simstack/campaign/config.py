"""Campaign files: one TOML file says which scenario, which forecast, which strategies.

Format (``format = "simstack-campaign-1"``; every length carries ``_km`` /
``_m``, every time ``_d`` / ``_h``; errors name file, line and key)::

    format = "simstack-campaign-1"
    name = "campaign_jet"
    scenario = "table11.toml"     # the planner scenario, next to this file: area, grid,
                                  # the TRUTH current, tactics, start, goal, origin
    [campaign]
    departure_d = 2.378           # field time of departure (default: the scenario's start_time)
    start_km = [0, 0]             # optional: override the scenario's start / goal
    goal_km = [125, -100]
    max_days = 5.0                # give up after this long at sea
    arrival_radius_km = 2.0       # arrived: a GPS fix within this of the goal
    surface_every_h = 12.0        # re-planned legs: a surface behaviour every so many hours
    vehicle = "paper_glider"      # paper_glider | comet
    tactics = "measured"          # measured on the vehicle (as simstack paper) | scenario
    water_depth_m = 4000.0
    path = "unsmoothed"           # which planned path the lists follow (smoothed: fewer legs)
    climb_to_m = 5.0              # the yo band the missions command (the paper's [5, 100] m)
    dive_to_m = 100.0

    [forecast]                    # what the planner sees
    kind = "error"                # the truth with a seeded error model ...
    time_shift_h = 12.0           #   forecast runs 12 h ahead of the truth
    offset_km = [0.0, 8.0]        #   pattern displaced 8 km north
    speed_factor = 0.9            #   speeds 10 % low
    noise_mps = 0.05              #   + divergence-free eddies, RMS 5 cm/s ...
    noise_scale_km = 40.0         #     ... of about 40 km wavelength
    seed = 1
    # kind = "issued": a sequence, the newest issued before "now" is used
    # [[forecast.issue]]
    # issued_d = 2.0
    # valid_d = [2.0, 4.0]        # field days it covers (optional)
    # model = "paper_3d_jet"      # any [current] model and its parameters, or
    # files = "cmems/run_20240101/*.nc"   # a forecast product's files (simstack.ocean.open_currents)

    # kind = "persistence": every file of a series is one steady forecast, issued at its own
    # time -- the pilot plans on the latest observed map (e.g. HF-radar hours)
    # files = "data/hfradar/*.nc"

    [truth]                       # optional: the truth from current files instead of the scenario's [current]
    files = "data/hfradar/*.nc"   # (relative to this file) one time series, read by simstack.ocean.open_currents
    # then [campaign] may give departure_utc = "2019-01-01T03:00:00Z" instead of departure_d

    [[strategy]]
    name = "replanned OPT"
    guidance = "dr-list"          # straight | dr-list | heading-list
    method = "OPT"                # CALC | SIM | OPT (dr-list, heading-list)
    replan = true                 # re-plan at every surfacing (false: the paper's open loop)
    current_correction = false    # u_use_current_correction (straight: a pilot's goto uses it)
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

from simstack.errors import UserError
from simstack.planner.scenario import CURRENT_MODELS, JET_KEYS, Scenario, ScenarioError, load_scenario, make_current
from simstack.textio import TomlLocator, load_toml, read_text

FORMAT = "simstack-campaign-1"
GUIDANCE = ("straight", "dr-list", "heading-list")
METHODS = ("CALC", "SIM", "OPT")
VEHICLES = ("paper_glider", "comet")
DAY_S = 86_400.0
HOUR_S = 3600.0


class CampaignError(UserError):
    """A campaign file that cannot be used; the message names file, line and key."""


@dataclass(frozen=True)
class Strategy:
    """How one glider is guided: the list it flies and whether the pilot re-plans at each surfacing."""

    name: str
    guidance: str = "dr-list"
    method: str = "OPT"
    replan: bool = True
    current_correction: bool = False

    @property
    def slug(self) -> str:
        """A folder name for the strategy (letters, digits, -)."""
        return re.sub(r"[^a-z0-9]+", "-", self.name.lower()).strip("-") or "strategy"


@dataclass(frozen=True)
class ForecastSpec:
    """The validated ``[forecast]`` table (SI units)."""

    kind: str = "error"
    time_shift_s: float = 0.0
    offset_m: tuple[float, float] = (0.0, 0.0)
    speed_factor: float = 1.0
    noise_mps: float = 0.0
    noise_scale_m: float = 40_000.0
    seed: int = 0
    issues: tuple[dict, ...] = ()
    files: tuple[str, ...] = ()   # kind "persistence": one steady forecast per file


@dataclass(frozen=True)
class CampaignConfig:
    """A validated campaign: the scenario (truth, area, start, goal), the forecast, the strategies."""

    name: str
    description: str
    scenario: Scenario
    departure_s: float
    max_s: float
    arrival_radius_m: float
    surface_every_s: float
    vehicle: str
    tactics: str
    water_depth_m: float
    forecast: ForecastSpec
    strategies: tuple[Strategy, ...]
    path_kind: str = "unsmoothed"  # which planned path the lists follow (smoothed: fewer, longer legs)
    climb_to_m: float = 5.0        # the commanded yo band of the missions (m)
    dive_to_m: float = 100.0
    truth_files: tuple[str, ...] = ()  # the truth from files (else the scenario's [current])
    truth_epoch: str | None = None     # ISO UTC of field time 0 for file truths
    path: Path | None = None
    text: str = ""
    scenario_text: str = ""
    extra: dict = field(default_factory=dict)


_Where = TomlLocator  # errors name file:line [table] key


def _num(w: _Where, table: str | None, t: dict, key: str, default=None, *, positive=False, nonneg=False,
         nth: int = 0) -> float:
    if key not in t:
        if default is None:
            raise w.error(table, key, "missing", nth)
        return default
    v = t[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise w.error(table, key, f"must be a finite number, got {v!r}", nth)
    if positive and v <= 0:
        raise w.error(table, key, f"must be positive, got {v!r}", nth)
    if nonneg and v < 0:
        raise w.error(table, key, f"must be >= 0, got {v!r}", nth)
    return float(v)


def _pair(w: _Where, table: str, t: dict, key: str, scale: float, nth: int = 0) -> tuple[float, float] | None:
    if key not in t:
        return None
    v = t[key]
    if not (isinstance(v, list) and len(v) == 2 and all(
            isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in v)):
        raise w.error(table, key, f"must be a pair of finite numbers [a, b], got {v!r}", nth)
    return float(v[0]) * scale, float(v[1]) * scale


def _text(w: _Where, table: str | None, t: dict, key: str, default: str | None = None, choices=None,
          nth: int = 0) -> str:
    if key not in t:
        if default is None:
            raise w.error(table, key, "missing", nth)
        return default
    v = t[key]
    if not isinstance(v, str):
        raise w.error(table, key, f"must be a string, got {v!r}", nth)
    if choices is not None and v not in choices:
        raise w.error(table, key, f"must be one of {', '.join(choices)}, got {v!r}", nth)
    return v


def _bool(w: _Where, table: str, t: dict, key: str, default: bool, nth: int = 0) -> bool:
    v = t.get(key, default)
    if not isinstance(v, bool):
        raise w.error(table, key, f"must be true or false, got {v!r}", nth)
    return v


def _unknown(w: _Where, table: str | None, t: dict, known: set[str], nth: int = 0) -> None:
    for k in t:
        if k not in known:
            raise w.error(table, k, f"unknown key (known: {', '.join(sorted(known))})", nth)


def load_campaign(path: str | Path, data_dir: str | Path | None = None) -> CampaignConfig:
    """Read and validate a campaign file and the scenario it names; errors name file, line and key.

    ``data_dir``: where current files named by the campaign are found (default the
    campaign file's folder; a resumed campaign's copy reads them where the original did).
    """
    path = Path(path)
    data, text = load_toml(path, CampaignError)
    return parse_campaign(data, path, text, Path(data_dir) if data_dir is not None else path.parent)


def _files(w: _Where, table: str, t: dict, key: str, base: Path) -> tuple[str, ...]:
    """A glob / file / comma list of current files, relative to ``base``; must match something."""
    from simstack.ocean.gridded import CurrentsError, expand_paths

    v = _text(w, table, t, key)
    items = [str(Path(it.strip()) if Path(it.strip()).is_absolute() else base / it.strip()) for it in v.split(",")
             if it.strip()]
    try:
        return tuple(str(p) for p in expand_paths(items))
    except CurrentsError as e:
        raise w.error(table, key, str(e)) from None


def _model_spec(w: _Where, tn: str, iss: dict, n: int) -> dict:
    """A ``[current]``-style model table of a forecast issue, checked by building it."""
    model = _text(w, tn, iss, "model", None, CURRENT_MODELS, n)
    if model == "meandering_jet":
        raise w.error(tn, "model", "meandering_jet is dimensionless; use paper_3d_jet", n)
    spec: dict = {"model": model}
    if model == "uniform":
        spec["u"], spec["v"] = _num(w, tn, iss, "u_mps", nth=n), _num(w, tn, iss, "v_mps", nth=n)
    else:
        for k in JET_KEYS:
            if k in iss:
                spec[k] = _num(w, tn, iss, k, nth=n)
        if "W0_mps" in iss:
            spec["W0_mps"] = _num(w, tn, iss, "W0_mps", nth=n)
    try:
        make_current(spec)
    except (ValueError, TypeError) as e:
        raise w.error(tn, "model", str(e), n) from None
    return spec


def parse_campaign(data: dict, path: Path, text: str, data_dir: Path | None = None) -> CampaignConfig:
    """Validate a parsed campaign file; one step per table, in the order a reader meets them."""
    w = _Where(path, text, CampaignError)
    data_dir = path.parent if data_dir is None else data_dir
    name, description = _header(w, data, path)
    scn, scenario_text = _scenario(w, data, path)
    c = _table(w, data, "campaign")
    _unknown(w, "campaign", c, {"departure_d", "departure_utc", "start_km", "goal_km", "max_days",
                                "arrival_radius_km", "surface_every_h", "vehicle", "tactics", "water_depth_m", "path",
                                "climb_to_m", "dive_to_m"})
    truth_files = _truth(w, data, data_dir)
    departure, truth_epoch = _departure(w, c, scn, truth_files)
    scn = _start_goal(w, c, scn, departure)
    T = "campaign"
    max_s = _num(w, T, c, "max_days", 5.0, positive=True) * DAY_S
    radius = _num(w, T, c, "arrival_radius_km", 2.0, positive=True) * 1000.0
    every = _num(w, T, c, "surface_every_h", 12.0, positive=True) * HOUR_S
    if every < 1800.0:
        raise w.error(T, "surface_every_h", f"must be at least 0.5 h (a surfacing takes minutes), got {every / 3600:g}")
    vehicle = _text(w, T, c, "vehicle", "paper_glider", VEHICLES)
    tactics = _text(w, T, c, "tactics", "measured", ("measured", "scenario"))
    depth = _num(w, T, c, "water_depth_m", 4000.0, positive=True)
    path_kind = _text(w, T, c, "path", "unsmoothed", ("unsmoothed", "smoothed"))
    climb = _num(w, T, c, "climb_to_m", 5.0, nonneg=True)
    dive = _num(w, T, c, "dive_to_m", 100.0, positive=True)
    if not dive > climb:
        raise w.error(T, "dive_to_m", f"must be deeper than climb_to_m ({climb:g} m), got {dive:g}")
    fc = _forecast(w, data, data_dir)
    strategies = _strategies(w, data)
    return CampaignConfig(name, description, scn, departure, max_s, radius, every, vehicle, tactics, depth, fc,
                          tuple(strategies), path_kind, climb, dive, truth_files, truth_epoch, path, text,
                          scenario_text)


def _header(w: _Where, data: dict, path: Path) -> tuple[str, str]:
    """The top-level keys; the name names the campaign's files, so it is kept to safe characters."""
    _unknown(w, None, data, {"format", "name", "description", "scenario", "campaign", "forecast", "strategy",
                             "truth"})
    fmt = _text(w, None, data, "format", FORMAT)
    if fmt != FORMAT:
        raise w.error(None, "format", f"unsupported format {fmt!r}, expected {FORMAT!r}")
    name = _text(w, None, data, "name", path.stem)
    if not re.match(r"^[A-Za-z0-9_\-]{1,64}$", name):
        raise w.error(None, "name", f"must be letters, digits, _ or - (it names files), got {name!r}")
    return name, _text(w, None, data, "description", "")


def _scenario(w: _Where, data: dict, path: Path) -> tuple[Scenario, str]:
    """The scenario: a plain relative file name next to this file (no directories up, no absolute
    paths), so a campaign folder can be copied and resumed elsewhere; dimensional, with an [origin]."""
    sname = _text(w, None, data, "scenario")
    sp = Path(sname)
    if sp.is_absolute() or ".." in sp.parts:
        raise w.error(None, "scenario", f"must be a file next to the campaign file (or below it), got {sname!r}")
    spath = path.parent / sp
    if not spath.is_file():
        raise w.error(None, "scenario", f"no scenario file {spath}")
    try:
        scn = load_scenario(spath)
    except ScenarioError as e:
        raise CampaignError(f"{path}: scenario {sname}: {e}") from None
    if scn.dimensionless or scn.origin is None:
        raise w.error(None, "scenario", f"{sname}: the Glider Simulator needs a dimensional scenario with an [origin]")
    return scn, read_text(spath)


def _table(w: _Where, data: dict, name: str, default: dict | None = None) -> dict:
    """An optional top-level table (``{}`` when absent)."""
    t = data.get(name, {} if default is None else default)
    if not isinstance(t, dict):
        raise w.error(None, name, f"must be a table [{name}]")
    return t


def _truth(w: _Where, data: dict, data_dir: Path) -> tuple[str, ...]:
    """[truth]: current files instead of the scenario's [current] (none: the scenario's field is the truth)."""
    tr = _table(w, data, "truth")
    _unknown(w, "truth", tr, {"files"})
    return _files(w, "truth", tr, "files", data_dir) if tr else ()


def _departure(w: _Where, c: dict, scn: Scenario, truth_files: tuple[str, ...]) -> tuple[float, str | None]:
    """The departure (s on the field's clock) and, for a UTC departure, the truth files' epoch.

    A UTC time only means something on files with a calendar, hence the [truth] it needs.
    """
    T = "campaign"
    if "departure_utc" not in c:
        return _num(w, T, c, "departure_d", scn.start_time_s / DAY_S) * DAY_S, None
    if not truth_files:
        raise w.error(T, "departure_utc", "needs a [truth] from files (else give departure_d, field days)")
    if "departure_d" in c:
        raise w.error(T, "departure_utc", "give departure_utc or departure_d, not both")
    from simstack.ocean import cf
    from simstack.ocean.gridded import CurrentsError

    try:
        when = cf.parse_iso_time(_text(w, T, c, "departure_utc"))
    except (CurrentsError, ValueError) as e:
        raise w.error(T, "departure_utc", f"not an ISO 8601 UTC time: {e}") from None
    return 0.0, str(when)


def _start_goal(w: _Where, c: dict, scn: Scenario, departure: float) -> Scenario:
    """The scenario with the campaign's start, goal (both in its area, apart) and departure."""
    T = "campaign"
    start = _pair(w, T, c, "start_km", 1000.0) or scn.start_m
    goal = _pair(w, T, c, "goal_km", 1000.0) or scn.goal_m
    for key, p in (("start_km", start), ("goal_km", goal)):
        if not (scn.x_range_m[0] <= p[0] <= scn.x_range_m[1] and scn.y_range_m[0] <= p[1] <= scn.y_range_m[1]):
            raise w.error(T, key, f"({p[0] / 1000:g}, {p[1] / 1000:g}) km lies outside the scenario's area "
                                  f"x {tuple(v / 1000 for v in scn.x_range_m)} km, y "
                                  f"{tuple(v / 1000 for v in scn.y_range_m)} km")
    if start == goal:
        raise w.error(T, "goal_km", "goal equals start")
    return replace(scn, start_m=start, goal_m=goal, start_time_s=departure)


def _forecast(w: _Where, data: dict, data_dir: Path) -> ForecastSpec:
    """[forecast]: an error model of the truth, a persistence of files, or issued forecasts."""
    f = _table(w, data, "forecast", {"kind": "error"})
    F = "forecast"
    kind = _text(w, F, f, "kind", "error", ("error", "issued", "persistence"))
    if kind == "error":
        _unknown(w, F, f, {"kind", "time_shift_h", "offset_km", "speed_factor", "noise_mps", "noise_scale_km", "seed"})
        seed = f.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise w.error(F, "seed", f"must be an integer >= 0, got {seed!r}")
        return ForecastSpec(kind, _num(w, F, f, "time_shift_h", 0.0) * HOUR_S,
                            _pair(w, F, f, "offset_km", 1000.0) or (0.0, 0.0),
                            _num(w, F, f, "speed_factor", 1.0, nonneg=True),
                            _num(w, F, f, "noise_mps", 0.0, nonneg=True),
                            _num(w, F, f, "noise_scale_km", 40.0, positive=True) * 1000.0, seed)
    if kind == "persistence":
        _unknown(w, F, f, {"kind", "files"})
        return ForecastSpec(kind, files=_files(w, F, f, "files", data_dir))
    _unknown(w, F, f, {"kind", "issue"})
    issues = f.get("issue")
    if not (isinstance(issues, list) and issues and all(isinstance(i, dict) for i in issues)):
        raise w.error(F, "kind", "kind = \"issued\" needs one or more [[forecast.issue]] tables")
    return ForecastSpec(kind, issues=tuple(_forecast_issue(w, iss, n, data_dir) for n, iss in enumerate(issues)))


def _forecast_issue(w: _Where, iss: dict, n: int, data_dir: Path) -> dict:
    """The ``n``-th [[forecast.issue]]: a model or a product's files (their field times on the truth's
    clock), when it was issued and the days it is valid for."""
    tn = "forecast.issue"
    _unknown(w, tn, iss, {"issued_d", "valid_d", "label", "model", "files", *JET_KEYS, "W0_mps", "u_mps",
                          "v_mps"}, n)
    if ("files" in iss) == ("model" in iss):
        raise w.error(tn, None, "give the forecast as model = \"...\" (and its parameters) or as "
                                "files = \"...\" (current files), one of them", n)
    if "files" in iss:
        spec: dict = {"files": _files(w, tn, iss, "files", data_dir)}
    else:
        spec = _model_spec(w, tn, iss, n)
    valid = _pair(w, tn, iss, "valid_d", DAY_S, n) or (-math.inf, math.inf)
    if not valid[1] > valid[0]:
        raise w.error(tn, "valid_d", f"needs first < last, got {iss['valid_d']!r}", n)
    return {"issued_s": _num(w, tn, iss, "issued_d", nth=n) * DAY_S, "spec": spec,
            "label": _text(w, tn, iss, "label", f"issue {n + 1}", nth=n),
            "valid_from_s": valid[0], "valid_to_s": valid[1]}


def _strategies(w: _Where, data: dict) -> list[Strategy]:
    """[[strategy]]: one or more, named apart (each name becomes a folder)."""
    st = data.get("strategy")
    if not (isinstance(st, list) and st and all(isinstance(s, dict) for s in st)):
        raise w.error(None, "strategy", "needs one or more [[strategy]] tables")
    strategies = []
    for n, s in enumerate(st):
        S = "strategy"
        _unknown(w, S, s, {"name", "guidance", "method", "replan", "current_correction"}, n)
        g = _text(w, S, s, "guidance", "dr-list", GUIDANCE, n)
        m = _text(w, S, s, "method", "OPT", METHODS, n)
        strategies.append(Strategy(_text(w, S, s, "name", f"{g} {m}".strip(), nth=n), g, m,
                                   _bool(w, S, s, "replan", True, n), _bool(w, S, s, "current_correction",
                                                                            g == "straight", n)))
    slugs = [s.slug for s in strategies]
    for n, sl in enumerate(slugs):
        if slugs.index(sl) != n:
            raise w.error("strategy", "name", f"two strategies named alike ({strategies[n].name!r})", n)
    return strategies
