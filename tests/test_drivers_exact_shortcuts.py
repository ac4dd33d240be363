"""The driver's speed shortcuts give the very bits of the code they stand in for.

Why: the driver shares the solved glide table between drivers, takes two oscillator nodes in one
call and writes the heel's turn rate without a sign multiply. Each is only allowed if it is exact: these tests compare each shortcut with the plain
computation bit for bit (``float.hex``, so the sign of a zero counts) on many random inputs,
zeros and repeats included. The golden records (``tests/test_golden_records.py``) check the
whole flight; these say which shortcut broke if one does.
"""

from __future__ import annotations

import math
import random

import pytest

from drivers.environment import Environment
from drivers.flight import GlideTable
from drivers.pitch import PitchOscillator
from drivers.simdrvr import SimDriver
from drivers.state import StartState
from drivers.vehicle import comet
from simstack.geo import LocalFrame
from simstack.ocean import UniformCurrent


def bits(values) -> list[str]:
    """Each value as its exact bits (floats as hex, the rest as repr)."""
    return [v.hex() if isinstance(v, float) else repr(v) for v in values]


def some_floats(rng: random.Random, n: int, scale: float) -> list[float]:
    vals = [rng.uniform(-scale, scale) for _ in range(n)]
    return vals + [0.0, -0.0, scale, -scale]


@pytest.mark.parametrize("wn, zeta", [(0.217, 0.33), (1.3, 0.05), (0.05, 0.9)])
def test_oscillator_node_pairs_are_the_single_calls_bit_for_bit(wn, zeta):
    osc = PitchOscillator(wn, zeta)
    rng = random.Random(1)
    for p, q, t0, tm, t1 in zip(some_floats(rng, 300, 0.8), some_floats(rng, 300, 0.05),
                                some_floats(rng, 300, 0.8), some_floats(rng, 300, 0.8), some_floats(rng, 300, 0.8)):
        h = rng.choice([1e-6, 0.3, 1.0, 2.0, 4.47, 37.0])
        pm, qm = osc.after_ramp(p, q, t0, t0, h)
        assert bits(osc.free_swing(p, q, t0, h)) == bits((pm, qm, *osc.after_ramp(pm, qm, t0, t0, h)))
        want = (*osc.after_parabola(p, q, t0, tm, t1, h, 0.5 * h), *osc.after_parabola(p, q, t0, tm, t1, h, h))
        assert bits(osc.parabola_nodes(p, q, t0, tm, t1, h)) == bits(want)
        env = osc.snap_envelope(p - t0, q)
        assert osc.time_to_snap(p - t0, q).hex() == (math.log(env) / osc.sigma if env > 1.0 else 0.0).hex()


def test_a_fin_only_move_from_rest_leaves_the_pitch_exactly_on_the_static_pitch():
    """The integrator's rest shortcut: after_parabola about a constant static pitch, from rest on it,
    gives t + 0.0 and a zero rate (what the shortcut uses without the two calls)."""
    osc = PitchOscillator(0.217, 0.33)
    rng = random.Random(2)
    for t in some_floats(rng, 400, 0.9):
        for h in (1e-3, 0.5, 1.0, 4.47):
            for rate in (0.0, -0.0):
                pm, qm, p1, q1 = osc.parabola_nodes(t, rate, t, t, t, h)
                assert pm.hex() == p1.hex() == (t + 0.0).hex()
                assert qm == 0.0 and q1 == 0.0


def test_one_solved_glide_table_per_hull():
    a, b = comet().glide_table(), comet().glide_table()
    assert a is b
    fresh = GlideTable(comet().cd0, comet().cd1_value, comet().aw + comet().ah, stall_aoa_rad=comet().stall_aoa_rad)
    assert bits(a.alpha + a.factor + a.gamma) == bits(fresh.alpha + fresh.factor + fresh.gamma)
    other = comet().with_(cd0=comet().cd0 * 1.1).glide_table()
    assert other is not a and other.min_pitch_rad != a.min_pitch_rad


def test_heel_turn_memo_gives_the_direct_formula():
    drv = SimDriver(comet(), Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.3, 7.4), water_depth_m=45.0),
                    StartState())
    assert drv._k_roll != 0.0  # comet heels: the memo is in use
    rng = random.Random(4)
    fins = [rng.uniform(-0.45, 0.45) for _ in range(50)] + [0.0, -0.0, 0.0]
    for k in range(500):
        fin = fins[(k // 3) % len(fins)] if k % 5 else rng.choice(fins)
        U, uh, gamma = rng.uniform(0.0, 0.6), rng.choice([0.0, rng.uniform(0.0, 0.5)]), rng.uniform(-0.8, 0.8)
        stalled = rng.random() < 0.2
        got = drv._node_turn_rate(U, uh, gamma, stalled, fin)
        # the rate as written before the memo
        if uh == 0.0:
            want = 0.0
        else:
            sp = uh * drv._inv_cos_g0
            u_fin = sp if stalled and sp < U else U
            r = drv._k_turn * fin
            r += drv._k_roll * math.sin(drv._roll0 + drv._roll_fin * fin) * (1.0 if gamma > 0 else -1.0)
            want = u_fin * r
        assert got.hex() == want.hex()
