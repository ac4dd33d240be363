"""One jet formula: the planner's compiled current kernel is held to the reference field.

``simstack.ocean.jet.MeanderingJet`` (eqs 13-15, numpy) is the reference;
``simstack.planner.fastcost._current`` evaluates the same fields with scalar
math inside the compiled edge kernel. Sampled over the paper's 3-D jet (the
dimensional jet plus the wind surface layer) at points spread over the
domain, depth and the 2.5-day window, the two agree to rounding.
"""

from __future__ import annotations

import numpy as np

from simstack.ocean.jet import paper_3d_jet
from simstack.planner.fastcost import _current, compile_field


def test_compiled_kernel_is_the_reference_jet():
    field = paper_3d_jet()
    table = compile_field(field)
    assert table is not None
    rng = np.random.default_rng(7)
    x = rng.uniform(-50e3, 400e3, 400)
    y = rng.uniform(-150e3, 150e3, 400)
    z = rng.uniform(0.0, 100.0, 400)
    t = rng.uniform(0.0, 2.5 * 86400.0, 400)
    u_ref, v_ref = field.velocity(x, y, z, t)
    got = np.array([_current(table.codes, table.params, *p) for p in zip(x, y, z, t)])
    assert np.max(np.hypot(u_ref, v_ref)) > 0.5  # the jet's core is in the sample
    np.testing.assert_allclose(got[:, 0], u_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got[:, 1], v_ref, rtol=0, atol=1e-12)
