"""The structure the flight code keeps (issue 13): small modules, short functions.

Why a test: the driver (1177 lines, a 226-line integrator) and the runner
(a 299-line ``fly``) grew that way one reasonable change at a time. A file
over 500 lines or a function over 80 lines under ``drivers/``,
``simstack/glidersim`` or ``simstack/control`` fails here, so the next change
splits it instead.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FOLDERS = ("drivers", "simstack/glidersim", "simstack/control")
MAX_FILE_LINES = 500
MAX_FUNCTION_LINES = 80


def _sources():
    return sorted(p for d in FOLDERS for p in (REPO / d).rglob("*.py"))


def test_the_folders_hold_code():
    assert len(_sources()) > 20


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(REPO)))
def test_small_files_and_short_functions(path):
    src = path.read_text(encoding="utf-8")
    assert src.count("\n") <= MAX_FILE_LINES, f"{path.relative_to(REPO)}: {src.count(chr(10))} lines"
    long = [f"{n.name} ({n.end_lineno - n.lineno + 1} lines, line {n.lineno})" for n in ast.walk(ast.parse(src))
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and n.end_lineno - n.lineno + 1 > MAX_FUNCTION_LINES]
    assert not long, f"{path.relative_to(REPO)}: " + ", ".join(long)
