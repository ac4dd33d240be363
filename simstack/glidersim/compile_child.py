"""The compile child of :mod:`simstack.glidersim.kernel_cache`: flies a few minutes so numba compiles every kernel.

Why a module of its own: it flies (the runner, the built-in straight mission), so it sits above the
runner, while the cache check that spawns it sits below the compiled engine.
"""

from __future__ import annotations


def main() -> int:
    """Fly 600 s of the straight mission with the compiled engine (compiling into the cache)."""
    from drivers.vehicle import paper_glider
    from simstack.glidersim.runner import fly
    from simstack.glidersim.tactical import straight_mission

    res = fly(straight_mission(), vehicle=paper_glider(), record=False, max_mission_s=600.0, engine="compiled")
    if res.meta["engine"] != "compiled":
        raise SystemExit(f"kernel_cache: the compiled engine did not fly: {res.meta['engine_why']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
