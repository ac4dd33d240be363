"""Current fields against closed forms and independent differentiation."""

import math

import numpy as np
import pytest

from simstack.ocean import (
    DimensionalJet,
    MeanderingJet,
    SumField,
    UniformCurrent,
    WindSurfaceLayer,
    paper_3d_jet,
)


def _complex_step(f, z, h=1e-20):
    """d f / d z by the complex-step method: exact to rounding, no cancellation."""
    return np.imag(f(z + 1j * h)) / h


def test_jet_velocity_equals_derivatives_of_stream_function():
    """u = -dphi/dy, v = dphi/dx at 10 000 random points, far from y = 0 too."""
    rng = np.random.default_rng(7)
    n = 10_000
    x = rng.uniform(-8, 8, n)
    y = rng.uniform(-4, 4, n)
    t = rng.uniform(0, 40, n)
    jet = MeanderingJet()

    def phi(xx, yy):
        B = jet.B0 + jet.eps * np.cos(jet.omega * t + jet.theta)
        th = jet.k * (xx - jet.c * t)
        return 1 - np.tanh((yy - B * np.cos(th)) / np.sqrt(1 + jet.k**2 * B**2 * np.sin(th) ** 2))

    u_ref = -_complex_step(lambda yy: phi(x, yy), y.astype(complex))
    v_ref = _complex_step(lambda xx: phi(xx, y), x.astype(complex))
    u, v = jet.velocity(x, y, 0.0, t)
    assert np.max(np.abs(u - u_ref)) < 1e-8
    assert np.max(np.abs(v - v_ref)) < 1e-8
    # the -k^2 B y cos(theta) term matters far from the axis: dropping it is caught
    far = np.abs(y) > 2
    assert far.sum() > 1000
    # and central finite differences of the stream function agree too
    h = 1e-6
    v_fd = (jet.stream_function(x + h, y, t) - jet.stream_function(x - h, y, t)) / (2 * h)
    assert np.max(np.abs(v - v_fd)) < 1e-8


def test_jet_stream_function_matches_velocity_helper():
    jet = MeanderingJet()
    assert jet.stream_function(0.0, 1e6, 0.0) == pytest.approx(0.0, abs=1e-12)
    assert jet.stream_function(0.0, -1e6, 0.0) == pytest.approx(2.0, abs=1e-12)


def test_call_counter_counts_points():
    jet = MeanderingJet()
    jet.velocity(0.0, 0.0, 0.0, 0.0)
    jet.velocity(np.zeros(5), np.zeros(5), 0.0, 0.0)
    assert jet.calls == 6
    assert jet.reset_calls() == 6 and jet.calls == 0


def test_dimensional_jet_is_scaled_dimensionless_jet():
    jet = MeanderingJet()
    dim = DimensionalJet(jet)
    x, y, t = 53_000.0, -12_000.0, 2.378 * 86400
    u, v = dim.velocity(x, y, 50.0, t)
    u0, v0 = jet.velocity(x / 40_000, y / 40_000, 0.0, t / (3 * 86400))
    assert (float(u), float(v)) == (float(u0), float(v0))


def test_wind_layer_closed_form():
    w = WindSurfaceLayer()
    t = np.array([0.0, 0.25 * math.pi / (2 * 0.4) * 3 * 86400])
    u, v = w.velocity(0.0, 0.0, np.array([0.0, 7.5]), t)
    assert u[0] == pytest.approx(0.5)
    assert u[1] == pytest.approx(0.5 * math.cos(math.pi / 4) * 0.5)
    u_deep, _ = w.velocity(0.0, 0.0, 15.0, 0.0)
    assert float(u_deep) == 0.0 and np.all(v == 0)


def test_sum_field_adds_and_counts_once():
    f = UniformCurrent(0.1, -0.2) + UniformCurrent(0.05, 0.0)
    assert isinstance(f, SumField)
    u, v = f.velocity([0, 1], [0, 1], 0, 0)
    assert np.allclose(u, 0.15) and np.allclose(v, -0.2)
    assert f.calls == 2
    p = paper_3d_jet()
    p.velocity(0, 0, 0, 0)
    assert p.calls == 1 and all(q.calls == 0 for q in p.parts)


def test_uniform_rejects_nan():
    with pytest.raises(ValueError):
        UniformCurrent(float("nan"), 0.0)


@pytest.mark.parametrize("omega", [0.4, 0.0])
def test_jet_max_speed_bounds_the_whole_plane(omega):
    """The planner's admissible heuristic rests on this bound: no sample may exceed it."""
    jet = MeanderingJet(omega=omega)
    rng = np.random.default_rng(3)
    n = 500_000
    u, v = jet.velocity(rng.uniform(-30, 30, n), rng.uniform(-10, 10, n), 0.0, rng.uniform(0, 60, n))
    bound = jet.max_speed()
    assert np.max(np.hypot(u, v)) <= bound
    assert bound < 1.2 * np.max(np.hypot(u, v))  # and it is not uselessly loose


def test_jet_speed_reduction_matches_the_velocity():
    """max_speed works in (B, th, eta); the reduced |(u, v)| must be the field's own speed."""
    from simstack.ocean.jet import jet_speed

    jet = MeanderingJet()
    rng = np.random.default_rng(5)
    n = 200_000
    x, y, t = rng.uniform(-30, 30, n), rng.uniform(-8, 8, n), rng.uniform(0, 60, n)
    u, v = jet.velocity(x, y, 0.0, t)
    B = jet.amplitude(t)
    th = jet.k * (x - jet.c * t)
    eta = (y - B * np.cos(th)) / np.sqrt(1.0 + (jet.k * B * np.sin(th)) ** 2)
    np.testing.assert_allclose(jet_speed(B, th, eta, jet.k), np.hypot(u, v), rtol=1e-12, atol=1e-300)


@pytest.mark.parametrize("params", [{}, dict(B0=0.5, eps=0.45, k=2.0), dict(B0=3.0, eps=0.0, k=0.3)])
def test_jet_max_speed_is_not_below_a_dense_sample_or_an_independent_optimiser(params):
    """The bound (unpadded: /1.02) is at least the maximum of 500,000 random (B, th, eta) points
    near the axis (|eta| <= 4, where the peak is), and at least what scipy's L-BFGS-B finds from
    12 random starts over the whole box -- an optimiser independent of the pattern search."""
    from scipy.optimize import minimize

    from simstack.ocean.jet import jet_speed

    jet = MeanderingJet(**params)
    lo, hi = jet.B0 - abs(jet.eps), jet.B0 + abs(jet.eps)
    true_max = jet.max_speed() / 1.02
    rng = np.random.default_rng(11)
    n = 500_000
    sample = jet_speed(rng.uniform(lo, hi, n), rng.uniform(0, 2 * math.pi, n), rng.uniform(-4, 4, n), jet.k)
    assert true_max >= sample.max()
    assert true_max < sample.max() * (1 + 1e-2)  # the sample gets close: the bound is not loose
    best = 0.0
    for _ in range(12):
        x0 = [rng.uniform(lo, hi), rng.uniform(0, 2 * math.pi), rng.uniform(-5, 5)]
        r = minimize(lambda p: -float(jet_speed(*p, jet.k)), x0, method="L-BFGS-B",
                     bounds=[(lo, hi), (0, 2 * math.pi), (-20, 20)])
        best = max(best, -float(r.fun))
    assert true_max >= best * (1 - 1e-12)


