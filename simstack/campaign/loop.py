"""The operations loop: plan on the forecast, fly in the truth, re-plan at every surfacing.

For each strategy, leg after leg::

    forecast = source.at(now)                      # the newest forecast the pilot has
    plan     = A*TVE on it from the last GPS fix   # (not for straight)
    list     = DR waypoint / heading list          # built with the vehicle's tactical data
    files    = legNN.mi + goto_l10.ma              # what the pilot sends
    flight   = Glider Simulator in the TRUTH until the mission quits at its surfacing
    fix, m_water_vx/vy = the glider's GPS fix and its own current estimate

until a fix lies within the arrival radius of the goal, the time is up, or
(the paper's open loop) the single list is done.

Everything a leg produced goes to ``DIR/<strategy>/legNN/`` (plan CSV, DR or
heading list, mission files, the glider's Dinkum logs ``dbd/``, the flight's
records ``flight.npz`` and events ``events.json``); ``DIR/<strategy>/state.json`` is replaced atomically after
each completed leg and holds all the loop needs to go on. A killed campaign
resumes from there (``run_campaign(..., resume=True)``): a leg folder past
the state is a leg that did not finish and is flown again from its start, so
nothing is lost and the result is the one an uninterrupted run gives.
"""

from __future__ import annotations

import math
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from simstack.campaign.config import CampaignConfig, Strategy, load_campaign
from simstack.campaign.forecast import DAY_S, ForecastCoverageError, ForecastSource, Issue, IssuedForecasts, \
    TruthWithError, field_time_range
from simstack.campaign import leg as leg_steps
from simstack.campaign.leg import EPOCH_S  # noqa: F401  (the report and tests read the epoch here)
from simstack.campaign.planning import plan_from_fix
from simstack.campaign.state import check_meta, fresh_state, load_state, read_meta, write_meta, \
    write_state
from simstack.campaign.strategies import leg_needs_plan, surfacing_for
from simstack.errors import UserError
from simstack.outfiles import check_output_dir, writing


class CampaignFailed(Exception):
    """The campaign could not be flown (no path to the goal, ...): exit code 1, the message says why."""


@dataclass
class StrategyResult:
    """One strategy's outcome (the ``--json`` row) and where its legs are."""

    name: str
    arrived: bool
    arrival_error_m: float
    travel_time_d: float
    surfacings: int
    replans: int
    distance_km: float
    end_reason: str
    legs: list[dict] = field(default_factory=list)
    planning_s: float = 0.0
    flying_s: float = 0.0
    listing_s: float = 0.0

    def row(self) -> dict:
        return {"name": self.name, "arrived": self.arrived, "arrival_error_m": self.arrival_error_m,
                "travel_time_d": self.travel_time_d, "surfacings": self.surfacings, "replans": self.replans,
                "distance_km": self.distance_km}


@dataclass
class CampaignResult:
    config: CampaignConfig
    out: Path
    strategies: list[StrategyResult]
    wall_s: float
    preflight_s: float = 0.0  # the plan at departure (checks the goal and the forecast; reused by the strategies)
    forecast: str = ""        # what the planner saw (ForecastSource.describe())

    def to_dict(self) -> dict:
        return {"campaign": self.config.name, "out": str(self.out),
                "strategies": [s.row() | {"end_reason": s.end_reason} for s in self.strategies]}


# ---------------------------------------------------------------------------
# the sources, the vehicle, its tactics
# ---------------------------------------------------------------------------

_TRUTHS: dict[tuple, Any] = {}


def truth_factory(cfg: CampaignConfig) -> Callable[[], Any]:
    """Builds the truth: the scenario's [current], or the [truth] files (read once, then shared)."""
    if not cfg.truth_files:
        return cfg.scenario.make_field

    def make():
        from simstack.ocean.gridded import open_currents

        key = (cfg.truth_files, cfg.truth_epoch, cfg.scenario.origin)
        if key not in _TRUTHS:
            _TRUTHS[key] = open_currents(list(cfg.truth_files), frame=cfg.scenario.origin, epoch=cfg.truth_epoch)
        return _TRUTHS[key]
    return make


def make_source(cfg: CampaignConfig) -> ForecastSource:
    """The forecast the planner sees, from the ``[forecast]`` table."""
    from simstack.planner.scenario import make_current

    fc = cfg.forecast
    if fc.kind == "persistence":
        from simstack.ocean.gridded import open_currents

        epoch = cfg.truth_epoch or str(truth_factory(cfg)().epoch)
        issues = []
        for f in fc.files:
            # each file is one steady map, issued at its own time on the truth's clock
            g = open_currents(f, frame=cfg.scenario.origin, epoch=epoch)
            issues.append(Issue(float(g.t_s[0]), (lambda g=g: g), Path(f).name))
        return IssuedForecasts(issues)
    if fc.kind == "error":
        return TruthWithError(truth_factory(cfg), time_shift_s=fc.time_shift_s, offset_m=fc.offset_m,
                              speed_factor=fc.speed_factor, noise_mps=fc.noise_mps, noise_scale_m=fc.noise_scale_m,
                              seed=fc.seed)
    def factory(spec: dict) -> Callable[[], Any]:
        if "files" in spec:  # a forecast product's files, on the truth's clock and the campaign's frame
            from simstack.ocean.gridded import open_currents

            epoch = cfg.truth_epoch or (str(truth_factory(cfg)().epoch) if cfg.truth_files else None)
            return lambda: open_currents(list(spec["files"]), frame=cfg.scenario.origin, epoch=epoch)
        return lambda: make_current(spec)

    return IssuedForecasts([Issue(i["issued_s"], factory(i["spec"]), i["label"], i["valid_from_s"], i["valid_to_s"])
                            for i in fc.issues])


def make_vehicle(name: str):
    from drivers import vehicle

    return getattr(vehicle, name)()


_TACTICS: dict[str, Any] = {}


def vehicle_tactics(cfg: CampaignConfig):
    """The tactical data the glider's lists are built with: measured on the vehicle as ``simstack paper`` does."""
    if cfg.tactics == "scenario":
        return cfg.scenario.tactics
    if (cfg.vehicle, cfg.climb_to_m, cfg.dive_to_m) not in _TACTICS:
        from simstack.glidersim.tactical import tactical_data
        from simstack.tactics import Tactics

        # the same test mission as simstack paper's measure_tactics(hours=6.0)
        key = (cfg.vehicle, cfg.climb_to_m, cfg.dive_to_m)
        r = tactical_data(make_vehicle(cfg.vehicle), climb_to_m=cfg.climb_to_m, dive_to_m=cfg.dive_to_m, hours=6.0)
        _TACTICS[key] = Tactics(v_sim_mps=float(r.v_true_mps), v_dr_mps=float(r.v_dr_mps),
                                        climb_to_m=float(r.climb_to_m), dive_to_m=float(r.dive_to_m))
    return _TACTICS[(cfg.vehicle, cfg.climb_to_m, cfg.dive_to_m)]


# ---------------------------------------------------------------------------
# state on disk
# ---------------------------------------------------------------------------

def check_folder(out: Path) -> None:
    """Before anything is planned or flown: ``out`` new or empty, and a folder simstack can create and write in
    (``UserError``, exit 2). Leaves nothing behind: the folder is made by :func:`prepare_folder`."""
    if out.exists() and out.is_dir() and any(out.iterdir()):
        raise UserError(f"{out}: campaign folder exists and is not empty (use --resume {out} to continue it, "
                        f"or another --out)")
    check_output_dir(out, "campaign folder", keep=False)


def prepare_folder(cfg: CampaignConfig, out: Path) -> None:
    """A new campaign folder with copies of the campaign and scenario files (what ``--resume`` reads)."""
    check_folder(out)
    import tomllib

    sname = tomllib.loads(cfg.text)["scenario"]
    sp = out / "config" / sname
    with writing(sp):
        sp.parent.mkdir(parents=True, exist_ok=True)
        sp.write_text(cfg.scenario_text, encoding="utf-8")
    with writing(out / "config" / "campaign.toml") as p:
        p.write_text(cfg.text, encoding="utf-8")
    write_meta(out, cfg)


def load_resume(out: Path) -> CampaignConfig:
    """The campaign of a folder written by :func:`prepare_folder` (the copies, not the user's files now)."""
    if not (out / "campaign.json").is_file() or not (out / "config" / "campaign.toml").is_file():
        raise UserError(f"{out}: not a campaign folder (no campaign.json / config/campaign.toml)")
    meta = read_meta(out)
    cfg = load_campaign(out / "config" / "campaign.toml", data_dir=meta["data_dir"])
    check_meta(meta, cfg, out)
    return cfg


def resume_states(cfg: CampaignConfig, out: Path) -> dict[str, dict]:
    """Every strategy's state in ``out`` checked before anything flies (a strategy with none starts afresh)."""
    states = {}
    for s in cfg.strategies:
        p = out / s.slug / "state.json"
        if p.exists():
            states[s.slug] = load_state(p, cfg, out)
    return states


# ---------------------------------------------------------------------------
# the loop
# ---------------------------------------------------------------------------

def preflight(cfg: CampaignConfig, source: ForecastSource, memo: dict | None = None) -> None:
    """What must hold before anything flies: a forecast at departure that covers the plan, a truth
    that covers the campaign, a goal the planner can reach. Raises ``UserError`` / ``CampaignFailed``."""
    from simstack.ocean.cf import CurrentsError
    from simstack.planner import NoPathError

    t0 = cfg.departure_s
    truth_lo, truth_hi = field_time_range(truth_factory(cfg)())
    if t0 < truth_lo or t0 + cfg.max_s > truth_hi:
        raise ForecastCoverageError(
            f"{cfg.path}: the truth covers field days {truth_lo / DAY_S:.3f} to {truth_hi / DAY_S:.3f}, but the "
            f"campaign needs days {t0 / DAY_S:.3f} to {(t0 + cfg.max_s) / DAY_S:.3f} (departure + max_days)")
    if not any(leg_needs_plan(s) for s in cfg.strategies):
        return
    fc = source.at(t0)
    fc.check_covers(t0, t0, "departure")
    try:
        lp = plan_from_fix(cfg.scenario, fc.field, cfg.scenario.start_m, t0, cfg.path_kind)
    except NoPathError as e:
        lo, hi = field_time_range(fc.field)
        if math.isfinite(hi):  # a file forecast: times past its end are impassable to the planner, not "currents"
            when = getattr(fc.field, "datetime", None)
            span = f" ({when(lo)}Z to {when(hi)}Z)" if callable(when) else ""
            raise ForecastCoverageError(
                f"{cfg.path}: forecast {fc.label} does not cover the plan at departure: it covers field days "
                f"{lo / DAY_S:.3f} to {hi / DAY_S:.3f}{span} and no route from the start reaches the goal inside that span (the planner does not extrapolate a current "
                f"file in time): {e}") from None
        raise CampaignFailed(f"{cfg.path}: no path from the start to the goal on the forecast at departure "
                             f"(unreachable goal): {e}") from None
    except CurrentsError as e:  # a file forecast asked outside its grid or time span while planning
        raise ForecastCoverageError(f"{cfg.path}: forecast {fc.label} does not cover the plan at departure: "
                                    f"{e}") from None
    fc.check_covers(t0, float(lp.path.t_s[-1]), "the plan at departure")
    if memo is not None:
        x, y = cfg.scenario.start_m
        memo[(id(fc.field), float(x), float(y), float(t0), cfg.path_kind)] = lp


def fly_strategy(cfg: CampaignConfig, strategy: Strategy, source: ForecastSource, out: Path, *,
                 resume: bool = False, say: Callable[[str], None] = lambda s: None,
                 memo: dict | None = None, live: Any = None, state: dict | None = None) -> StrategyResult:
    """Fly one strategy's campaign (or go on with it) in ``out/<slug>/``; return its result.

    ``memo``: plans and lists already made in this run, by (forecast, fix, time[, method]):
    the open loop's plan is the re-planned strategies' first, and the planner
    and list builder are deterministic, so they are made once. ``state``: the strategy's state as
    :func:`resume_states` checked it (else read and checked here with ``resume``). A file that cannot be
    written raises :class:`simstack.outfiles.OutputWriteError`; ``state.json`` then holds the last
    completed leg.
    """
    from simstack.guidance.lists import DRListFailed
    from simstack.ocean.cf import CurrentsError
    from simstack.planner import NoPathError

    memo = {} if memo is None else memo
    sdir = out / strategy.slug
    with writing(sdir):
        sdir.mkdir(parents=True, exist_ok=True)
    spath = sdir / "state.json"
    if state is None:
        state = load_state(spath, cfg, out) if resume and spath.exists() else fresh_state(cfg)
    st = state
    for d in sdir.glob("leg*"):  # legs past the state did not finish: flown again
        if d.is_dir() and int(d.name[3:]) > len(st["legs"]):
            shutil.rmtree(d)
    tac, vehicle, truth = vehicle_tactics(cfg), make_vehicle(cfg.vehicle), truth_factory(cfg)
    every = surfacing_for(strategy, cfg.surface_every_s)
    while not st["done"]:
        leg = len(st["legs"]) + 1
        ldir = sdir / f"leg{leg:02d}"
        with writing(ldir):
            ldir.mkdir(parents=True, exist_ok=True)
        info: dict[str, Any] = {"leg": leg, "start_t_s": st["t_s"], "start_fix_m": [st["fix_x_m"], st["fix_y_m"]]}
        try:
            lm, plan_s, list_s = leg_steps.plan_and_list(cfg, strategy, source, st, leg, ldir, memo, tac, every,
                                                         info)
        except (NoPathError, DRListFailed, ForecastCoverageError, CurrentsError) as e:
            st |= {"done": True, "end_reason": f"leg {leg}: {type(e).__name__}: {e}"}
            shutil.rmtree(ldir)
            write_state(spath, st)
            break
        leg_steps.write_lists(strategy, lm, ldir)
        t = time.perf_counter()
        try:
            res = leg_steps.fly_leg(cfg, strategy, st, leg, ldir, lm, vehicle, truth, live)
        except CurrentsError as e:  # e.g. the glider flew out of the truth's files: the leg is lost, say where
            st |= {"done": True, "end_reason": f"leg {leg}: the truth has no current where the glider went: {e}"}
            write_state(spath, st)
            break
        timings = {"planning_s": plan_s, "listing_s": list_s, "flying_s": time.perf_counter() - t}
        leg_steps.save_flight(res, cfg.scenario.origin, st["t_s"], ldir)
        leg_t = leg_steps.account(cfg, strategy, st, leg, res, info, out, lm, timings)
        write_state(spath, st)
        say(f"  {strategy.name}: leg {leg} {leg_t / 3600:.1f} h, fix {st['legs'][-1]['fix_to_goal_m'] / 1000:.2f} km "
            "from the goal" + (f"; {st['end_reason']}" if st["done"] else ""))
    return result_of(strategy, st)


def kept_on_disk(cfg: CampaignConfig, out: Path) -> str:
    """What a campaign that stopped on a write error leaves complete: each strategy's legs in its state.json."""
    parts = []
    for s in cfg.strategies:
        p = out / s.slug / "state.json"
        try:
            st = load_state(p, cfg, out) if p.exists() else None
        except UserError:
            st = None
        n = len(st["legs"]) if st else 0
        parts.append(f"{s.name}: {n} leg{'s' if n != 1 else ''} complete" + (" (done)" if st and st["done"] else ""))
    return "; ".join(parts)


def result_of(strategy: Strategy, st: dict) -> StrategyResult:
    legs = st["legs"]
    return StrategyResult(
        name=strategy.name, arrived=bool(st["arrived"]),
        arrival_error_m=float(st.get("arrival_error_m", math.nan)),
        travel_time_d=float(st["t_s"]) / DAY_S, surfacings=int(st["surfacings"]),
        replans=max(0, int(st["plans"]) - 1), distance_km=float(st["distance_m"]) / 1000.0,
        end_reason=st["end_reason"], legs=legs,
        planning_s=sum(leg.get("planning_s", 0.0) for leg in legs),
        flying_s=sum(leg.get("flying_s", 0.0) for leg in legs),
        listing_s=sum(leg.get("listing_s", 0.0) for leg in legs))


def run_campaign(cfg: CampaignConfig, out: str | Path, *, resume: bool = False,
                 say: Callable[[str], None] = lambda s: None, live: Any = None) -> CampaignResult:
    """Fly every strategy of ``cfg`` into the campaign folder ``out`` (new, or ``resume`` an old one).

    ``live``: a :class:`simstack.telemetry.foxglove.FoxgloveView` (``--foxglove``) that every leg of
    every strategy is served to, each strategy on ``simstack/campaign/<strategy>/...``."""
    if live is not None:  # every strategy's channels advertised at once: an app subscribes before they fly
        for s in cfg.strategies:
            live.use_glider(f"campaign/{s.slug}")
    out = Path(out)
    t0 = time.perf_counter()
    source = make_source(cfg)
    memo: dict = {}
    t = time.perf_counter()
    states: dict[str, dict] = {}
    if resume:
        states = resume_states(cfg, out)  # every state checked before any strategy flies
        check_output_dir(out, "campaign folder")
    else:
        check_folder(out)
        preflight(cfg, source, memo)
        prepare_folder(cfg, out)
    pre = time.perf_counter() - t
    results = []
    for s in cfg.strategies:
        say(f"{s.name} ({s.guidance}{' ' + s.method if s.guidance != 'straight' else ''}, "
            f"{'re-planned every surfacing' if s.replan and s.guidance != 'straight' else 'open loop' if s.guidance != 'straight' else 'goto the goal'})")
        results.append(fly_strategy(cfg, s, source, out, resume=resume, say=say, memo=memo, live=live,
                                    state=states.get(s.slug) if resume else None))
    return CampaignResult(cfg, out, results, time.perf_counter() - t0, pre, source.describe())
