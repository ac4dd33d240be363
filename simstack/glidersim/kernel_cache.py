"""The compiled engine's machine code: compiled once per machine, in a child process, into the cache.

Why a child process: compiling the kernels (numba / LLVM, ~25 s CPU once per machine and source
version) peaks at ~250 MiB more than the process that asks for it; ``simstack paper`` would then
peak near 470 MiB on its first run instead of ~235 (issue 14 asks for <= 400 MiB). Compiled in a
short child that exits, the memory is returned at once, and the run that asked loads the cached
code (:func:`simstack.jit.cache_dir`) as every later run does. The child flies a few minutes of the
built-in straight mission with ``engine="compiled"``, which compiles every kernel the loop calls
(:mod:`simstack.glidersim.compile_child`: it flies, so it sits above the runner; this module only
spawns it and so stays below the compiled engine that asks).

``python -m simstack.glidersim.kernel_cache`` compiles (if needed) and says where the cache is.
"""

from __future__ import annotations

import os
import subprocess
import sys
from typing import Any

__all__ = ["ensure_compiled", "is_cached", "machine_code_ready"]

CHILD_ENV = "SIMSTACK_KERNEL_COMPILE_CHILD"  #: set in the compile child (it compiles, it does not spawn another)


def is_cached(dispatcher: Any) -> bool:
    """The numba dispatcher's machine code is in the disk cache for its present source (False if it
    cannot tell: the caller then compiles in-process, as numba would anyway)."""
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except Exception:  # numba's cache internals moved: not known, so not cached
        return False


def ensure_compiled(kernel_loop: Any) -> str:
    """Compile the kernels in a child process unless the cache has them; returns what was done."""
    from simstack.jit import cache_dir

    if os.environ.get(CHILD_ENV) == "1":
        return "compiling (the compile child)"
    if not cache_dir():
        return "no writable cache: the kernels compile in this process"
    if is_cached(kernel_loop.fly_cycles):
        return "cached"
    r = subprocess.run([sys.executable, "-m", "simstack.glidersim.compile_child"], capture_output=True,
                       text=True, env={**os.environ, CHILD_ENV: "1"})
    if r.returncode != 0:  # the run then compiles in-process: slower to start, the same numbers
        return f"the compile child failed ({r.stderr.strip().splitlines()[-1:] or r.returncode})"
    return "compiled in a child process"


def machine_code_ready() -> str:
    """Make the kernels' machine code ready before a run's first kernel call (both engines call the
    kernels): from the cache, or compiled once in the child, so a cold cache does not compile inside
    the run and leave LLVM's memory in it; says what was done (the run's ``meta``)."""
    from simstack.jit import numba_enabled

    if not numba_enabled():
        return "uncompiled (SIMSTACK_NO_NUMBA)"
    from simstack.glidersim import kernel_loop

    return ensure_compiled(kernel_loop)


def main() -> int:
    """Compile the kernels unless cached and say where the cache is."""
    from simstack.glidersim import kernel_loop
    from simstack.jit import cache_dir

    print(f"kernels: {ensure_compiled(kernel_loop)}; cache {cache_dir() or '(none)'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
