"""Landed results stay reproducible while the house is rebuilt.

Flies the two reference flights of ``tests/golden/flights.py`` (comet's nsb3
for 6 h in a weak uniform current; the paper's Table XI OPT DR list through
the 3-D jet for 2.5 days) and compares every numeric record field with the
arrays stored by the code before the structure / speed refactors
(``tests/golden/records.npz``). A regression reference, not a validation.

Tolerance: each field within ``RTOL`` of its own scale (the largest stored
magnitude, at least 1 in the field's unit). Why not bit for bit: numpy's SIMD
``exp`` / ``tanh`` and numba's machine code differ between CPUs (with and
without AVX-512, ``NPY_DISABLE_CPU_FEATURES``, ``NUMBA_CPU_NAME=generic``) in
the last bit, and the 2.5-day jet flight carries that to 1.5e-11 m in
positions and 4e-8 m in the DR list (5e-13 and 1e-12 of their scale). RTOL
sits three decades above that and six below anything a model change moves
(a cycle, a yo, a centimetre); integer-valued fields (states, counters,
cycle times) stay exact in effect: one step of any of them is >> RTOL of its
scale. Bit-for-bit equality is kept where it is meaningful: between the two
engines in one process (tests/test_kernel_records.py, test_kernel_*.py).
A field may get a looser tolerance in ``TOLERANCE`` only with its reason.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / "golden"))
import flights  # noqa: E402

#: Relative to the field's own scale: holds across CPUs, fails on any model change (see the docstring).
RTOL = 1e-9
#: field -> absolute tolerance (units of the field) where RTOL is not enough, each with its reason. Empty.
TOLERANCE: dict[str, float] = {}


def tolerance(name: str, want: np.ndarray) -> float:
    """The absolute tolerance of field ``name`` (its unit): RTOL of its scale, or its TOLERANCE entry."""
    if name in TOLERANCE:
        return TOLERANCE[name]
    finite = np.abs(want[np.isfinite(want)])
    return RTOL * max(float(finite.max(initial=0.0)), 1.0)


@pytest.fixture(scope="module")
def stored() -> dict[str, dict[str, np.ndarray]]:
    z = np.load(flights.STORE)
    out: dict[str, dict[str, np.ndarray]] = {}
    for key in z.files:
        flight, name = key.split("/", 1)
        out.setdefault(flight, {})[name] = z[key]
    return out


@pytest.fixture(scope="module")
def flown(tmp_path_factory) -> dict[str, dict[str, np.ndarray]]:
    return flights.flights(tmp_path_factory.mktemp("golden"))


def differences(ref: dict[str, np.ndarray], got: dict[str, np.ndarray], flight: str) -> list[str]:
    """Every stored field of ``ref`` that ``got`` does not reproduce (within TOLERANCE), one line each
    (also used by tests/test_kernel_records.py for the compiled engine's records)."""
    if not set(got) >= set(ref):
        return [f"fields gone from the {flight} record: {sorted(set(ref) - set(got))}"]
    bad = []
    for name, want in ref.items():
        have = got[name]
        if have.shape != want.shape:
            bad.append(f"{name}: shape {have.shape} vs stored {want.shape}")
            continue
        tol = tolerance(name, want)
        same_nan = np.isnan(have) == np.isnan(want)
        same_inf = np.where(np.isinf(want), have == want, True)
        diff = np.where(np.isnan(want) | np.isinf(want), 0.0, np.abs(have - want))
        if not same_nan.all() or not same_inf.all() or np.nanmax(diff, initial=0.0) > tol:
            k = int(np.argmax(diff)) if same_nan.all() else int(np.argmin(same_nan))
            bad.append(f"{name}: max |diff| {np.nanmax(diff, initial=0.0):.3g} (tolerance {tol:g}) at row {k}: "
                       f"{have.flat[k]!r} vs stored {want.flat[k]!r}")
    return bad


@pytest.mark.parametrize("flight", ["nsb3", "table11"])
def test_reference_flight_records_did_not_move(stored, flown, flight):
    bad = differences(stored[flight], flown[flight], flight)
    assert not bad, f"{flight} record moved:\n" + "\n".join(bad)


def test_the_comparison_can_fail(stored, flown):
    """The check is not vacuous: swapping two same-unit fields (m_fin / c_fin) is seen."""
    ref = stored["nsb3"]
    assert not np.array_equal(ref["m_fin"], ref["c_fin"]) or not np.array_equal(ref["m_heading"], ref["c_heading"])
    assert len(ref["t_s"]) > 4000 and len(stored["table11"]["t_s"]) > 5000


def test_the_tolerance_passes_last_bits_and_fails_a_model_change(stored):
    """Every field moved by a few ulps (another CPU) passes; a millimetre in a position, one step of a
    state, one cycle shifted, a NaN appearing or a field gone each fail."""
    ref = stored["table11"]
    ulps = {k: np.nextafter(np.nextafter(v, np.inf), np.inf) * (1 + 3e-13) for k, v in ref.items()}
    assert differences(ref, ulps, "table11") == []

    def moved(name: str, change) -> list[str]:
        got = {k: v.copy() for k, v in ref.items()}
        got[name] = change(got[name])
        return differences(ref, got, "table11")

    def at(k: int, delta: float):
        def change(a: np.ndarray) -> np.ndarray:
            a.flat[k] += delta
            return a
        return change

    assert moved("xs_x_lmc", at(len(ref["xs_x_lmc"]) // 2, 1e-3))           # 1 mm of the true track
    assert moved("__dr_xy_m", at(7, 1e-3))                                  # 1 mm of a DR waypoint
    assert moved("x_dr_state", at(100, 1.0))                                # one state step
    assert moved("t_s", lambda a: np.concatenate([a[1:], a[-1:] + 4.0]))    # the record one cycle late
    assert moved("xs_water_vx", at(3, np.nan))                              # a NaN appears
    assert moved("xs_water_vx", at(3, 1e-6))                                # a current off by 1 um/s
    assert differences(ref, {k: v for k, v in ref.items() if k != "m_fin"}, "table11")


def _other_cpu_env(tmp: Path) -> dict[str, str]:
    """An environment in which numpy and numba use another CPU's code paths than this one's: numpy's
    SIMD dispatch off for every feature this CPU has above numpy's baseline (AVX2/AVX-512 on x86),
    numba compiling for a generic CPU into a cache of its own."""
    import os

    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    have = [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]
    env = {**os.environ, "NUMBA_CPU_NAME": "generic", "NUMBA_CACHE_DIR": str(tmp / "numba")}
    if have:
        env["NPY_DISABLE_CPU_FEATURES"] = " ".join(have)
    return env


@pytest.mark.slow
def test_the_records_hold_on_another_cpu(stored, tmp_path):
    """The jet flight (the one that moved on a CPU without AVX-512) flown in a process that computes
    with another CPU's instructions holds the stored records within the tolerance: what a new user's
    machine sees, checked on every machine."""
    import subprocess

    out = tmp_path / "table11.npz"
    run = subprocess.run([sys.executable, str(Path(flights.__file__)), "--only", "table11", "--out", str(out)],
                         env=_other_cpu_env(tmp_path), capture_output=True, text=True, timeout=1800)
    assert run.returncode == 0, run.stderr[-2000:]
    z = np.load(out)
    got = {k.split("/", 1)[1]: z[k] for k in z.files}
    assert differences(stored["table11"], got, "table11") == []
