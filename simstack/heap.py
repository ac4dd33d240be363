"""Giving freed C-heap memory back to the operating system (glibc only; elsewhere a no-op).

Why: a long-lived process that handles bursts -- ``simstack serve`` parsing
hundreds of submissions, each allocating a few MB in whatever thread Zenoh
runs its callback on -- frees that memory, but glibc keeps it in its
per-thread arenas (only the top of the main heap is trimmed by itself), so
the process's RSS stays at its peak long after the burst. ``malloc_trim(0)``
walks every arena and returns their free pages to the kernel. musl, macOS and
Windows have no such call (their allocators return memory differently); there
:func:`trim` does nothing and says so.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import platform
from functools import lru_cache
from typing import Any

__all__ = ["trim", "can_trim"]


@lru_cache(maxsize=1)
def _glibc() -> Any:
    """glibc's handle if this process runs on glibc and it has ``malloc_trim``, else None."""
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc":
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        fn = libc.malloc_trim
    except (OSError, AttributeError):
        return None
    fn.argtypes, fn.restype = [ctypes.c_size_t], ctypes.c_int
    return fn


def can_trim() -> bool:
    """True when :func:`trim` can return memory here (glibc)."""
    return _glibc() is not None


def trim() -> bool:
    """Return the C heap's free pages to the OS (``malloc_trim(0)``); True if any memory was released."""
    fn = _glibc()
    return bool(fn(0)) if fn is not None else False
