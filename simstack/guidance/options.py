"""The options ``dr-list`` and ``simple-sim`` share: origin, scenario, field, tactics, step control,
and the units and files they print to. Apart from the commands so that each reads alone.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from simstack.errors import UserError
from simstack.geo import LocalFrame
from simstack.guidance.common import GuidanceError
from simstack.guidance.simple_sim import DEFAULT_STEP_CONTROL, StepControl
from simstack.ocean.factory import FIELD_HELP, is_file_spec, make_field
from simstack.tactics import PAPER_DIMENSIONLESS, PAPER_TABLE11, Tactics


#: Tactics that go with the paper's fields when no option says otherwise.
_PAPER_BASE = {"paper_3d_jet": PAPER_TABLE11, "dimensional_jet": PAPER_TABLE11, "meandering_jet": PAPER_DIMENSIONLESS}

def parse_origin(text: str | None) -> LocalFrame | None:
    if text is None:
        return None
    from simstack.geo import parse_latlon

    return LocalFrame(*parse_latlon(text, "--origin", example="36.0,-70.0"))


def _scenario(args):
    """(field, tactics, origin) from --scenario FILE, if given (simstack.planner.scenario)."""
    if not getattr(args, "scenario", None):
        return None
    try:
        from simstack.planner import scenario as sc  # noqa: WPS433 (optional, planner-owned)
    except ImportError:
        raise UserError("--scenario needs simstack.planner.scenario, which this installation lacks; "
                        "give --field and the tactics options instead") from None
    loader = getattr(sc, "load_scenario", None)
    if loader is None:
        raise UserError("simstack.planner.scenario has no load_scenario(); give --field and tactics options")
    try:
        s = loader(args.scenario)
    except (OSError, ValueError) as e:
        raise UserError(str(e)) from None
    make = getattr(s, "make_field", None)
    field = make() if callable(make) else getattr(s, "field", None)
    tactics = getattr(s, "tactics", None)
    origin = getattr(s, "origin", None)
    if field is None or tactics is None:
        raise UserError(f"{args.scenario}: the scenario does not define a current field and tactics")
    return field, tactics, origin


def _scenario_field_name(args) -> str:
    """The scenario's field as a --field name when it is one of ours with the paper's parameters."""
    from simstack.planner import scenario as sc

    cur = getattr(sc.load_scenario(args.scenario), "current", {}) or {}
    model = cur.get("model")
    if set(cur) == {"model"} and model in _PAPER_BASE:
        return model
    return f"scenario {Path(args.scenario).name}"


def _tactics(args, base: Tactics | None) -> Tactics:
    vals = {}
    for name, attr in (("v_sim", "v_sim_mps"), ("v_dr", "v_dr_mps"), ("climb_to", "climb_to_m"), ("dive_to", "dive_to_m")):
        v = getattr(args, name, None)
        if v is None and base is not None:
            v = getattr(base, attr)
        vals[attr] = v
    if vals["v_sim_mps"] is None:
        raise UserError("give the simulation speed --v-sim (m/s), or a --field with paper defaults, or --scenario")
    if vals["v_dr_mps"] is None:
        vals["v_dr_mps"] = vals["v_sim_mps"]
    vals["climb_to_m"] = 0.0 if vals["climb_to_m"] is None else vals["climb_to_m"]
    vals["dive_to_m"] = vals["climb_to_m"] if vals["dive_to_m"] is None else vals["dive_to_m"]
    try:
        return Tactics(**vals)
    except ValueError as e:
        raise UserError(f"tactics: {e}") from None


def field_tactics_origin(args, path_meta: dict | None = None):
    """Resolve field, tactics and origin.

    Precedence: explicit options > --scenario > the speeds a planned path
    file records (``# v_sim_mps`` / ``# v_dr_mps``) > the paper's tactics for
    the paper's fields.
    """
    sc = _scenario(args)
    o = parse_origin(args.origin)
    if sc is not None:
        field, base, origin = sc
        if args.field is not None:
            field = make_field(args.field, frame=o or origin)
    else:
        name = args.field or "paper_3d_jet"
        meta = path_meta or {}
        origin = None
        if "origin_lat_deg" in meta and "origin_lon_deg" in meta:  # a path planned on a current file
            try:
                origin = LocalFrame(float(meta["origin_lat_deg"]), float(meta["origin_lon_deg"]))
            except ValueError as e:
                raise UserError(f"{getattr(args, 'path', 'path')}: '# origin_lat_deg/_lon_deg': {e}") from None
        if is_file_spec(name) and (o or origin) is None:
            raise UserError(f"--field {name}: a current file needs the lat/lon of the local x/y origin: "
                            "add --origin LAT,LON (or a --scenario with one)")
        field = make_field(name, frame=o or origin)
        base = _PAPER_BASE.get(name)
        if "v_sim_mps" in meta and "v_dr_mps" in meta:
            try:
                vs, vd = float(meta["v_sim_mps"]), float(meta["v_dr_mps"])
                base = Tactics(vs, vd, base.climb_to_m if base else 0.0, base.dive_to_m if base else 0.0)
            except ValueError as e:
                raise UserError(f"{args.path}: the path's '# v_sim_mps' / '# v_dr_mps' lines: {e}") from None
    tactics = _tactics(args, base)
    return field, tactics, (o if o is not None else origin)


def step_control(args) -> StepControl:
    d = DEFAULT_STEP_CONTROL
    try:
        return StepControl(h0=args.h0 if args.h0 is not None else d.h0,
                           h_min=args.h_min if args.h_min is not None else d.h_min,
                           h_max=args.h_max if args.h_max is not None else d.h_max,
                           eps=args.eps if args.eps is not None else d.eps,
                           tau=args.tau if args.tau is not None else d.tau)
    except GuidanceError as e:
        raise UserError(str(e)) from None


def _add_field_options(p: argparse.ArgumentParser, list_input: bool = False) -> None:
    from simstack.limits import DEPTH_M, STEP_EPS, STEP_FRACTION, STEP_TAU, VEHICLE_SPEED_MPS, arg

    g = p.add_argument_group("ocean and vehicle (defaults: the paper's Table XI for paper_3d_jet)")
    g.add_argument("--scenario", metavar="FILE", help="scenario TOML (field, tactics, origin); options below override it")
    g.add_argument("--field", metavar="NAME", help=FIELD_HELP + " (default paper_3d_jet)")
    g.add_argument("--v-sim", type=arg(VEHICLE_SPEED_MPS), metavar="M/S",
                   help="speed the glider really makes through water (Table XI: 0.382)")
    g.add_argument("--v-dr", type=arg(VEHICLE_SPEED_MPS), metavar="M/S",
                   help="speed the glider's dead reckoning believes (Table XI: 0.342)"
                   + ("; default: the list's own" if list_input else ""))
    g.add_argument("--climb-to", type=arg(DEPTH_M), metavar="M", help="depth the glider turns up at (Table XI: 2.52)")
    g.add_argument("--dive-to", type=arg(DEPTH_M), metavar="M", help="depth the glider turns down at (Table XI: 102.48)")
    g.add_argument("--origin", metavar="LAT,LON",
                   help="lat/lon (decimal degrees) of the local x/y origin, for the .ma file and lat/lon output")
    a = p.add_argument_group("Simple Simulator accuracy (Table III / eq 5)")
    d = DEFAULT_STEP_CONTROL
    a.add_argument("--eps", type=arg(STEP_EPS), help=f"velocity error tolerance, m/s (default {d.eps})")
    a.add_argument("--h0", type=arg(STEP_FRACTION), help=f"first step, fraction of a dive interval (default {d.h0})")
    a.add_argument("--h-min", type=arg(STEP_FRACTION), help=f"smallest step (default {d.h_min})")
    a.add_argument("--h-max", type=arg(STEP_FRACTION), help=f"largest step (default {d.h_max})")
    a.add_argument("--tau", type=arg(STEP_TAU), help=f"safety factor in (0, 1] (default {d.tau})")


def _labels(field) -> tuple[str, str]:
    """(length unit, time unit) to print after numbers: blank for the dimensionless jet."""
    from simstack.ocean import MeanderingJet

    return ("", "") if isinstance(field, MeanderingJet) else (" m", " s")


def _check_units(where: str, meta: dict, field) -> None:
    """Refuse a dimensionless path in a dimensional field (or the reverse): the numbers would be nonsense."""
    from simstack.ocean import MeanderingJet, UniformCurrent

    units = str(meta.get("units", "")).strip().lower()
    if not units or isinstance(field, UniformCurrent):
        return
    path_dimless = units.startswith("dimensionless")
    field_dimless = isinstance(field, MeanderingJet)
    if path_dimless != field_dimless:
        raise UserError(f"{where}: the path is in {'dimensionless units' if path_dimless else 'metres and seconds'} "
                        f"but the field {field!r} is {'dimensionless' if field_dimless else 'in m and s'}; "
                        "choose the matching --field or --scenario")


def _out(path: str | None, text: str) -> None:
    if path is None:
        return
    if path == "-":
        sys.stdout.write(text)
        return
    try:
        Path(path).write_text(text, encoding="utf-8")
    except OSError as e:
        raise UserError(f"{path}: cannot write: {e.strerror}") from None
