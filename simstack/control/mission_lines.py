"""The line grammar of .mi and .ma files, and the checks of one ``b_arg``.

Why a module of its own: ``sensor:`` / ``b_arg:`` lines read the same way in a .mi,
a .ma and the autoexec; the parsers of each (:mod:`simstack.control.mission_file`,
:mod:`simstack.control.mission_ma`, :mod:`simstack.control.autoexec`) share these
helpers. Every error names ``FILE:LINE`` and says what was expected and what was found.
"""

from __future__ import annotations

import difflib
import math
import re
from typing import Collection

from simstack.control.behavior_args import BEHAVIORS, ArgSpec, unit_family, units_compatible
from simstack.control.mission_model import MissionFileError
from simstack.control.vocabulary import behavior_args_seen


_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_UNIT = r"[A-Za-z%/^0-9_.\-]+"
_ASSIGN_RE = re.compile(rf"^({_NAME})\s*\(\s*([^)]*?)\s*\)\s+(\S+)$")
_UNIT_RE = re.compile(rf"^{_UNIT}$")
_BLOCK_RE = re.compile(r"^<\s*(start|end)\s*:\s*([A-Za-z_0-9]*)\s*>$", re.IGNORECASE)
_BEHNAME_RE = re.compile(r"^behavior_name\s*=\s*(\S*)\s*$", re.IGNORECASE)


def _strip(raw: str) -> str:
    return raw.split("#", 1)[0].strip()


def _err(label: str, line: int, msg: str) -> MissionFileError:
    return MissionFileError(f"{label}:{line}: {msg}" if line else f"{label}: {msg}")


def _number(label: str, line: int, text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise _err(label, line, f"{what}: expected a number, found {text!r}") from None
    if not math.isfinite(v):
        raise _err(label, line, f"{what}: expected a finite number, found {text!r}")
    return v


def _assignment(label: str, line: int, body: str, keyword: str) -> tuple[str, str, float]:
    """``name(unit) value`` after ``keyword:`` -> (name, unit, value)."""
    m = _ASSIGN_RE.match(body)
    if not m:
        raise _err(label, line, f"expected '{keyword}: name(unit) value', found {keyword}: {body!r}")
    name, unit, value = m.groups()
    if not _UNIT_RE.match(unit):
        raise _err(label, line, f"{keyword} {name}: expected a unit like (m), (s), (enum) in the "
                                f"parentheses, found ({unit})")
    return name, unit, _number(label, line, value, f"{keyword} {name}")


def _one_of(name: str, known: Collection[str], what: str) -> str:
    """'a known WHAT (did you mean X?)' for a near miss, else the whole list."""
    close = difflib.get_close_matches(name.lower(), list(known), n=1, cutoff=0.75)
    if close:
        return f"a known {what} (did you mean {close[0]!r}?)"
    return f"a known {what} (one of {', '.join(sorted(known))})"


def _check_arg(beh: str, name: str, unit: str, value: float, label: str, line: int) -> None:
    schema = BEHAVIORS[beh]
    spec = schema.get(name)
    if spec is None:
        seen = behavior_args_seen().get(beh, {})
        if name in seen:  # a b_arg real missions give this behaviour, which simstack does not fly
            if not units_compatible(unit, seen[name]):
                raise _err(label, line, f"b_arg {name} of {beh}: expected unit ({seen[name]}), found ({unit})")
            return
        raise _err(label, line, f"behavior {beh}: expected {_one_of(name, [*schema, *seen], 'b_arg')}, "
                                f"found unknown b_arg {name!r}")
    if not units_compatible(unit, spec.unit):
        accepted = ", ".join(sorted(unit_family(spec.unit)))
        raise _err(label, line, f"b_arg {name} of {beh}: expected unit ({spec.unit}) "
                                f"(accepted: {accepted}), found ({unit})")
    _check_value(spec, beh, name, value, label, line)


def _check_value(spec: ArgSpec, beh: str, name: str, value: float, label: str, line: int) -> None:
    if (spec.integer or spec.choices is not None) and value != int(value):
        raise _err(label, line, f"b_arg {name} of {beh}: expected a whole number, found {value:g}")
    if spec.choices is not None and int(value) not in spec.choices:
        raise _err(label, line, f"b_arg {name} of {beh}: expected one of "
                                f"{sorted(spec.choices)}, found {value:g}")
    if spec.minimum is not None and value < spec.minimum:
        raise _err(label, line, f"b_arg {name} of {beh}: expected >= {spec.minimum:g}, found {value:g}")
