"""The project's one ``njit``: numba when it is there and wanted, the plain Python function otherwise.

Why one decorator: every compiled kernel (the planner's, the gridded fields', the glider cycle's)
must honour ``SIMSTACK_NO_NUMBA=1`` the same way -- the very same functions then run uncompiled,
which is the reference the compiled path is checked against -- and must cache its machine code on
disk (``cache=True``) so only the first run pays the compile. ``fastmath`` stays off: the compiled
path must give the Python path's floats bit for bit.

numba is imported on first use of :func:`njit`, not when this module is imported: ``simstack
--help`` and a short run never load it (``benchmarks/startup.py``).
"""

from __future__ import annotations

import os
from typing import Any, Callable, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

__all__ = ["njit", "numba_enabled"]


def numba_enabled() -> bool:
    """numba is installed and not switched off with ``SIMSTACK_NO_NUMBA=1``."""
    if os.environ.get("SIMSTACK_NO_NUMBA", "") not in ("", "0"):
        return False
    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a dependency; a stripped install runs uncompiled
        return False
    return True


def njit(f: F) -> F:
    """``numba.njit(cache=True, fastmath=False, error_model="numpy")`` of ``f``, or ``f`` itself."""
    if not numba_enabled():
        return f
    import numba

    return numba.njit(cache=True, fastmath=False, error_model="numpy")(f)
