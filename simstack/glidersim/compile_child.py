"""The compile child of :mod:`simstack.glidersim.kernel_cache`: flies a few minutes so numba compiles every kernel.

Why a module of its own: it flies (the runner, the built-in straight mission), so it sits above the
runner, while the cache check that spawns it sits below the compiled engine.
"""

from __future__ import annotations


def main() -> int:
    """Fly 600 s of the straight mission with each engine (compiling into the cache): the compiled loop
    calls the kernels from inside ``fly_cycles``, the Python loop calls them one by one (each its own
    entry point), so both are flown."""
    from drivers.vehicle import paper_glider
    from simstack.glidersim.runner import fly
    from simstack.glidersim.tactical import straight_mission

    for engine in ("compiled", "python"):
        res = fly(straight_mission(), vehicle=paper_glider(), record=True, max_mission_s=600.0, engine=engine)
        if res.meta["engine"] != engine:
            raise SystemExit(f"kernel_cache: the {engine} engine did not fly: {res.meta['engine_why']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
