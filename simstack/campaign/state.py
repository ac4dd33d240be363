"""A campaign's progress on disk: ``DIR/campaign.json`` and each strategy's ``DIR/<strategy>/state.json``.

Why a module: ``--resume`` trusts these files to go on where a killed run stopped, so what they must hold is
written down once, here, and checked before anything flies. A state that is truncated, of the wrong types,
missing a key, or written by another campaign (its ``config_sha`` is not this folder's) is refused with one
line naming the file, what was expected and how to go on (exit 2), not flown from: a campaign's legs are
hours of simulated flight a pilot has looked at, and silently flying a strategy again from its start would
replace them. Deleting the named file is the pilot's explicit "fly this strategy again"; a leg folder
past the state is a leg that did not finish and is flown again anyway. Writes are
:func:`simstack.outfiles.atomic_write_json`: a kill or a full disk leaves the old state or the new one.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

from simstack.errors import UserError
from simstack.outfiles import atomic_write_json

STATE_FORMAT = "simstack-campaign-state-1"

#: the keys every state holds, by kind (m_water_vx/vy may be NaN: a leg without a fix has no estimate)
_NUMBERS = ("t_s", "x_m", "y_m", "fix_x_m", "fix_y_m", "distance_m", "m_water_vx", "m_water_vy")
_FINITE = ("t_s", "x_m", "y_m", "fix_x_m", "fix_y_m", "distance_m")
_COUNTS = ("surfacings", "plans")
_FLAGS = ("done", "arrived")


def config_sha(cfg: Any) -> str:
    """The campaign's identity: its campaign and scenario text (a state of another campaign differs)."""
    return hashlib.sha256((cfg.text + "\0" + cfg.scenario_text).encode("utf-8")).hexdigest()[:16]


def fresh_state(cfg: Any) -> dict:
    x, y = cfg.scenario.start_m
    return {"format": STATE_FORMAT, "config_sha": config_sha(cfg), "t_s": 0.0, "x_m": float(x), "y_m": float(y),
            "fix_x_m": float(x), "fix_y_m": float(y), "legs": [], "done": False, "arrived": False,
            "end_reason": "", "surfacings": 0, "plans": 0, "distance_m": 0.0, "m_water_vx": 0.0,
            "m_water_vy": 0.0}


def write_state(path: Path, st: dict) -> None:
    """Atomic (temp file, fsync, rename): a kill leaves the old file or the new one, never half of one."""
    atomic_write_json(path, st, indent=1, allow_nan=True)


def _how_on(path: Path, out: Path) -> str:
    return (f"delete {path} to fly that strategy again from its start, or run the campaign file again "
            f"without --resume, with another --out than {out}")


def _read_json(path: Path, expected: str, how_on: str) -> Any:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise UserError(f"{path}: cannot read ({e.strerror or e}); {how_on}") from None
    except UnicodeDecodeError:
        raise UserError(f"{path}: not UTF-8 text; expected {expected}; {how_on}") from None
    try:
        return json.loads(text)
    except ValueError as e:
        what = "empty" if not text.strip() else f"not valid JSON (truncated or damaged: {e})"
        raise UserError(f"{path}: {what}; expected {expected}; {how_on}") from None


def _state_problem(st: Any, cfg: Any) -> str | None:
    """Why ``st`` is not a state of this campaign, or None."""
    if not isinstance(st, dict):
        return f"holds a JSON {type(st).__name__}, not an object"
    if st.get("format") != STATE_FORMAT:
        return f"format is {st.get('format')!r}, not {STATE_FORMAT!r}"
    if "config_sha" in st and st["config_sha"] != config_sha(cfg):  # states before 0.x hold none
        return (f"was written by another campaign (config_sha {st['config_sha']!r}, this folder's "
                f"campaign is {config_sha(cfg)!r})")
    for k in _NUMBERS + _COUNTS + _FLAGS + ("legs", "end_reason"):
        if k not in st:
            return f"has no {k!r}"
    for k in _NUMBERS:
        if isinstance(st[k], bool) or not isinstance(st[k], (int, float)):
            return f"{k!r} is {st[k]!r}, not a number"
        if k in _FINITE and not math.isfinite(st[k]):
            return f"{k!r} is {st[k]!r}, not a finite number"
    for k in _COUNTS:
        if isinstance(st[k], bool) or not isinstance(st[k], int) or st[k] < 0:
            return f"{k!r} is {st[k]!r}, not a count (0, 1, 2, ...)"
    for k in _FLAGS:
        if not isinstance(st[k], bool):
            return f"{k!r} is {st[k]!r}, not true or false"
    if not isinstance(st["end_reason"], str):
        return f"'end_reason' is {st['end_reason']!r}, not text"
    if not isinstance(st["legs"], list):
        return f"'legs' is {st['legs']!r}, not a list"
    if not 0.0 <= st["t_s"] <= cfg.max_s + 3600.0:  # the last leg may end a surfacing past max_days
        return f"'t_s' {st['t_s']!r} s lies outside the campaign's 0 to {cfg.max_s:g} s"
    for i, leg in enumerate(st["legs"], start=1):
        if not isinstance(leg, dict) or leg.get("leg") != i:
            return f"legs[{i - 1}] is not leg {i}"
        if not isinstance(leg.get("start_t_s"), (int, float)) or not isinstance(leg.get("leg_time_s"), (int, float)):
            return f"leg {i} has no start_t_s / leg_time_s numbers"
    return None


def load_state(path: Path, cfg: Any, out: Path) -> dict:
    """The state at ``path`` if it is one of this campaign and its completed legs are on disk; else UserError."""
    how_on = _how_on(path, out)
    expected = f"the {STATE_FORMAT} JSON simstack writes after each completed leg"
    st = _read_json(path, expected, how_on)
    why = _state_problem(st, cfg)
    if why is not None:
        raise UserError(f"{path}: {why}; expected {expected} of campaign {cfg.name!r}; {how_on}")
    for leg in st["legs"]:
        d = path.parent / f"leg{leg['leg']:02d}"
        for f in ("leg.json", "flight.npz"):
            if not (d / f).is_file():
                raise UserError(f"{path}: leg {leg['leg']} is complete in the state but {d / f} is missing; "
                                f"{how_on}")
        _read_json(d / "leg.json", "the leg's record simstack writes when the leg is flown", how_on)
    return st


def write_meta(out: Path, cfg: Any) -> None:
    atomic_write_json(out / "campaign.json", {
        "format": STATE_FORMAT, "name": cfg.name, "source": str(cfg.path),
        "data_dir": str(Path(cfg.path).resolve().parent), "config_sha": config_sha(cfg),
        "strategies": [s.slug for s in cfg.strategies]}, indent=1)


def read_meta(out: Path) -> dict:
    """``DIR/campaign.json`` checked: an object of this format with a data_dir (text) and strategies."""
    path = out / "campaign.json"
    how_on = f"run the campaign file again without --resume, with another --out than {out}"
    expected = f"the {STATE_FORMAT} JSON simstack writes when a campaign begins"
    meta = _read_json(path, expected, how_on)
    if not isinstance(meta, dict) or meta.get("format") != STATE_FORMAT:
        raise UserError(f"{path}: not a campaign folder's record (format "
                        f"{meta.get('format') if isinstance(meta, dict) else type(meta).__name__!r}); "
                        f"expected {expected}; {how_on}")
    for k, t in (("data_dir", str), ("name", str), ("strategies", list)):
        if not isinstance(meta.get(k), t):
            raise UserError(f"{path}: {k!r} is {meta.get(k)!r}, not {'text' if t is str else 'a list'}; "
                            f"expected {expected}; {how_on}")
    return meta


def check_meta(meta: dict, cfg: Any, out: Path) -> None:
    """The folder's copies of the campaign files are the ones the campaign began with."""
    path = out / "campaign.json"
    slugs = [s.slug for s in cfg.strategies]
    changed = meta.get("config_sha", config_sha(cfg)) != config_sha(cfg) or meta["strategies"] != slugs
    if changed:
        raise UserError(f"{path}: the campaign began as {meta['name']!r} with strategies {meta['strategies']}, "
                        f"but {out / 'config'} now holds {cfg.name!r} with {slugs} (edited since); expected "
                        f"the copies the campaign began with; put them back, or run the campaign file again "
                        f"without --resume, with another --out than {out}")
