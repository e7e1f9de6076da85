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


def test_the_gate_names_the_first_limit_a_target_passes():
    """Position, velocity and acceleration against their limits, the axis and value named; NaN never
    passes; a target within every limit is accepted."""
    dt = 0.004
    ax = _axis([0.0] * 7)
    assert ax.check(np.full(7, 0.001 * dt), dt) is None  # (0.25 m/s^2 < 2 m/s^2 from rest)
    q = np.zeros(7)
    q[2] = 1.1 * dt  # 1.1 m/s on l2: past its 1 m/s
    assert ax.check(q, dt) == f"x l2 velocity {1.1:.4g} beyond its limit 1"
    q = np.zeros(7)
    q[0] = 0.5 * dt  # 0.5 m/s from rest in one tick: 125 m/s^2
    assert ax.check(q, dt) == "x aux acceleration 125 beyond its limit 2"
    ax.q = np.full(7, 10.0)  # (at the limit, at rest: a step of 2e-9 m is slow, but past it)
    q = np.full(7, 10.0)
    q[6] = 10.0 + 2e-9
    assert ax.check(q, dt) == "x l6 position 10 outside [-10, 10]"
    q = np.zeros(7)
    q[4] = np.nan
    ax.q = np.zeros(7)
    assert "l4 velocity nan" in ax.check(q, dt)


def test_the_following_error_is_against_the_stream_between_commands():
    """Commands of a straight line, accepted tick by tick: a feedback on the line, at a time between
    two commands, has no error; 3 mm off on l1 is 3 mm, within the 5 mm limit; 6 mm is beyond it,
    the axis named."""
    dt = 0.004
    ax = _axis([0.0] * 7)
    assert ax.following(np.zeros(7), 0.0) is None  # (before the stream begins)
    for k in range(1, 20):
        ax.accept(np.full(7, 0.01 * k * dt), k * dt, dt)
    t = 10.5 * dt  # (halfway between two commands)
    line = np.full(7, 0.01 * t)
    worst, k, want = ax.following(line, t)
    assert worst == pytest.approx(0.0, abs=1e-12) and k == -1
    np.testing.assert_allclose(want, line, atol=1e-12)
    off = line.copy()
    off[1] += 0.003
    worst, k, _ = ax.following(off, t)
    assert worst == pytest.approx(0.003, abs=1e-12) and k == -1
    off[1] += 0.003
    worst, k, _ = ax.following(off, t)
    assert worst == pytest.approx(0.006, abs=1e-12) and k == 1
