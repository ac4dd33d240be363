"""Product lines in twin form (issue 24): the kernel functions that have a second Python definition of
the same formula, plus the hand-written layout and pack code that bridges the two.

Usage::

    python benchmarks/twin_lines.py [--threshold 0.6] [--all] [--json] [--root DIR]

How a twin is found (so the number can be checked by reading the table):

1. Kernel functions: every ``@njit`` function in ``drivers/kernel/``, ``simstack/control/kernel/``
   and ``simstack/glidersim/kernel_loop.py``.
2. Candidates: every other function or method under ``simstack/`` and ``drivers/`` that is not
   itself ``@njit`` (a kernel called from both engines is one source, not a twin) and not in a
   kernel, pack or layout file.
3. Each function becomes a token stream of its body (docstring dropped): the AST node types in
   pre-order, with every name, attribute (``self.x``) and subscript by an index expression
   (``s[I_X]``, ``BS[j, B.LG_Z_REF]``, ``BS[j, c + B.LEG_HOVER]``: names, attributes and constants
   joined by arithmetic) abstracted to one token ``V`` and every constant to ``C``, so
   ``BS[j, B.Z_REF] * dt`` and ``self.z_ref * dt`` read alike.
4. Any function (rule "any"): for each kernel function the 8 candidates with the most similar token
   counts (cosine) are compared with :class:`difflib.SequenceMatcher`; the best ratio is its match.
   It is a twin when the ratio reaches ``--threshold`` (default 0.6), the candidate has at least
   half its tokens, and either the two names share a word (``ap_fin`` / ``fin``) or the ratio is at
   least 0.85 on a body of 15 tokens or more (a few-token body looks like any other one).
5. Behaviour steps (rule "behaviour"): a kernel function of ``behavior_kinds_k.py`` /
   ``behavior_start_k.py`` is paired with the methods (and module functions) of the behaviour
   classes in ``simstack/control/behaviors/``, by name first. Its kind is the entry of the kernel's
   kind table (``KIND_*`` in ``behaviors_layout.py``, lower-cased: ``yo``, ``prepare_to_dive``) whose
   words begin the function's name -- all of the kind's words, or only the first ones when the
   rest of the name is one word (``yo_step`` -> yo, ``prepare_step`` -> prepare_to_dive,
   ``goto_wpt_step`` -> goto_wpt). With a kind, the candidates are the methods of the class whose
   ``name`` is the kind, and of its bases, named by the rest (``yo_step`` -> ``Yo.step``), and the
   most similar (step 3's tokens) is a twin when its ratio reaches ``--kind-threshold`` (default
   0.4: the names pair them, the ratio only checks that the shapes agree; the kernel returns WAKE
   where the class reports an event, so a short step is less alike). Without a kind, the
   candidates are every method or function whose name's words are all in the function's
   (``_leg_step`` -> ``_Legs._leg_step``), and the most similar is a twin at ``--threshold``. Both
   need the candidate to have at least half the tokens.
6. Layout/pack: the code lines (not blank, comment or docstring) of ``pack*.py`` and
   ``*layout*.py`` under the kernel folders, except declared tables, from which code could be
   generated: a module-level tuple or list of ``(name, unit, meaning, ...)`` rows, and rows written
   as calls -- a module-level statement (``X = T.add("fs", "attr", "unit", "meaning", KIND)``) that
   is one call with at least three string arguments.

A kernel function found by both rules counts once. Prints one row per twin (``--all``: per kernel
function), the layout files, then the totals. Runs in seconds.
"""

from __future__ import annotations

import argparse
import ast
import difflib
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
KERNEL_PLACES = ("drivers/kernel", "simstack/control/kernel", "simstack/glidersim/kernel_loop.py")
BEHAVIOR_KERNELS = ("simstack/control/kernel/behavior_kinds_k.py", "simstack/control/kernel/behavior_start_k.py")
BEHAVIORS = "simstack/control/behaviors"
KIND_TABLE = "simstack/control/kernel/behaviors_layout.py"
PRODUCT = ("simstack", "drivers")
TOP = 8
KIND_THRESHOLD = 0.4  #: step 5's bar for a kernel function paired with its kind's method by name


@dataclass
class Func:
    """One function: where it is, its lines and its normalised token stream (``owner``: its class)."""

    path: str
    name: str
    line: int
    lines: int
    tokens: list[str]
    owner: str = ""

    @property
    def label(self) -> str:
        return f"{self.path}:{self.line} {self.owner + '.' if self.owner else ''}{self.name}"


@dataclass
class Twin:
    """A kernel function, its most similar Python function, the ratio and the rule that found it."""

    kernel: Func
    python: Func | None
    ratio: float
    rule: str = ""


@dataclass
class Count:
    """What the script measures."""

    kernels: list[Func]
    pairs: list[Twin]
    twins: list[Twin]
    bridge: list[tuple[str, int, int]] = field(default_factory=list)

    @property
    def kernel_twin_lines(self) -> int:
        return sum(t.kernel.lines for t in self.twins)

    @property
    def bridge_lines(self) -> int:
        return sum(n for _, n, _ in self.bridge)

    @property
    def total(self) -> int:
        return self.kernel_twin_lines + self.bridge_lines


def _is_njit(fn: ast.FunctionDef) -> bool:
    for d in fn.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name == "njit":
            return True
    return False


def _is_index(n: ast.AST) -> bool:
    """An index expression: names, attributes and constants, in a tuple or joined by arithmetic."""
    if isinstance(n, (ast.Name, ast.Attribute, ast.Constant)):
        return True
    if isinstance(n, ast.Tuple):
        return all(_is_index(e) for e in n.elts)
    if isinstance(n, ast.BinOp):
        return _is_index(n.left) and _is_index(n.right)
    if isinstance(n, ast.UnaryOp):
        return _is_index(n.operand)
    return False


def tokens(fn: ast.FunctionDef) -> list[str]:
    """The body's node types in pre-order; names, attributes and indexed subscripts -> V, constants -> C."""
    out: list[str] = []
    body = fn.body
    if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant):
        body = body[1:]  # the docstring

    def visit(n: ast.AST) -> None:
        if isinstance(n, (ast.expr_context, ast.Load, ast.Store)):
            return
        if isinstance(n, (ast.Name, ast.Attribute)) or (isinstance(n, ast.Subscript) and _is_index(n.slice)):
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


def _functions(path: Path) -> list[tuple[ast.FunctionDef, bool, str]]:
    """(function, is @njit, its class or "") of every function in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    owner: dict[ast.AST, str] = {}
    for c in ast.walk(tree):
        if isinstance(c, ast.ClassDef):
            for n in c.body:
                owner[n] = c.name
    return [(n, _is_njit(n), owner.get(n, "")) for n in ast.walk(tree)
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]


def _is_kernel_file(rel: str) -> bool:
    return any(rel == k or rel.startswith(k + "/") for k in KERNEL_PLACES)


def _is_bridge_file(p: Path) -> bool:
    return p.name.startswith("pack") or "layout" in p.stem


def collect(root: Path = ROOT) -> tuple[list[Func], list[Func]]:
    """(kernel functions, candidate Python functions) of the product tree under ``root``."""
    kernels, cands = [], []
    for base in PRODUCT:
        for p in sorted((root / base).rglob("*.py")):
            rel = p.relative_to(root).as_posix()
            in_kernel = _is_kernel_file(rel)
            for fn, jit, owner in _functions(p):
                f = Func(rel, fn.name, fn.lineno, fn.end_lineno - fn.lineno + 1, tokens(fn), owner)
                if in_kernel and jit:
                    kernels.append(f)
                elif not jit and not in_kernel and not _is_bridge_file(p) and len(f.tokens) >= 8:
                    cands.append(f)
    return kernels, cands


def similarity(a: Func, b: Func) -> float:
    return difflib.SequenceMatcher(None, a.tokens, b.tokens, autojunk=False).ratio()


def best_matches(kernels: list[Func], cands: list[Func]) -> list[Twin]:
    """Each kernel function's most similar candidate (cosine prefilter, then SequenceMatcher)."""
    if not kernels or not cands:
        return [Twin(k, None, 0.0) for k in kernels]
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
            r = similarity(k, cands[j])
            if r > ratio:
                best, ratio = cands[j], r
        out.append(Twin(k, best, ratio))
    return out


def _words(name: str) -> list[str]:
    return [w for w in name.lower().split("_") if w]


def is_twin(k: Func, c: Func | None, ratio: float, threshold: float) -> bool:
    """The rule of step 4 of the module docstring."""
    if c is None or ratio < threshold or len(c.tokens) < len(k.tokens) / 2:
        return False
    return bool(set(_words(k.name)) & set(_words(c.name))) or (ratio >= 0.85 and len(k.tokens) >= 15)


# ---------------------------------------------------------------------------- behaviour steps

@dataclass
class BehaviorClass:
    """A class of the behaviours package: its kind name (``name = "yo"``), bases and methods."""

    name: str
    kind: str
    bases: list[str]
    methods: list[Func]


def behavior_classes(root: Path = ROOT) -> tuple[dict[str, BehaviorClass], list[Func]]:
    """(classes by name, module-level functions) of ``simstack/control/behaviors/*.py``."""
    classes: dict[str, BehaviorClass] = {}
    funcs: list[Func] = []
    for p in sorted((root / BEHAVIORS).glob("*.py")):
        rel = p.relative_to(root).as_posix()
        tree = ast.parse(p.read_text(encoding="utf-8"))
        for n in tree.body:
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
                funcs.append(Func(rel, n.name, n.lineno, n.end_lineno - n.lineno + 1, tokens(n)))
            if not isinstance(n, ast.ClassDef):
                continue
            kind = next((s.value.value for s in n.body if isinstance(s, ast.Assign)
                         and any(getattr(t, "id", "") == "name" for t in s.targets)
                         and isinstance(s.value, ast.Constant) and isinstance(s.value.value, str)), "")
            methods = [Func(rel, m.name, m.lineno, m.end_lineno - m.lineno + 1, tokens(m), n.name)
                       for m in n.body if isinstance(m, (ast.FunctionDef, ast.AsyncFunctionDef))]
            classes[n.name] = BehaviorClass(n.name, kind, [getattr(b, "id", "") for b in n.bases], methods)
    return classes, funcs


def kind_names(root: Path = ROOT) -> list[str]:
    """The kinds of the kernel's kind table: ``KIND_YO = 3`` -> ``yo`` (KIND_UNKNOWN left out)."""
    tree = ast.parse((root / KIND_TABLE).read_text(encoding="utf-8"))
    out = []
    for n in tree.body:
        if isinstance(n, ast.Assign) and isinstance(n.value, ast.Constant) and isinstance(n.value.value, int):
            for t in n.targets:
                name = getattr(t, "id", "")
                if name.startswith("KIND_") and name != "KIND_UNKNOWN":
                    out.append(name[len("KIND_"):].lower())
    return out


def kind_of(fn_name: str, kinds: list[str]) -> tuple[str, list[str]]:
    """(the kind a kernel function's name begins with, the rest of its words); ("", all words) if none.

    All of the kind's words, or its first ones when one word is left (``prepare_step``)."""
    w = _words(fn_name)
    best, rest = "", w
    for k in kinds:
        kw = _words(k)
        m = 0
        while m < min(len(w), len(kw)) and w[m] == kw[m]:
            m += 1
        if m and (m == len(kw) or m == len(w) - 1) and m < len(w) and len(kw) > len(_words(best)):
            best, rest = k, w[m:]
    return best, rest


def _lineage(cls: BehaviorClass, classes: dict[str, BehaviorClass]) -> list[BehaviorClass]:
    """The class and its bases in the behaviours package, nearest first."""
    out, todo = [], [cls]
    while todo:
        c = todo.pop(0)
        if c not in out:
            out.append(c)
            todo.extend(classes[b] for b in c.bases if b in classes)
    return out


def behavior_candidates(k: Func, kinds: list[str], classes: dict[str, BehaviorClass],
                        funcs: list[Func]) -> list[Func]:
    """Step 5's candidates of kernel function ``k``, paired by name."""
    kind, rest = kind_of(k.name, kinds)
    if kind:
        owners = [c for c in classes.values() if c.kind == kind]
        methods = [m for c in owners for a in _lineage(c, classes) for m in a.methods]
        return [m for m in methods if _words(m.name) == rest]
    words = set(_words(k.name))
    every = [m for c in classes.values() for m in c.methods] + funcs
    return [m for m in every if set(_words(m.name)) <= words]


def behavior_twins(kernels: list[Func], threshold: float, kind_threshold: float = KIND_THRESHOLD,
                   root: Path = ROOT) -> list[Twin]:
    """Step 5: the behaviour kernel functions and their class-method twins (best match of each)."""
    if not (root / KIND_TABLE).exists() or not (root / BEHAVIORS).is_dir():
        return []
    kinds = kind_names(root)
    classes, funcs = behavior_classes(root)
    out = []
    for k in kernels:
        if k.path not in BEHAVIOR_KERNELS:
            continue
        scored = [(similarity(k, c), c) for c in behavior_candidates(k, kinds, classes, funcs)
                  if len(c.tokens) >= len(k.tokens) / 2]
        if scored:
            r, c = max(scored, key=lambda x: x[0])
            if r >= (kind_threshold if kind_of(k.name, kinds)[0] else threshold):
                out.append(Twin(k, c, r, "behaviour"))
    return out


# ---------------------------------------------------------------------------- layout and pack code

def _is_declared_table(node: ast.stmt) -> bool:
    """A module-level tuple/list of (name, unit, meaning, ...) rows: string tuples, or calls of a row
    type (``Field("Z", "m", "depth, + down", "z")``) whose arguments hold the strings."""
    value = getattr(node, "value", None)
    if not isinstance(node, (ast.Assign, ast.AnnAssign)) or not isinstance(value, (ast.Tuple, ast.List)):
        return False
    rows = value.elts
    return bool(rows) and all(_is_table_row(r) for r in rows)


def _is_table_call(node: ast.stmt) -> bool:
    """A row written as a call: ``X = T.add("fs", "attr", "unit", "meaning", KIND)`` (or the bare call)."""
    value = getattr(node, "value", None)
    return isinstance(node, (ast.Assign, ast.AnnAssign, ast.Expr)) and isinstance(value, ast.Call) \
        and _is_table_row(value)


def _is_table_row(r: ast.expr) -> bool:
    """A row of at least three string constants: a tuple, or a call with them as arguments; or rows a
    call makes from its string arguments (``*_motor_config("PUMP", "cc")``: a block of rows)."""
    if isinstance(r, ast.Starred) and isinstance(r.value, ast.Call):
        return all(isinstance(e, ast.Constant) for e in r.value.args)
    elts = r.elts if isinstance(r, ast.Tuple) else r.args if isinstance(r, ast.Call) else None
    return elts is not None and sum(isinstance(e, ast.Constant) and isinstance(e.value, str) for e in elts) >= 3


def source_bridge_lines(src: str) -> tuple[int, int]:
    """(code lines not in declared tables, lines in declared tables) of one layout/pack source."""
    tree = ast.parse(src)
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            skip.update(range(node.lineno, node.end_lineno + 1))  # docstrings
    tables: set[int] = set()
    for node in tree.body:
        if _is_declared_table(node) or _is_table_call(node):
            tables.update(range(node.lineno, node.end_lineno + 1))
    lines = src.split("\n")
    code = sum(1 for i, ln in enumerate(lines, 1)
               if ln.strip() and not ln.strip().startswith("#") and i not in skip and i not in tables)
    return code, sum(1 for i in tables if lines[i - 1].strip())


def bridge_lines(root: Path = ROOT) -> list[tuple[str, int, int]]:
    """(file, code lines counted, lines in declared tables) of every pack/layout file."""
    out = []
    for place in KERNEL_PLACES:
        d = root / place
        for p in sorted(d.rglob("*.py") if d.is_dir() else []):
            if _is_bridge_file(p):
                out.append((p.relative_to(root).as_posix(), *source_bridge_lines(p.read_text(encoding="utf-8"))))
    return out


def measure(root: Path = ROOT, threshold: float = 0.6, kind_threshold: float = KIND_THRESHOLD) -> Count:
    """Both rules over the tree at ``root``; a kernel function both find counts once (rule "any" first)."""
    kernels, cands = collect(root)
    pairs = best_matches(kernels, cands)
    twins = [Twin(t.kernel, t.python, t.ratio, "any") for t in pairs
             if is_twin(t.kernel, t.python, t.ratio, threshold)]
    seen = {id(t.kernel) for t in twins}
    twins += [t for t in behavior_twins(kernels, threshold, kind_threshold, root) if id(t.kernel) not in seen]
    return Count(kernels, pairs, twins, bridge_lines(root))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--threshold", type=float, default=0.6, help="SequenceMatcher ratio that makes a twin")
    ap.add_argument("--kind-threshold", type=float, default=KIND_THRESHOLD,
                    help="ratio that makes a behaviour step paired by its kind's name a twin")
    ap.add_argument("--all", action="store_true", help="list every kernel function, twin or not")
    ap.add_argument("--json", action="store_true", help="the totals and pairs as JSON")
    ap.add_argument("--root", type=Path, default=ROOT, help="the tree to measure (default: this checkout)")
    a = ap.parse_args(argv)
    c = measure(a.root.resolve(), a.threshold, a.kind_threshold)
    if a.json:
        print(json.dumps({"threshold": a.threshold, "kernel_functions": len(c.kernels), "twins": len(c.twins),
                          "kernel_twin_lines": c.kernel_twin_lines, "bridge_lines": c.bridge_lines,
                          "total": c.total,
                          "pairs": [{"kernel": t.kernel.label, "lines": t.kernel.lines, "python": t.python.label,
                                     "ratio": round(t.ratio, 3), "rule": t.rule} for t in c.twins]}, indent=1))
        return 0
    found = {id(t.kernel): t for t in c.twins}
    rows = [found.get(id(t.kernel), t) for t in c.pairs] if a.all else c.twins
    print(f"{'kernel function':58s} {'lines':>5s}  {'ratio':>5s}  {'rule':9s}  most similar Python function")
    for t in sorted(rows, key=lambda x: (x.kernel.path, x.kernel.line)):
        k = t.kernel
        where = t.python.label if t.python else "-"
        mark = "" if id(k) in found else "  (not a twin)"
        print(f"{k.path + ':' + str(k.line) + ' ' + k.name:58s} {k.lines:5d}  {t.ratio:5.2f}  {t.rule or '-':9s}  "
              f"{where}{mark}")
    print()
    print(f"{'layout / pack file':58s} {'code':>5s}  {'table':>5s}")
    for f, n, tb in c.bridge:
        print(f"{f:58s} {n:5d}  {tb:5d}")
    print()
    n_beh = sum(t.rule == "behaviour" for t in c.twins)
    print(f"kernel functions: {len(c.kernels)}, with a Python twin (steps 4-5): {len(c.twins)} "
          f"({n_beh} found by the behaviour rule alone), {c.kernel_twin_lines} lines")
    print(f"layout / pack code not in declared tables: {c.bridge_lines} lines")
    print(f"product lines in twin form: {c.total}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
