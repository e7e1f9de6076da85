"""Translational propagator: exact against the closed-form Clohessy-Wiltshire and free motion."""

import numpy as np
import pytest
from scipy.linalg import expm

from rss_pin.simulator.orbit import (
    ALONG,
    CROSS,
    RADIAL,
    Propagator,
    _x_minus_sin,
    cw_closed_form,
    lab_from_hill,
    system_matrix,
    transition,
)


@pytest.mark.parametrize("approach", ["vbar", "rbar"])
@pytest.mark.parametrize("n", [1.1e-3, 0.05, 2.0])
def test_cw_steps_equal_the_closed_form(n, approach):
    P = Propagator(n, origin=[0.5, -0.2, 3.0], approach=approach)
    r0, v0 = np.array([0.3, -0.2, 0.1]), np.array([0.01, 0.02, -0.03])
    c, v = P.origin + r0, v0.copy()
    for _ in range(500):
        c, v = P.step(c, v, np.zeros(3), 0.004)
    r, w = cw_closed_form(r0, v0, n, 2.0, approach)
    np.testing.assert_allclose(c - P.origin, r, atol=1e-12)
    np.testing.assert_allclose(v, w, atol=1e-12)


@pytest.mark.parametrize("approach", ["vbar", "rbar"])
def test_closed_form_obeys_the_equations(approach):
    n, t, h = 0.3, 1.7, 1e-4
    r0, v0 = np.array([0.2, 0.1, -0.4]), np.array([-0.01, 0.03, 0.02])
    A = system_matrix(n, approach)
    _, vp = cw_closed_form(r0, v0, n, t + h, approach)
    _, vm = cw_closed_form(r0, v0, n, t - h, approach)
    r, v = cw_closed_form(r0, v0, n, t, approach)
    np.testing.assert_allclose((vp - vm) / (2 * h), (A @ np.concatenate([r, v]))[3:], atol=1e-8)


def test_free_motion_under_a_held_force_is_the_parabola():
    P = Propagator(None)
    c, v = P.step(np.zeros(3), np.array([1.0, 0, 0]), np.array([0.0, 2.0, 0.0]), 0.5)
    np.testing.assert_allclose(c, [0.5, 0.25, 0.0], atol=1e-14)
    np.testing.assert_allclose(v, [1.0, 1.0, 0.0], atol=1e-14)


@pytest.mark.parametrize("approach", ["vbar", "rbar"])
@pytest.mark.parametrize("n", [None, 1.1e-3, 0.05, 2.0, 30.0])
@pytest.mark.parametrize("h", [1e-6, 1e-4, 0.004, 0.1, 3.0])
def test_transition_is_the_augmented_systems_exponential(n, h, approach):
    # exp([[A, B], [0, 0]] h) = [[Phi, Gamma], [0, I]]: the closed forms against SciPy's Pade
    Z = np.zeros((9, 9))
    Z[:6, :6] = system_matrix(n, approach)
    Z[3:6, 6:] = np.eye(3)
    E = expm(Z * h)
    Phi, Gam = Propagator(n, approach=approach).matrices(h)
    np.testing.assert_allclose(Phi, E[:6, :6], rtol=0, atol=1e-12 * np.abs(E[:6, :6]).max())
    np.testing.assert_allclose(Gam, E[:6, 6:], rtol=0, atol=1e-12 * np.abs(E[:6, 6:]).max())


def test_transition_keeps_its_small_terms():
    # at n h = 1e-7 the coupling terms ~ (n h)^3 would be lost to cancellation in x - sin(x), 1 - cos(x)
    for x in (1e-7, 1e-3, 0.0999, 0.1, 0.5):
        series = sum((-1) ** k * x ** (2 * k + 3) / np.prod(np.arange(1, 2 * k + 4)) for k in range(8))
        assert _x_minus_sin(x) == pytest.approx(series, rel=2e-16)
    n, h = 1e-3, 1e-4
    Phi, Gam = transition(n, h)
    # Gamma's along-from-radial entry: -2 (x - sin x) / n^2 = -n h^3 / 3 (1 - x^2 / 20 ...)
    x = n * h
    assert Gam[ALONG, RADIAL] == pytest.approx(-n * h ** 3 / 3 * (1 - x * x / 20), rel=1e-12)
    assert Phi[ALONG, RADIAL] == pytest.approx(-n ** 3 * h ** 3, rel=1e-12)  # -6 (x - sin x)


@pytest.mark.parametrize("approach, radial, along, cross", [("vbar", 2, 0, (1, 1.0)), ("rbar", 0, 2, (1, -1.0))])
def test_each_approach_puts_the_hill_axes_where_it_says(approach, radial, along, cross):
    n = 0.1
    A = system_matrix(n, approach)
    assert A[3 + radial, radial] == pytest.approx(3 * n * n)  # the tidal push outward
    assert A[3 + radial, 3 + along] == pytest.approx(2 * n)  # Coriolis, both ways
    assert A[3 + along, 3 + radial] == pytest.approx(-2 * n)
    axis, sign = cross
    assert A[3 + axis, axis] == pytest.approx(-n * n)
    P = lab_from_hill(approach)
    assert np.linalg.det(P) == pytest.approx(1.0)  # {L} stays right-handed
    assert P[axis, CROSS] == sign
    # a body at rest one metre out along the radial drifts back along -along-track
    r0 = np.zeros(3)
    r0[radial] = 1.0
    r, _ = cw_closed_form(r0, np.zeros(3), n, 1.0, approach)
    assert r[along] < 0 and r[radial] > 1.0


def test_an_unknown_approach_is_refused():
    with pytest.raises(ValueError, match="hbar"):
        Propagator(0.1, approach="hbar")
