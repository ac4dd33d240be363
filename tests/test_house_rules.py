"""The structure the code keeps (issues 13 and 24): small modules, short functions.

Why a test: the driver (1177 lines, a 226-line integrator) and the runner
(a 299-line ``fly``) grew that way one reasonable change at a time. A file
over 500 lines or a function over 80 lines anywhere under ``simstack/`` or
``drivers/`` fails here, so the next change splits it instead.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FOLDERS = ("drivers", "simstack")
MAX_FILE_LINES = 500
MAX_FUNCTION_LINES = 80

#: Long files (``path``) and functions (``path::name``) in code other work is rewriting at the same
#: time (issue 24's engine, issue 25's ocean readers), left for whoever merges it. The test fails once
#: an entry keeps the rules, so this list only shrinks; the integrator empties it.
NOT_YET: dict[str, str] = {}


def _sources() -> list[Path]:
    return sorted(p for d in FOLDERS for p in (REPO / d).rglob("*.py"))


def _breaches(path: Path) -> dict[str, str]:
    """Each rule ``path`` breaks, keyed as in ``NOT_YET``, with what it measures."""
    rel = path.relative_to(REPO).as_posix()
    src = path.read_text(encoding="utf-8")
    out = {}
    if src.count("\n") > MAX_FILE_LINES:
        out[rel] = f"{src.count(chr(10))} lines"
    for n in ast.walk(ast.parse(src)):
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and n.end_lineno - n.lineno + 1 > MAX_FUNCTION_LINES:
            out[f"{rel}::{n.name}"] = f"{n.end_lineno - n.lineno + 1} lines, line {n.lineno}"
    return out


def test_the_folders_hold_code():
    assert len(_sources()) > 100


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(REPO)))
def test_small_files_and_short_functions(path):
    long = {k: v for k, v in _breaches(path).items() if k not in NOT_YET}
    assert not long, ", ".join(f"{k} ({v})" for k, v in long.items())


def test_not_yet_only_shrinks():
    """An entry whose file or function now keeps the rules must leave the list."""
    found: dict[str, str] = {}
    for p in _sources():
        found.update(_breaches(p))
    kept = sorted(k for k in NOT_YET if k not in found)
    assert not kept, "keep the rules now; remove from NOT_YET: " + ", ".join(kept)
