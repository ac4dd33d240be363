"""The kernels' sources hold the bit-for-bit rules (docs/kernel.md) a reviewer would otherwise have to.

Why a test: three Python operations compile to something that differs from CPython in the last bit
for a small share of inputs, so a port that uses them passes most comparisons and fails rarely:
``math.hypot`` (numba calls libm's; CPython has its own, ``pymath_k.py_hypot``), ``x ** 2``
(numba folds it into ``x * x``; CPython calls pow, ``pymath_k.py_square``) and ``math.fmod`` (not in
numba). The check parses every kernel module.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
KERNELS = [*sorted((ROOT / "drivers" / "kernel").glob("*.py")),
           *sorted((ROOT / "simstack" / "control" / "kernel").glob("*.py")),
           ROOT / "simstack" / "glidersim" / "kernel_loop.py"]
ALLOWED = {"pymath_k.py"}  # where the CPython-exact versions are written


def offences(source: str, where: str) -> list[str]:
    bad = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "math" \
                and node.attr in ("hypot", "fmod"):
            bad.append(f"{where}:{node.lineno}: math.{node.attr}")
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            bad.append(f"{where}:{node.lineno}: ** (use pymath_k.py_square or a product written out)")
    return bad


def test_the_check_sees_what_it_forbids():
    assert len(offences("import math\nd = math.hypot(a, b) + x ** 2 + math.fmod(a, b)\n", "t")) == 3


def test_no_kernel_uses_an_operation_numba_rounds_differently():
    assert len(KERNELS) > 15
    bad = [o for p in KERNELS if p.name not in ALLOWED for o in offences(p.read_text(encoding="utf-8"), p.name)]
    assert not bad, "\n".join(bad)
