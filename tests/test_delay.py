"""Delay compensation methods and the contact estimator, on their own."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rss_pin.simulator.delay import ContactEstimator, make_method


def test_estimator_recovers_stiffness_damping_and_meeting_point():
    est = ContactEstimator()
    k, c, d0 = 2.5e5, 900.0, 0.003
    t = np.linspace(0, 1, 300)
    d = d0 + 1e-3 * (1.2 + np.sin(7 * t))
    dd = 7e-3 * np.cos(7 * t)
    for di, ddi in zip(d, dd, strict=True):
        est.update(di, ddi, k * (di - d0) + c * ddi)
    assert est.stiffness == pytest.approx(k, rel=1e-8)
    assert est.damping == pytest.approx(c, rel=1e-6)
    assert est.meeting == pytest.approx(d0, abs=1e-10)
    assert est.force(d0 - 1e-4, 0.1) == 0.0  # before the surfaces meet: nothing
    assert est.force(d0 + 1e-3, -10.0) == 0.0  # never pulls


def test_estimator_ignores_samples_out_of_contact():
    est = ContactEstimator()
    for _ in range(10):
        est.update(-0.05, 0.05, 0.3)  # noise, no contact
    assert not est.ready and est.force(0.01, 0.0) == 0.0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 500.0), st.floats(-0.1, 0.1)), min_size=1, max_size=60))
def test_passivity_never_lets_the_port_give_energy(samples):
    mu, dt = 307.7, 0.004
    m = make_method("passivity", ContactEstimator(), dt, 0.004, mu)
    for f_m, dd in samples:
        f = m.normal_force(f_m, dd)
        assert 0.0 <= f <= max(f_m, 0.0) + 1e-12
        # the held force's exact change of penetration over the tick
        m.observe(f, dd * dt - f * dt * dt / (2 * mu))
        if f_m > m.estimator.threshold:
            assert m.energy >= -1e-9


def test_unknown_method_is_refused():
    with pytest.raises(ValueError, match="unknown compensation 'magic'"):
        make_method("magic", ContactEstimator(), 0.004, 0.0, 1.0)


def test_warm_leaves_the_estimate_as_it_was():
    """``warm`` loads the update's compiled calls on copies: the estimate and what follows it are
    those of an estimator never warmed."""
    a, b = ContactEstimator(), ContactEstimator()
    for e in (a, b):
        for k in range(4):
            e.update(1e-3 * k, 0.01, 100.0 * k + 50.0)
    a.warm()
    for e in (a, b):
        e.update(5e-3, 0.0, 600.0)
    np.testing.assert_array_equal(a.A, b.A)
    np.testing.assert_array_equal(a.y, b.y)
    assert a.n == b.n and np.array_equal(a.theta, b.theta)
