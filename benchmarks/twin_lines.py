"""Product lines in twin form (issue 24): the kernel functions that have a second Python definition of
the same formula, plus the hand-written layout and pack code that bridges the two.

Usage::

    python benchmarks/twin_lines.py [--threshold 0.6] [--all] [--json]

How a twin is found (so the number can be checked by reading the table):

1. Kernel functions: every ``@njit`` function in ``drivers/kernel/``, ``simstack/control/kernel/``
   and ``simstack/glidersim/kernel_loop.py``.
2. Candidates: every other function or method under ``simstack/`` and ``drivers/`` that is not
   itself ``@njit`` (a kernel called from both engines is one source, not a twin) and not in a
   kernel, pack or layout file.
3. Each function becomes a token stream of its body (docstring dropped): the AST node types in
   pre-order, with every name, attribute (``self.x``) and constant-index subscript (``s[I_X]``)
   abstracted to one token ``V`` and every constant to ``C``, so ``s[I_X] * dt`` and
   ``self.x * dt`` read alike.
4. For each kernel function the 8 candidates with the most similar token counts (cosine) are
   compared with :class:`difflib.SequenceMatcher`; the best ratio is its match. A kernel function
   counts as a twin (its lines are lines in twin form) when its match reaches ``--threshold``
   (default 0.6), the candidate has at least half its tokens, and either the two names share a
   word (``ap_fin`` / ``fin``, ``after_ramp`` / ``after_ramp``) or the ratio is at least 0.85 on a
   body of 15 tokens or more (a few-token body looks like any other one).
5. Layout/pack: the code lines (not blank, comment or docstring) of ``pack*.py`` and
   ``*layout*.py`` under the kernel folders, except declared tables (a module-level tuple or list
   of ``(name, unit, meaning, ...)`` string tuples, from which code could be generated).

Prints one row per kernel function (``--all``) or per twin pair, then the totals. Runs in seconds.
"""

from __future__ import annotations

import argparse
import ast
import difflib
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
KERNEL_PLACES = ("drivers/kernel", "simstack/control/kernel", "simstack/glidersim/kernel_loop.py")
PRODUCT = ("simstack", "drivers")
TOP = 8


@dataclass
class Func:
    """One function: where it is, its lines and its normalised token stream."""

    path: str
    name: str
    line: int
    lines: int
    tokens: list[str]


def _is_njit(fn: ast.FunctionDef) -> bool:
    for d in fn.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name == "njit":
            return True
    return False


def tokens(fn: ast.FunctionDef) -> list[str]:
    """The body's node types in pre-order; names, attributes and constant subscripts -> V, constants -> C."""
    out: list[str] = []
    body = fn.body
    if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant):
        body = body[1:]  # the docstring

    def visit(n: ast.AST) -> None:
        if isinstance(n, (ast.expr_context, ast.Load, ast.Store)):
            return
        if isinstance(n, (ast.Name, ast.Attribute)) or (
                isinstance(n, ast.Subscript) and isinstance(n.slice, (ast.Name, ast.Attribute, ast.Constant))):
            out.append("V")
            return
        if isinstance(n, ast.Constant):
            out.append("C")
            return
        out.append(type(n).__name__)
        for c in ast.iter_child_nodes(n):
            visit(c)

    for stmt in body:
        visit(stmt)
    return out


def _functions(path: Path) -> list[tuple[ast.FunctionDef, bool]]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [(n, _is_njit(n)) for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]


def _is_kernel_file(rel: str) -> bool:
    return any(rel == k or rel.startswith(k + "/") for k in KERNEL_PLACES)


def _is_bridge_file(p: Path) -> bool:
    return p.name.startswith("pack") or "layout" in p.stem


def collect() -> tuple[list[Func], list[Func]]:
    """(kernel functions, candidate Python functions) of the product tree."""
    kernels, cands = [], []
    for base in PRODUCT:
        for p in sorted((ROOT / base).rglob("*.py")):
            rel = p.relative_to(ROOT).as_posix()
            in_kernel = _is_kernel_file(rel)
            for fn, jit in _functions(p):
                f = Func(rel, fn.name, fn.lineno, fn.end_lineno - fn.lineno + 1, tokens(fn))
                if in_kernel and jit:
                    kernels.append(f)
                elif not jit and not in_kernel and not _is_bridge_file(p) and len(f.tokens) >= 8:
                    cands.append(f)
    return kernels, cands


def best_matches(kernels: list[Func], cands: list[Func]) -> list[tuple[Func, Func | None, float]]:
    """Each kernel function's most similar candidate (cosine prefilter, then SequenceMatcher)."""
    vocab = {t: i for i, t in enumerate(sorted({t for f in kernels + cands for t in f.tokens}))}

    def counts(fs: list[Func]) -> np.ndarray:
        m = np.zeros((len(fs), len(vocab)))
        for i, f in enumerate(fs):
            for t in f.tokens:
                m[i, vocab[t]] += 1
        n = np.linalg.norm(m, axis=1, keepdims=True)
        return m / np.where(n == 0, 1, n)

    cos = counts(kernels) @ counts(cands).T
    out = []
    for i, k in enumerate(kernels):
        best, ratio = None, 0.0
        for j in np.argsort(-cos[i])[:TOP]:
            c = cands[j]
            r = difflib.SequenceMatcher(None, k.tokens, c.tokens, autojunk=False).ratio()
            if r > ratio:
                best, ratio = c, r
        out.append((k, best, ratio))
    return out


def _words(name: str) -> set[str]:
    return {w for w in name.lower().split("_") if w}


def is_twin(k: Func, c: Func | None, ratio: float, threshold: float) -> bool:
    """The rule of step 4 of the module docstring."""
    if c is None or ratio < threshold or len(c.tokens) < len(k.tokens) / 2:
        return False
    return bool(_words(k.name) & _words(c.name)) or (ratio >= 0.85 and len(k.tokens) >= 15)


def _is_declared_table(node: ast.stmt) -> bool:
    """A module-level tuple/list of (name, unit, meaning, ...) rows: string tuples, or calls of a row
    type (``Field("Z", "m", "depth, + down", "z")``) whose arguments hold the strings."""
    value = getattr(node, "value", None)
    if not isinstance(node, (ast.Assign, ast.AnnAssign)) or not isinstance(value, (ast.Tuple, ast.List)):
        return False
    rows = value.elts
    return bool(rows) and all(_is_table_row(r) for r in rows)


def _is_table_row(r: ast.expr) -> bool:
    """A row of at least three string constants: a tuple, or a call with them as arguments; or rows a
    call makes from its string arguments (``*_motor_config("PUMP", "cc")``: a block of rows)."""
    if isinstance(r, ast.Starred) and isinstance(r.value, ast.Call):
        return all(isinstance(e, ast.Constant) for e in r.value.args)
    elts = r.elts if isinstance(r, ast.Tuple) else r.args if isinstance(r, ast.Call) else None
    return elts is not None and sum(isinstance(e, ast.Constant) and isinstance(e.value, str) for e in elts) >= 3


def bridge_lines() -> list[tuple[str, int, int]]:
    """(file, code lines counted, lines in declared tables) of every pack/layout file."""
    out = []
    for place in KERNEL_PLACES:
        d = ROOT / place
        for p in sorted(d.rglob("*.py") if d.is_dir() else []):
            if not _is_bridge_file(p):
                continue
            src = p.read_text(encoding="utf-8")
            tree = ast.parse(src)
            skip: set[int] = set()
            tables = 0
            for node in ast.walk(tree):
                is_doc = isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(
                    node.value.value, str)
                if is_doc:
                    skip.update(range(node.lineno, node.end_lineno + 1))
            for node in tree.body:
                if _is_declared_table(node):
                    span = set(range(node.lineno, node.end_lineno + 1))
                    tables += len(span)
                    skip |= span
            code = sum(1 for i, ln in enumerate(src.split("\n"), 1)
                       if ln.strip() and not ln.strip().startswith("#") and i not in skip)
            out.append((p.relative_to(ROOT).as_posix(), code, tables))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--threshold", type=float, default=0.6, help="SequenceMatcher ratio that makes a twin")
    ap.add_argument("--all", action="store_true", help="list every kernel function, twin or not")
    ap.add_argument("--json", action="store_true", help="the totals and pairs as JSON")
    a = ap.parse_args(argv)
    kernels, cands = collect()
    pairs = best_matches(kernels, cands)
    twin = [(k, c, r) for k, c, r in pairs if is_twin(k, c, r, a.threshold)]
    kernel_twin_lines = sum(k.lines for k, _, _ in twin)
    bridge = bridge_lines()
    bridge_total = sum(n for _, n, _ in bridge)
    if a.json:
        print(json.dumps({"threshold": a.threshold, "kernel_functions": len(kernels), "twins": len(twin),
                          "kernel_twin_lines": kernel_twin_lines, "bridge_lines": bridge_total,
                          "total": kernel_twin_lines + bridge_total,
                          "pairs": [{"kernel": f"{k.path}:{k.line} {k.name}", "lines": k.lines,
                                     "python": f"{c.path}:{c.line} {c.name}", "ratio": round(r, 3)}
                                    for k, c, r in twin]}, indent=1))
        return 0
    rows = pairs if a.all else twin
    print(f"{'kernel function':58s} {'lines':>5s}  {'ratio':>5s}  most similar Python function")
    for k, c, r in sorted(rows, key=lambda x: (x[0].path, x[0].line)):
        mark = "" if (k, c, r) in twin else "  (not a twin)"
        where = f"{c.path}:{c.line} {c.name}" if c else "-"
        print(f"{k.path + ':' + str(k.line) + ' ' + k.name:58s} {k.lines:5d}  {r:5.2f}  {where}{mark}")
    print()
    print(f"{'layout / pack file':58s} {'code':>5s}  {'table':>5s}")
    for f, n, t in bridge:
        print(f"{f:58s} {n:5d}  {t:5d}")
    print()
    print(f"kernel functions: {len(kernels)}, with a Python twin (ratio >= {a.threshold}): {len(twin)}, "
          f"{kernel_twin_lines} lines")
    print(f"layout / pack code not in declared tables: {bridge_total} lines")
    print(f"product lines in twin form: {kernel_twin_lines + bridge_total}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
