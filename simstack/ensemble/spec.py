"""Ensemble spec files: what the members of an ensemble share and what each one varies.

One small TOML file (``missions/ensemble_table11.toml`` is the paper's
Table XI) names the scenario to plan, the simulator that flies each member,
and the quantities that vary from member to member. A varied quantity is a
number (every member the same) or an inline table naming how it is drawn::

    cd0 = 0.15                                  # every member
    cd0 = { normal = [0.15, 0.005] }            # mean, standard deviation
    delay_h = { uniform = [-2.0, 2.0] }         # low, high
    current_correction = { cycle = [false, true] }   # member i takes value i mod n
    current_correction = { choice = [false, true] }  # drawn at random

Member ``i`` draws with ``numpy.random.default_rng([seed, i])`` in a fixed
order, so its inputs do not depend on how many members the ensemble has
(``--members 128`` after a 64-member run keeps the first 64 as they were:
``--resume`` reuses them).

Why a file and not options: the ensemble is a study a pilot repeats and
sends to others; the file is its record (it is copied into the output
directory beside the Dataset).
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from simstack.errors import UserError
from simstack.limits import WATER_DEPTH_M
from simstack.textio import TomlLocator, load_toml

FORMAT = "simstack-ensemble-1"
SIMULATORS = ("glider", "simple")
PRESETS = ("paper_glider", "comet")
DISTRIBUTIONS = ("normal", "uniform", "cycle", "choice")
#: DR angle of attack key (the flight software's u_angle_of_attack, given in degrees).
DR_AOA_KEY = "dr_angle_of_attack_deg"


class SpecError(UserError):
    """An ensemble spec that cannot be used; the message names file, line and key."""


@dataclass(frozen=True)
class Varied:
    """One quantity of the spec: a constant or a distribution (``kind`` in DISTRIBUTIONS or "constant")."""

    kind: str
    values: tuple[Any, ...]

    def draw(self, rng: np.random.Generator, member: int) -> Any:
        """This member's value. Every kind consumes one random number, so later draws do not shift."""
        u = rng.random()
        if self.kind == "constant":
            return self.values[0]
        if self.kind == "uniform":
            lo, hi = self.values
            return float(lo + (hi - lo) * u)
        if self.kind == "normal":
            mean, sd = self.values
            return float(mean + sd * math.sqrt(2.0) * _erfinv(2.0 * u - 1.0))
        if self.kind == "cycle":
            return self.values[member % len(self.values)]
        return self.values[min(int(u * len(self.values)), len(self.values) - 1)]  # choice

    @property
    def varies(self) -> bool:
        if self.kind == "constant":
            return False
        if self.kind in ("normal",):
            return self.values[1] != 0
        if self.kind == "uniform":
            return self.values[0] != self.values[1]
        return len(set(self.values)) > 1


def _erfinv(y: float) -> float:
    """Inverse error function (scipy's), so a normal draw is one uniform number (see Varied.draw)."""
    from scipy.special import erfinv

    return float(erfinv(min(max(y, -1.0 + 1e-16), 1.0 - 1e-16)))


@dataclass(frozen=True)
class ForecastPerturbation:
    """How far the truth each member flies in is from the forecast the plan was made on.

    ``phase_sd_rad``: standard deviation of the jet's phase theta (eq 14);
    ``amplitude_sd``: relative standard deviation of its meander amplitude B0;
    ``noise_mps``: rms speed of a random, divergence-free, depth-independent
    current added to the jet (``noise_modes`` travelling stream-function modes
    of wavelength ``noise_wavelength_km`` and period ``noise_period_d``).
    All zero: every member flies in the forecast itself.
    """

    phase_sd_rad: float = 0.0
    amplitude_sd: float = 0.0
    noise_mps: float = 0.0
    noise_modes: int = 8
    noise_wavelength_km: float = 80.0
    noise_period_d: float = 3.0

    @property
    def any(self) -> bool:
        return bool(self.phase_sd_rad or self.amplitude_sd or self.noise_mps)

    def scaled(self, factor: float) -> "ForecastPerturbation":
        """The same perturbation ``factor`` times as large (phase, amplitude and noise)."""
        return dataclasses.replace(self, phase_sd_rad=self.phase_sd_rad * factor,
                                   amplitude_sd=self.amplitude_sd * factor, noise_mps=self.noise_mps * factor)


@dataclass(frozen=True)
class EnsembleSpec:
    """A validated ensemble spec (SI units inside; see the module docstring for the file)."""

    name: str
    description: str
    scenario: Path
    simulator: str
    members: int
    seed: int
    path: str
    method: str
    tactics: str
    max_hours: float | None
    arrival_radius_m: float
    water_depth_m: float
    record_every: int
    forecast: ForecastPerturbation
    delay_h: Varied
    start_dx_m: Varied
    start_dy_m: Varied
    preset: str
    vehicle: dict[str, Varied] = field(default_factory=dict)
    current_correction: Varied = Varied("constant", (False,))
    source: Path | None = None
    text: str = ""

    def member_inputs(self, n: int | None = None) -> list[dict[str, Any]]:
        """The inputs of members 0 .. n-1 (default: ``members``), each a plain dict (JSON-able)."""
        n = self.members if n is None else int(n)
        out = []
        for i in range(n):
            rng = np.random.default_rng([self.seed, i])
            f = self.forecast
            d: dict[str, Any] = {
                "member": i,
                "perturbation_seed": int(rng.integers(0, 2**31 - 1)),
                "phase_offset_rad": float(rng.normal(0.0, f.phase_sd_rad)) if f.phase_sd_rad else 0.0,
                "amplitude_factor": float(1.0 + rng.normal(0.0, f.amplitude_sd)) if f.amplitude_sd else 1.0,
                "delay_s": 3600.0 * float(self.delay_h.draw(rng, i)),
                "start_dx_m": float(self.start_dx_m.draw(rng, i)),
                "start_dy_m": float(self.start_dy_m.draw(rng, i)),
                "current_correction": bool(self.current_correction.draw(rng, i)),
                "vehicle": {k: float(v.draw(rng, i)) for k, v in sorted(self.vehicle.items())},
            }
            out.append(d)
        return out


# ---------------------------------------------------------------------------- reading

_Reader = TomlLocator  # errors say file:line [table] key: what was expected


def _number(r: _Reader, t: dict, table: str | None, key: str, default: float | None, *, positive: bool = False,
            nonneg: bool = False, integer: bool = False) -> Any:
    if key not in t:
        if default is None:
            raise r.error(table, key, "missing")
        return default
    v = t[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or (integer and not isinstance(v, int)):
        raise r.error(table, key, f"expected {'an integer' if integer else 'a number'}, got {v!r}")
    if not math.isfinite(v) or (positive and v <= 0) or (nonneg and v < 0):
        raise r.error(table, key, f"expected a {'positive' if positive else 'non-negative' if nonneg else 'finite'} "
                                  f"number, got {v!r}")
    return v


def _choice(r: _Reader, t: dict, table: str | None, key: str, options: tuple[str, ...], default: str) -> str:
    v = t.get(key, default)
    if v not in options:
        raise r.error(table, key, f"expected one of {', '.join(options)}, got {v!r}")
    return v


def _varied(r: _Reader, t: dict, table: str, key: str, default: Any, *, boolean: bool = False) -> Varied:
    """A constant or ``{ normal | uniform | cycle | choice = [...] }``."""
    v = t.get(key, default)
    kind_word = "true or false" if boolean else "a number"

    def scalar(x: Any) -> Any:
        if boolean:
            if not isinstance(x, bool):
                raise r.error(table, key, f"expected {kind_word}, got {x!r}")
            return x
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise r.error(table, key, f"expected a finite number, got {x!r}")
        return float(x)

    if not isinstance(v, dict):
        return Varied("constant", (scalar(v),))
    if len(v) != 1 or next(iter(v)) not in DISTRIBUTIONS:
        raise r.error(table, key, f"expected {kind_word} or one of {{ {' | '.join(DISTRIBUTIONS)} = [...] }}, got {v!r}")
    kind, vals = next(iter(v.items()))
    if not isinstance(vals, list) or not vals:
        raise r.error(table, key, f"{kind}: expected a list, got {vals!r}")
    vals = tuple(scalar(x) for x in vals)
    if kind in ("normal", "uniform"):
        if boolean:
            raise r.error(table, key, f"{kind} needs numbers; use cycle or choice for true/false")
        if len(vals) != 2:
            raise r.error(table, key, f"{kind}: expected 2 numbers [{'mean, sd' if kind == 'normal' else 'low, high'}], "
                                      f"got {len(vals)}")
        if kind == "normal" and vals[1] < 0:
            raise r.error(table, key, f"normal: the standard deviation must be >= 0, got {vals[1]}")
        if kind == "uniform" and vals[1] < vals[0]:
            raise r.error(table, key, f"uniform: expected [low, high] with low <= high, got {list(vals)}")
    return Varied(kind, vals)


def _check_aoa(r: _Reader, v: Varied) -> None:
    """The DR angle of attack (deg) within u_angle_of_attack's range: every value it can take (a normal
    distribution's mean), so a member is not flown only to be refused by the flight software."""
    from simstack.control.sensor_ranges import sensor_limit

    lim = sensor_limit("u_angle_of_attack")
    for x in v.values[:1] if v.kind == "normal" else v.values:
        if not lim.ok(math.radians(x)):
            raise r.error("vehicle", DR_AOA_KEY, f"expected {math.degrees(lim.lo):.4g} to {math.degrees(lim.hi):.4g} "
                                                 f"deg (u_angle_of_attack: {lim.why}), got {x:g}")


def _unknown(r: _Reader, t: dict, table: str | None, known: set[str]) -> None:
    for k in t:
        if k not in known:
            raise r.error(table, k, f"unknown key (known: {', '.join(sorted(known))})")


def load_spec(path: str | Path) -> EnsembleSpec:
    """Read and validate an ensemble spec; raises :class:`SpecError` (file:line, key, what was expected)."""
    path = Path(path)
    data, text = load_toml(path, SpecError)
    r = _Reader(path, text, SpecError)
    top = {"format", "name", "description", "scenario", "simulator", "members", "seed", "path", "method",
           "tactics", "max_hours", "arrival_radius_km", "water_depth_m", "record_every",
           "forecast", "departure", "start", "vehicle", "guidance"}
    _unknown(r, data, None, top)
    if data.get("format") != FORMAT:
        raise r.error(None, "format", f"expected \"{FORMAT}\", got {data.get('format')!r}")
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not re.match(r"^[A-Za-z0-9_\-]{1,64}$", name):
        raise r.error(None, "name", f"expected 1-64 letters, digits, '_' or '-', got {name!r}")
    scenario = _scenario_file(r, data, path)
    simulator = _choice(r, data, None, "simulator", SIMULATORS, "glider")
    members = _number(r, data, None, "members", 16, positive=True, integer=True)
    seed = _number(r, data, None, "seed", 0, nonneg=True, integer=True)
    which = _choice(r, data, None, "path", ("unsmoothed", "smoothed"), "unsmoothed")
    method = _choice(r, data, None, "method", ("CALC", "SIM", "OPT"), "OPT")
    tactics = _choice(r, data, None, "tactics", ("measured", "scenario"), "measured")
    max_hours = _number(r, data, None, "max_hours", 0.0, nonneg=True)
    radius = _number(r, data, None, "arrival_radius_km", 5.0, positive=True)
    depth = _number(r, data, None, "water_depth_m", 4000.0, positive=True)
    if not WATER_DEPTH_M.ok(depth):  # the limit simstack run --water-depth has
        raise r.error(None, "water_depth_m", WATER_DEPTH_M.expected(depth))
    record_every = _number(r, data, None, "record_every", 15, positive=True, integer=True)
    forecast = _forecast(r, _table(r, data, "forecast"))
    dep = _table(r, data, "departure")
    _unknown(r, dep, "departure", {"delay_h"})
    st = _table(r, data, "start")
    _unknown(r, st, "start", {"x_offset_m", "y_offset_m"})
    preset, vehicle = _vehicle(r, _table(r, data, "vehicle"))
    gd = _table(r, data, "guidance")
    _unknown(r, gd, "guidance", {"current_correction"})
    cc = _varied(r, gd, "guidance", "current_correction", False, boolean=True)
    if simulator == "simple":
        _check_simple(r, vehicle, cc)
    return EnsembleSpec(
        name=name, description=str(data.get("description", "")), scenario=scenario, simulator=simulator,
        members=int(members), seed=int(seed), path=which, method=method, tactics=tactics,
        max_hours=float(max_hours) or None, arrival_radius_m=1000.0 * float(radius), water_depth_m=float(depth),
        record_every=int(record_every), forecast=forecast,
        delay_h=_varied(r, dep, "departure", "delay_h", 0.0),
        start_dx_m=_varied(r, st, "start", "x_offset_m", 0.0),
        start_dy_m=_varied(r, st, "start", "y_offset_m", 0.0),
        preset=preset, vehicle=vehicle, current_correction=cc, source=path, text=text,
    )


def _scenario_file(r: _Reader, data: dict, path: Path) -> Path:
    """The scenario the members fly, relative to the spec file."""
    scen = data.get("scenario")
    if not isinstance(scen, str) or not scen:
        raise r.error(None, "scenario", "expected the scenario file (relative to this file), e.g. \"table11.toml\"")
    scenario = (path.parent / scen) if not Path(scen).is_absolute() else Path(scen)
    if not scenario.is_file():
        raise r.error(None, "scenario", f"no such scenario file {scenario}")
    return scenario


def _table(r: _Reader, data: dict, name: str) -> dict:
    """An optional top-level table (``{}`` when absent)."""
    t = data.get(name, {})
    if not isinstance(t, dict):
        raise r.error(None, name, f"expected a table [{name}]")
    return t


def _forecast(r: _Reader, f: dict) -> ForecastPerturbation:
    """[forecast]: how each member's forecast differs from the truth (all zero: a perfect forecast)."""
    _unknown(r, f, "forecast", {f.name for f in dataclasses.fields(ForecastPerturbation)})
    return ForecastPerturbation(
        phase_sd_rad=float(_number(r, f, "forecast", "phase_sd_rad", 0.0, nonneg=True)),
        amplitude_sd=float(_number(r, f, "forecast", "amplitude_sd", 0.0, nonneg=True)),
        noise_mps=float(_number(r, f, "forecast", "noise_mps", 0.0, nonneg=True)),
        noise_modes=int(_number(r, f, "forecast", "noise_modes", 8, positive=True, integer=True)),
        noise_wavelength_km=float(_number(r, f, "forecast", "noise_wavelength_km", 80.0, positive=True)),
        noise_period_d=float(_number(r, f, "forecast", "noise_period_d", 3.0, positive=True)),
    )


def _vehicle(r: _Reader, veh: dict) -> tuple[str, dict[str, Varied]]:
    """[vehicle]: a preset and any of its numbers varied per member (the DR angle of attack checked)."""
    preset = _choice(r, veh, "vehicle", "preset", PRESETS, "paper_glider")
    from drivers.vehicle import VehicleConfig

    numeric = {fl.name for fl in dataclasses.fields(VehicleConfig)
               if fl.type in ("float", "float | None") and fl.name != "name"}
    _unknown(r, veh, "vehicle", numeric | {"preset", DR_AOA_KEY})
    vehicle = {k: _varied(r, veh, "vehicle", k, None) for k in veh if k != "preset"}
    if DR_AOA_KEY in vehicle:
        _check_aoa(r, vehicle[DR_AOA_KEY])
    return preset, vehicle


def _check_simple(r: _Reader, vehicle: dict, cc: Varied) -> None:
    """The Simple Simulator has no vehicle and no current correction: varying them there is an error."""
    glider_only = [k for k in vehicle] + (["current_correction"] if cc.varies or cc.values[0] else [])
    if glider_only:
        table_name = "vehicle" if vehicle else "guidance"
        raise r.error(table_name, glider_only[0], "the Simple Simulator has no vehicle model or current "
                                                  "correction: vary it with simulator = \"glider\"")
