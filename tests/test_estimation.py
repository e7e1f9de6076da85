"""Motion estimation against analytic motions, with and without encoder noise."""

import math

import numpy as np
import pinocchio as pin
import pytest

from rss_pin.zerog.estimation import CausalEstimator, causal_batch, commanded_body_motion, offline


def _motion(t, f=0.3):
    """An analytic motion: position and rotation about a fixed tilted axis, with exact body rates."""
    w = 2 * math.pi * f
    p = np.column_stack([0.2 * np.sin(w * t), 0.1 * np.cos(1.3 * w * t), 0.05 * np.sin(0.7 * w * t)])
    dp = np.column_stack([0.2 * w * np.cos(w * t), -0.13 * w * np.sin(1.3 * w * t), 0.035 * w * np.cos(0.7 * w * t)])
    ddp = np.column_stack([-0.2 * w * w * np.sin(w * t), -0.169 * w * w * np.cos(1.3 * w * t),
                           -0.0245 * w * w * np.sin(0.7 * w * t)])
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    th, dth, ddth = 0.4 * np.sin(w * t), 0.4 * w * np.cos(w * t), -0.4 * w * w * np.sin(w * t)
    R = np.array([pin.exp3(axis * x) for x in th])
    q = np.column_stack([np.cos(th / 2), np.outer(np.sin(th / 2), axis)])
    omega, alpha = np.outer(dth, axis), np.outer(ddth, axis)  # fixed axis: body = world rate
    v = np.einsum("nji,nj->ni", R, dp)
    a = np.einsum("nji,nj->ni", R, ddp) - np.cross(omega, v)
    return p, q, np.hstack([v, omega]), np.hstack([a, alpha])


@pytest.mark.parametrize("rate", [250.0, 1000.0])
def test_offline_is_exact_without_noise_and_useful_with_it(rate):
    t = np.arange(0, 20, 1 / rate)
    p, q, v, a = _motion(t)
    ve, ae = offline(t, p, q)
    inner = slice(int(rate), -int(rate))
    assert np.abs(ve - v)[inner].max() < 1e-6 and np.abs(ae - a)[inner].max() < 1e-4
    rng = np.random.default_rng(0)
    pn = p + rng.normal(size=p.shape) * 2e-6
    qn = q + rng.normal(size=q.shape) * 0.5e-5
    ve, ae = offline(t, pn, qn / np.linalg.norm(qn, axis=1)[:, None])
    amp_a = np.abs(a).max(axis=0)
    err = np.sqrt(((ae - a)[inner] ** 2).mean(axis=0))
    assert (err < 0.01 * amp_a + 5e-3).all(), err  # ~1 % of the acceleration amplitude


@pytest.mark.parametrize("rate", [250.0, 1000.0])
def test_causal_has_no_lag_on_cubic_motion(rate):
    t = np.arange(0, 3, 1 / rate)
    p = np.column_stack([0.1 * t ** 3, -0.2 * t ** 2 + t, 0 * t])
    q = np.column_stack([np.ones_like(t), 0 * t, 0 * t, 0 * t])
    v, a = causal_batch(t, p, q)
    n = int(0.16 * rate) + 1
    np.testing.assert_allclose(v[n:, 0], 0.3 * t[n:] ** 2, atol=1e-9)
    np.testing.assert_allclose(a[n:, 1], -0.4, atol=1e-7)
    est = CausalEstimator(1 / rate)
    for k in range(len(t)):
        vs, as_, _ = est.update(p[k], q[k])
        if k < n - 2:
            assert not vs.any()  # warming up: zero motion, never garbage
    np.testing.assert_allclose(vs, v[-1], atol=1e-12)
    np.testing.assert_allclose(as_, a[-1], atol=1e-9)


@pytest.mark.parametrize("rate", [250.0, 1000.0])
def test_causal_under_noise_on_smooth_motion(rate):
    t = np.arange(0, 20, 1 / rate)
    p, q, v, a = _motion(t)
    rng = np.random.default_rng(1)
    qn = q + rng.normal(size=q.shape) * 0.5e-5
    ve, ae = causal_batch(t, p + rng.normal(size=p.shape) * 2e-6, qn / np.linalg.norm(qn, axis=1)[:, None])
    inner = slice(int(rate), None)
    amp_a = np.abs(a).max(axis=0)
    err = np.sqrt(((ae - a)[inner] ** 2).mean(axis=0))
    assert (err < 0.06 * amp_a + 0.02).all(), err


def test_quaternion_sign_flips_are_harmless():
    t = np.arange(0, 5, 0.004)
    p, q, v, a = _motion(t)
    q[::7] *= -1  # the same rotations
    ve, _ = offline(t, p, q)
    inner = slice(250, -250)
    assert np.abs(ve - v)[inner].max() < 1e-6


def test_commanded_motion_feed_forward():
    R = pin.rpy.rpyToMatrix(0.3, -0.2, 0.5)
    v, a = commanded_body_motion(R, [0.1, 0.2, 0, 0, 0, 0.5], [0, 0, 0.3, 0.1, 0, 0])
    np.testing.assert_allclose(v[:3], R.T @ [0.1, 0.2, 0])
    np.testing.assert_allclose(a[:3], R.T @ [0, 0, 0.3] - np.cross(R.T @ [0, 0, 0.5], v[:3]))
