"""Typed, located reading of a scenario file's tables: every value checked for type, range and unit
suffix, every error naming ``file:line: [table] key``, every key not read reported as unknown."""

from __future__ import annotations

import math
from pathlib import Path

from simstack.textio import TomlLocator

LENGTH_UNITS = {"_m": 1.0, "_km": 1000.0}
TIME_UNITS = {"_s": 1.0, "_d": 86_400.0}


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message names file, line and key."""


class _Reader(TomlLocator):
    """Typed, located access to one TOML file's tables; errors name file:line [table] key."""

    def __init__(self, path: Path, text: str, data: dict, units: str) -> None:
        super().__init__(path, text, ScenarioError)
        self.data, self.units = data, units
        self.used: dict[str, set[str]] = {}

    # -- tables -------------------------------------------------------------
    def table(self, name: str, required: bool = True) -> dict:
        t = self.data.get(name)
        if t is None:
            if required:
                raise self.error(None, None, f"missing table [{name}]")
            return {}
        if not isinstance(t, dict):
            raise self.error(None, name, f"must be a table [{name}], got {type(t).__name__}")
        self.used.setdefault(name, set())
        return t

    def _mark(self, table: str, key: str) -> None:
        self.used.setdefault(table, set()).add(key)

    def check_unknown(self, table: str, t: dict, where: str | None = None) -> None:
        used = self.used.get(table, set())
        for k in t:
            if k not in used:
                raise self.error(where or table, k, "unknown key (misspelt, or a unit suffix that does not fit "
                                 f"units = \"{self.units}\")")

    # -- values -------------------------------------------------------------
    def number(self, table: str, t: dict, key: str, *, default=None, positive=False, nonneg=False,
               integer=False) -> float | int | None:
        if key not in t:
            if default is None:
                raise self.error(table, key, "missing")
            return default
        self._mark(table, key)
        v = t[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.error(table, key, f"must be a number, got {v!r}")
        if integer and not isinstance(v, int):
            raise self.error(table, key, f"must be an integer, got {v!r}")
        if not math.isfinite(v):
            raise self.error(table, key, f"must be finite, got {v!r}")
        if positive and v <= 0:
            raise self.error(table, key, f"must be positive, got {v!r}")
        if nonneg and v < 0:
            raise self.error(table, key, f"must be >= 0, got {v!r}")
        return v

    def text_value(self, table: str | None, t: dict, key: str, default: str | None = None) -> str:
        if key not in t:
            if default is None:
                raise self.error(table, key, "missing")
            return default
        if table is not None:
            self._mark(table, key)
        v = t[key]
        if not isinstance(v, str):
            raise self.error(table, key, f"must be a string, got {v!r}")
        return v

    def boolean(self, table: str, t: dict, key: str, default: bool) -> bool:
        if key not in t:
            return default
        self._mark(table, key)
        v = t[key]
        if not isinstance(v, bool):
            raise self.error(table, key, f"must be true or false, got {v!r}")
        return v

    def _unit_key(self, table: str, t: dict, base: str, units: dict[str, float], required: bool
                  ) -> tuple[str | None, float]:
        if self.units == "dimensionless":
            return (base, 1.0) if base in t else (None, 1.0)
        found = [(base + suf, f) for suf, f in units.items() if base + suf in t]
        if len(found) > 1:
            raise self.error(table, found[1][0], f"give {base} once, not as both {found[0][0]} and {found[1][0]}")
        if found:
            return found[0]
        if required:
            names = " or ".join(base + s for s in units)
            raise self.error(table, None, f"missing {names}")
        return None, 1.0

    def scaled(self, table: str, t: dict, base: str, units: dict[str, float], *, required=True, default=None,
               positive=False, nonneg=False) -> float | None:
        key, f = self._unit_key(table, t, base, units, required and default is None)
        if key is None:
            return default
        return self.number(table, t, key, positive=positive, nonneg=nonneg) * f

    def scaled_pair(self, table: str, t: dict, base: str, units: dict[str, float]) -> tuple[float, float]:
        key, f = self._unit_key(table, t, base, units, True)
        self._mark(table, key)
        v = t[key]
        if not (isinstance(v, list) and len(v) == 2 and all(
                isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in v)):
            raise self.error(table, key, f"must be a pair of finite numbers [a, b], got {v!r}")
        return float(v[0]) * f, float(v[1]) * f

    def length(self, table, t, base, **kw):
        return self.scaled(table, t, base, LENGTH_UNITS, **kw)

    def speed(self, table, t, base, **kw):
        return self.scaled(table, t, base, {"_mps": 1.0}, **kw)
