"""Translational propagator: exact against the closed-form Clohessy-Wiltshire and free motion."""

import numpy as np
import pytest

from rss_pin.simulator.orbit import Propagator, cw_closed_form, system_matrix


@pytest.mark.parametrize("n", [1.1e-3, 0.05, 2.0])
def test_cw_steps_equal_the_closed_form(n):
    P = Propagator(n, origin=[0.5, -0.2, 3.0])
    r0, v0 = np.array([0.3, -0.2, 0.1]), np.array([0.01, 0.02, -0.03])
    c, v = P.origin + r0, v0.copy()
    for _ in range(500):
        c, v = P.step(c, v, np.zeros(3), 0.004)
    r, w = cw_closed_form(r0, v0, n, 2.0)
    np.testing.assert_allclose(c - P.origin, r, atol=1e-12)
    np.testing.assert_allclose(v, w, atol=1e-12)


def test_closed_form_obeys_the_equations():
    n, t, h = 0.3, 1.7, 1e-4
    r0, v0 = np.array([0.2, 0.1, -0.4]), np.array([-0.01, 0.03, 0.02])
    A = system_matrix(n)
    _, vp = cw_closed_form(r0, v0, n, t + h)
    _, vm = cw_closed_form(r0, v0, n, t - h)
    r, v = cw_closed_form(r0, v0, n, t)
    np.testing.assert_allclose((vp - vm) / (2 * h), (A @ np.concatenate([r, v]))[3:], atol=1e-8)


def test_free_motion_under_a_held_force_is_the_parabola():
    P = Propagator(None)
    c, v = P.step(np.zeros(3), np.array([1.0, 0, 0]), np.array([0.0, 2.0, 0.0]), 0.5)
    np.testing.assert_allclose(c, [0.5, 0.25, 0.0], atol=1e-14)
    np.testing.assert_allclose(v, [1.0, 1.0, 0.0], atol=1e-14)
