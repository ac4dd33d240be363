"""The truth boundary: the flight software (simstack/control) cannot see the simulation's truth.

On a glider the flight software knows only its sensors; here the driver
(``drivers``) alone knows the true position, current and glide. The boundary
is held by code, not convention: nothing under ``simstack/control`` imports
``drivers`` (or the runner, which holds both sides) other than the interface both sides share
(``drivers.protocol``: the sensors' and commands' names), names an ``xs_`` field,
or reaches for a ``truth`` / ``truth_row`` attribute. The check parses every
module (imports, names, attributes, string constants), so a mutation that
hands the flight software the true current (``drv.uc``, ``truth()["xs_water_vx"]``)
fails it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from simstack.cycle_schema import CYCLE_FIELDS, FLIGHT_SOFTWARE, TRUTH

CONTROL = Path(__file__).resolve().parents[1] / "simstack" / "control"
FORBIDDEN_MODULES = ("drivers", "simstack.glidersim", "simstack.cycle_schema")
#: The interface between the flight software and the hardware: names of readings and commands, no truth.
ALLOWED_MODULES = ("drivers.protocol",)
TRUTH_NAMES = {f.name for f in CYCLE_FIELDS if f.visibility == TRUTH}


def violations(source: str, where: str) -> list[str]:
    """What in ``source`` crosses the boundary (empty: nothing)."""
    bad = []
    for node in ast.walk(ast.parse(source)):
        mods: list[str] = []
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            mods = [f"{node.module}.{a.name}" for a in node.names]
        for m in mods:
            if any(m == a or m.startswith(a + ".") for a in ALLOWED_MODULES):
                continue
            if any(m == f or m.startswith(f + ".") for f in FORBIDDEN_MODULES):
                bad.append(f"{where}:{node.lineno}: imports {m}")
        text = None
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            text = node.value
        elif isinstance(node, ast.Attribute):
            text = node.attr
        elif isinstance(node, ast.Name):
            text = node.id
        if text is not None and (text.startswith("xs_") or text in TRUTH_NAMES or text in ("truth", "truth_row")):
            bad.append(f"{where}:{node.lineno}: reads {text!r}")
    return bad


def control_modules() -> list[Path]:
    return sorted(CONTROL.rglob("*.py"))


def test_the_flight_software_reads_no_truth_and_imports_no_driver():
    assert len(control_modules()) > 10
    bad = [v for p in control_modules() for v in violations(p.read_text(encoding="utf-8"), p.name)]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("mutation", [
    "from drivers.simdrvr import SimDriver\n",
    "from drivers import simdrvr\n",
    "from drivers import protocol, sensing\n",
    "import drivers\n",
    "def f(s):\n    return s['xs_water_vx']\n",
    "def f(drv):\n    return drv.truth()\n",
    "def f(drv):\n    return drv.truth_row()[5]\n",
    "def f(fs):\n    fs.dr.water_vx = fs.state['x_dr_error_m']\n",
])
def test_the_check_sees_a_crossing(mutation):
    src = (CONTROL / "dead_reckoning.py").read_text(encoding="utf-8")
    assert not violations(src, "dead_reckoning.py")
    assert violations(src + "\n" + mutation, "dead_reckoning.py")


def test_the_schema_says_who_sees_what():
    """Every truth field is an xs_ name or the DR error; every xs_ name is truth."""
    for f in CYCLE_FIELDS:
        assert f.visibility in (FLIGHT_SOFTWARE, TRUTH)
        assert (f.visibility == TRUTH) == (f.name.startswith("xs_") or f.name == "x_dr_error_m"), f.name
