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


def test_estimator_finds_coulomb_friction_from_a_slide_and_none_from_noise():
    # a contact that sticks, then slides: the tangential force reaches mu f only while it slides
    rng = np.random.default_rng(3)
    est = ContactEstimator()
    f = 200.0 * np.sin(np.linspace(0.05, np.pi - 0.05, 60))
    slip = np.linspace(0.0, 3e-3, 60)  # the regularised law's: mu f min(1, slip / 1 mm/s)
    for fi, si in zip(f, slip, strict=True):
        est.update_friction(fi, 0.25 * fi * min(1.0, si / 1e-3) + abs(rng.normal(0.0, 0.3)))
    assert est.friction == pytest.approx(0.25, abs=0.01)
    # a frictionless contact: the sensors' noise alone stays below the floor
    quiet = ContactEstimator()
    for fi in f:
        quiet.update_friction(fi, abs(rng.normal(0.0, 0.3)) * np.sqrt(2))
    assert quiet.friction == 0.0
    # samples at forces the noise dominates never count
    weak = ContactEstimator()
    weak.update_friction(5.0, 2.0)
    assert weak.friction == 0.0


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
