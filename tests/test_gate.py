"""The command gate and the stop ramp of the lab runtime: every step within the limits."""

import numpy as np
import pytest


def _axis(v0):
    from rss_pin.hardware.gate import Axes

    ax = Axes("x", None, np.full(7, -10.0), np.full(7, 10.0), np.full(7, 1.0), np.full(7, 2.0),
                np.full(7, 20.0), np.full(7, 0.005))
    ax.q, ax.v, ax.a = np.zeros(7), np.asarray(v0, float), np.zeros(7)
    return ax


@pytest.mark.parametrize("v0", [[0.5] * 7, [0.9, -0.3, 0.0, 0.01, -0.99, 0.2, 0.7]])
def test_the_stop_ramp_and_its_fallback_keep_every_limit(v0):
    """From a moving stream: ruckig's ramp (and the braking it falls back on) bring every axis to
    rest within its speed, acceleration and jerk limits, every step passing the command gate."""
    from rss_pin.hardware.gate import StopRamp

    dt = 0.004
    for kind in ("ramp", "brake"):
        ax = _axis(v0)
        ramp = StopRamp(ax, dt)
        a_prev = np.zeros(7)
        for k in range(2000):
            q = ramp.step(ax) if kind == "ramp" else ax.brake(dt)
            assert ax.check(q, dt) is None, (kind, k)
            ax.accept(q, k * dt, dt)
            if kind == "ramp":  # the jerk of the ramp's own profile (the brake does not limit it)
                assert (np.abs(ax.a - a_prev) <= ax.jmax * dt * 1.01 + 1e-9).all() or k == 0
            a_prev = ax.a.copy()
            if not np.abs(ax.v).max():
                break
        assert np.abs(ax.v).max() < 1e-9, kind
