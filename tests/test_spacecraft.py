"""Spacecraft dynamics against closed forms and conservation laws."""

import math

import numpy as np
import pytest

from rss_pin import NonFiniteInputError
from rss_pin.allocation.spacecraft import RigidBodySpacecraft, Spacecraft, mass_matrix


@pytest.mark.parametrize("dt", [1e-3, 0.05, 0.5])
def test_constant_force_gives_the_exact_parabola(dt):
    sc = Spacecraft(dt)
    F = np.array([10.0, -5.0, 2.0, 1.0, 0.5, -0.25])
    acc = np.linalg.solve(sc.M, F)
    n = int(round(4.0 / dt))
    for _ in range(n):
        sc.step(F)
    T = n * dt
    np.testing.assert_allclose(sc.v, acc * T, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(sc.x, 0.5 * acc * T * T, rtol=1e-11, atol=1e-14)


def test_zero_g_keeps_velocity():
    sc = Spacecraft(1e-3, v=[0.1, 0, 0, 0, 0, 0.02])
    for _ in range(1000):
        sc.step(np.zeros(6))
    np.testing.assert_allclose(sc.v, [0.1, 0, 0, 0, 0, 0.02], atol=1e-15)
    np.testing.assert_allclose(sc.x[[0, 5]], [0.1, 0.02], rtol=1e-12)


def test_spring_and_damper_are_exact():
    m, k, b = 500.0, 2000.0, 300.0
    M = mass_matrix(m, (1.0, 1.0, 1.0))
    K = np.zeros((6, 6))
    K[0, 0] = k
    B = np.zeros((6, 6))
    B[1, 1] = b
    sc = Spacecraft(0.01, M=M, K=K, B=B, x=[0.2, 0, 0, 0, 0, 0], v=[0, 0.3, 0, 0, 0, 0])
    for _ in range(300):
        sc.step(np.zeros(6))
    T = 3.0
    w = math.sqrt(k / m)
    assert math.isclose(sc.x[0], 0.2 * math.cos(w * T), abs_tol=1e-12)  # undamped oscillation
    assert math.isclose(sc.v[1], 0.3 * math.exp(-b / m * T), rel_tol=1e-11)  # exponential decay


def test_bad_parameters_raise():
    with pytest.raises(ValueError, match="positive definite"):
        Spacecraft(1e-3, M=np.diag([1, 1, 1, 1, 1, -1.0]))
    with pytest.raises(ValueError, match="dt"):
        Spacecraft(0.0)
    with pytest.raises(NonFiniteInputError):
        Spacecraft(1e-3).step([np.nan, 0, 0, 0, 0, 0])


def test_torque_free_spin_conserves_angular_momentum():
    inertia = np.diag([120.0, 150.0, 100.0])
    sc = RigidBodySpacecraft(1e-3, inertia=inertia)
    sc.L = sc.R @ inertia @ np.array([0.3, 0.05, -0.2])  # an asymmetric tumble
    L0, E0 = sc.L.copy(), sc.energy()
    for _ in range(10_000):
        sc.step(np.zeros(6))
    np.testing.assert_allclose(sc.L, L0, rtol=0, atol=1e-12)
    assert abs(sc.energy() - E0) / E0 < 1e-5  # energy: bounded error of a midpoint scheme
    np.testing.assert_allclose(sc.R.T @ sc.R, np.eye(3), atol=1e-12)


def test_axisymmetric_body_precesses_at_the_closed_form_rate():
    I1, I3 = 120.0, 80.0
    sc = RigidBodySpacecraft(1e-3, inertia=np.diag([I1, I1, I3]))
    w0 = np.array([0.1, 0.0, 0.5])
    sc.L = I1 * np.array([w0[0], w0[1], 0]) + I3 * np.array([0, 0, w0[2]])
    T = 5.0
    for _ in range(int(T / 1e-3)):
        sc.step(np.zeros(6))
    w_body = np.linalg.inv(sc.inertia) @ (sc.R.T @ sc.L)
    # Euler: w1' = Omega w2, w2' = -Omega w1 with Omega = (I1 - I3)/I1 w3
    Omega = (I1 - I3) / I1 * w0[2]
    expected = np.array([0.1 * math.cos(Omega * T), -0.1 * math.sin(Omega * T), 0.5])
    np.testing.assert_allclose(w_body, expected, atol=1e-6)


def test_rigid_body_translation_and_torque_about_a_principal_axis():
    sc = RigidBodySpacecraft(0.01)
    for _ in range(100):
        sc.step([5.0, 0, 0, 0, 0, 2.0])
    assert math.isclose(sc.vc[0], 5.0 / sc.mass * 1.0, rel_tol=1e-12)
    assert math.isclose(sc.c[0], 0.5 * 5.0 / sc.mass, rel_tol=1e-12)
    assert math.isclose(sc.omega()[2], 2.0 / sc.inertia[2, 2], rel_tol=1e-12)
