"""Delay compensation methods, on their own."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rss_pin.simulator.delay import ContactEstimator, make_method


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
