"""The house's layers, read from its imports: each module imports only its own layer and those below.

Why a test: an import up the list (the hardware layer reaching into the application, a planner that
needs guidance) couples what should change alone, and an import circle makes the import order a
hidden input. Every ``import`` counts, also those inside functions (they run too, only later).
``simstack.<package>.cli`` modules are the face: they compose the layers, so they sit on top.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Lowest first. A module belongs to the longest prefix listed; modules of one entry may import each other.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("simstack.errors", "simstack.jit", "simstack.textio", "simstack.heap", "simstack.resources"),
    ("simstack.pymath_k", "simstack.ddmm_k", "simstack.geo"),
    ("simstack.limits", "simstack.tactics", "simstack.path"),
    ("simstack.ocean",),
    ("drivers.protocol",),               # the interface: the flight software and the hardware both import it
    ("drivers",),                        # the hardware (and the simulated world around it)
    ("simstack.control",),               # the flight software: never the hardware, only its interface
    ("simstack.cycle_schema", "simstack.observer", "simstack.logtargets", "simstack.outfiles"),
    ("simstack.planner",),
    ("simstack.guidance",),
    ("simstack.glidersim", "simstack.dinkum"),
    ("simstack.experiments",),
    ("simstack.ensemble",),
    ("simstack.telemetry",),
    ("simstack.campaign",),
    ("simstack.cli", "simstack.__main__", "simstack"),
)

#: Arrows up the list not yet turned (issue 24), each with where it goes; the test fails once one is gone
#: too, so this list only shrinks.
NOT_YET: dict[tuple[str, str], str] = {}


def modules() -> dict[str, Path]:
    out = {}
    for base in ("simstack", "drivers"):
        for f in sorted((ROOT / base).rglob("*.py")):
            parts = f.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = f
    return out


def imports(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The project modules ``name`` imports (the deepest known module of each imported name)."""
    found: set[str] = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            # importing one's own package (or a parent) adds nothing: Python imported it first anyway
            if t and t != name and not name.startswith(t + "."):
                found.add(t)
    return found


def layer(name: str) -> int:
    best, at = -1, -1
    for i, group in enumerate(LAYERS):
        for prefix in group:
            if (name == prefix or name.startswith(prefix + ".")) and len(prefix) > best:
                best, at = len(prefix), i
    if "cli" in name.split(".")[1:]:  # simstack.<package>.cli: the face
        return len(LAYERS) - 1
    return at


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    known = modules()
    return {name: imports(name, path, known) for name, path in known.items()}


def test_every_module_has_a_layer(graph):
    assert [m for m in graph if layer(m) < 0] == []


def test_no_import_goes_up_the_layers(graph):
    up = {(a, b) for a, targets in graph.items() for b in targets if layer(b) > layer(a)}
    assert sorted(up - set(NOT_YET)) == [], "imports up the layers (LAYERS lists them lowest first)"
    assert sorted(set(NOT_YET) - up) == [], "turned: take them out of NOT_YET"


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles of ``graph`` (Tarjan's strongly connected components of more than one module)."""
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in list(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_circle(graph):
    assert circles(graph) == []


def test_the_checks_can_fail(tmp_path):
    """A hardware module importing the application is found (also inside a function), and so is a circle."""
    p = tmp_path / "vehicle.py"
    p.write_text("def f():\n    from simstack.glidersim.runner import fly\n")
    known = {"drivers.vehicle": p, "simstack.glidersim.runner": p}
    assert imports("drivers.vehicle", p, known) == {"simstack.glidersim.runner"}
    assert layer("drivers.vehicle") < layer("simstack.glidersim.runner")
    assert layer("simstack.guidance.cli") == len(LAYERS) - 1 > layer("simstack.glidersim.dr_check")
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
