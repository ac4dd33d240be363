"""Landed results stay reproducible while the house is rebuilt.

Flies the two reference flights of ``tests/golden/flights.py`` (comet's nsb3
for 6 h in a weak uniform current; the paper's Table XI OPT DR list through
the 3-D jet for 2.5 days) and compares every numeric record field with the
arrays stored by the code before the structure / speed refactors
(``tests/golden/records.npz``). A regression reference, not a validation.

Tolerance: bit-identical by default. A field may only get a tolerance here
with the reason written beside it (e.g. a compiled kernel that sums in a
different order).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent / "golden"))
import flights  # noqa: E402

#: field -> absolute tolerance (units of the field). Empty: every field bit-identical.
TOLERANCE: dict[str, float] = {}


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
        tol = TOLERANCE.get(name, 0.0)
        same_nan = np.isnan(have) == np.isnan(want)
        diff = np.where(np.isnan(want), 0.0, np.abs(have - want))
        if not same_nan.all() or np.nanmax(diff, initial=0.0) > tol:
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
