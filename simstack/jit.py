"""The project's one ``njit``: numba when it is there and wanted, the plain Python function otherwise.

Why one decorator: every compiled kernel (the planner's, the gridded fields', the glider cycle's)
must honour ``SIMSTACK_NO_NUMBA=1`` the same way -- the very same functions then run uncompiled,
which is the reference the compiled path is checked against -- and must cache its machine code on
disk (``cache=True``) so only the first run pays the compile. ``fastmath`` stays off: the compiled
path must give the Python path's floats bit for bit.

numba is imported on first use of :func:`njit`, not when this module is imported: ``simstack
--help`` and a short run never load it (``benchmarks/startup.py``).

Why the cache has a directory of its own per source: numba checks a cached function against its own
file only, so after an edit of a function it *calls* in another file (the kernels call across
``drivers/kernel`` and ``simstack/control/kernel``) it would load the old machine code. The cache
lives in ``<cache>/simstack-kernels-<hash of every kernel source, numba and Python version>``
(``<cache>``: ``NUMBA_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME`` or ``~/.cache``), so any edit or
upgrade compiles afresh instead.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path
from typing import Any, Callable, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

__all__ = ["njit", "numba_enabled", "cache_dir"]

_ROOT = Path(__file__).resolve().parents[1]
#: the sources the kernels are built from, the cycle's, the planner's and the grids' (a change in any of them
#: must recompile every kernel: they call across files)
KERNEL_SOURCES = ("drivers", "simstack/control", "simstack/glidersim/kernel_loop.py", "simstack/jit.py",
                  "simstack/pymath_k.py", "simstack/ddmm_k.py",
                  "simstack/ocean/grid_kernel.py", "simstack/planner/fastcost.py")
_cache_dir: str | None = None


def numba_enabled() -> bool:
    """numba is installed and not switched off with ``SIMSTACK_NO_NUMBA=1``."""
    if os.environ.get("SIMSTACK_NO_NUMBA", "") not in ("", "0"):
        return False
    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a dependency; a stripped install runs uncompiled
        return False
    return True


def cache_dir() -> str:
    """Where the kernels' machine code is cached: one directory per version of their sources."""
    global _cache_dir
    if _cache_dir is None:
        import numba

        h = hashlib.sha256(f"{numba.__version__} {sys.version}".encode())
        for name in KERNEL_SOURCES:
            p = _ROOT / name
            for f in sorted(p.rglob("*.py")) if p.is_dir() else [p]:
                h.update(str(f.relative_to(_ROOT)).encode())
                h.update(f.read_bytes())
        base = os.environ.get("NUMBA_CACHE_DIR") or os.environ.get("XDG_CACHE_HOME") or \
            os.path.join(os.path.expanduser("~"), ".cache")
        name = f"simstack-kernels-{h.hexdigest()[:16]}"
        _cache_dir = ""  # none writable: compile in memory each run
        import tempfile

        for b in (base, tempfile.gettempdir()):
            try:
                os.makedirs(os.path.join(b, name), exist_ok=True)
            except OSError:
                continue
            if os.access(os.path.join(b, name), os.W_OK):
                _cache_dir = os.path.join(b, name)
                _prune(b, name)
                break
    return _cache_dir


def _prune(base: str, keep: str, most: int = 8) -> None:
    """Keep the ``most`` latest kernel caches beside ``keep`` (each edit or upgrade makes a new one)."""
    try:
        old = sorted((e for e in os.scandir(base) if e.name.startswith("simstack-kernels-") and e.name != keep),
                     key=lambda e: e.stat().st_mtime, reverse=True)[most - 1:]
        import shutil

        for e in old:
            shutil.rmtree(e.path, ignore_errors=True)
    except OSError:  # pragma: no cover - a cache we cannot tidy is only a cache
        pass


def njit(f: F) -> F:
    """``numba.njit(cache=True, fastmath=False, error_model="numpy")`` of ``f``, or ``f`` itself."""
    if not numba_enabled():
        return f
    import numba

    where = cache_dir()
    if where:
        numba.config.CACHE_DIR = where  # (numba picks the cache's place when a function is decorated)
    return numba.njit(cache=bool(where), fastmath=False, error_model="numpy")(f)
