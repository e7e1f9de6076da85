"""The compiled kernels' own arithmetic against Pinocchio and LAPACK (the modules built on them have
their own tests): SE(3) logarithms at every angle, the 6x6 solve."""

import numpy as np
import pinocchio as pin
import pytest

from rss_pin import _kernels as _k


def _rotations(rng):
    for th in (0.0, 1e-12, 1e-8, 1e-5, 1e-3, 0.3, 2.0, np.pi - 1e-2, np.pi - 1e-4, np.pi - 1e-7, np.pi):
        for _ in range(20):
            axis = rng.normal(size=3)
            yield th, pin.exp3(th * axis / np.linalg.norm(axis))


def test_log3_and_log6_equal_pinocchio_at_every_angle():
    rng = np.random.default_rng(0)
    for th, R in _rotations(rng):
        w = _k.log3(R)
        if th < np.pi - 1e-6:  # (at pi, w and -w are the same rotation)
            # (both lose digits towards pi as eps / (pi - th))
            np.testing.assert_allclose(w, pin.log3(R), rtol=0, atol=1e-13 * (1 + 1 / (np.pi - th)))
        np.testing.assert_allclose(pin.exp3(w), R, rtol=0, atol=1e-12)
        p = rng.normal(size=3)
        xi = _k.log6(R, p)
        if th < np.pi - 1e-6:
            np.testing.assert_allclose(xi, pin.log6(pin.SE3(R, p)).vector, rtol=0, atol=1e-10 * (1 + 1 / (np.pi - th)))
        T = pin.exp6(pin.Motion(xi))
        np.testing.assert_allclose(T.rotation, R, atol=1e-12)
        np.testing.assert_allclose(T.translation, p, atol=1e-9)


def test_body_twist_carries_one_pose_to_the_other():
    rng = np.random.default_rng(1)
    for _ in range(50):
        T0 = pin.SE3.Random()
        xi = rng.normal(size=6) * 0.3
        h = 0.004
        T1 = T0 * pin.exp6(pin.Motion(xi * h))
        np.testing.assert_allclose(_k.body_twist(T0.rotation, T0.translation, T1.rotation, T1.translation, h), xi,
                                   atol=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_solve6_equals_lapack(seed):
    rng = np.random.default_rng(seed)
    J, r = rng.normal(size=(6, 6)), rng.normal(size=6)
    x, det = _k.solve6(J, r)
    np.testing.assert_allclose(x, np.linalg.solve(J, r), atol=1e-12 * np.linalg.cond(J))
    assert det == pytest.approx(np.linalg.det(J), rel=1e-12)
    J[3] = 2.0 * J[1]  # singular
    assert abs(_k.solve6(J, r)[1]) < 1e-12


def test_plate_twist_carries_the_plate_to_the_spacecraft():
    """The twist the loop commands: constant over dt, it carries the plate from its pose to T_0L T_LB T_BP."""
    rng = np.random.default_rng(2)
    for _ in range(20):
        T_0L, T_BP, T_LB, T_0P = (pin.SE3.Random() for _ in range(4))
        T_LB.rotation = pin.exp3(pin.log3((T_0L.inverse() * T_0P * T_BP.inverse()).rotation) + rng.normal(size=3)
                                 * 0.01)
        dt = 0.004
        tw = _k.plate_twist(T_LB.rotation, T_LB.translation, T_0L.rotation, T_0L.translation, T_BP.rotation,
                            T_BP.translation, T_0P.translation, T_0P.rotation, dt)
        T_des = T_0L * T_LB * T_BP
        np.testing.assert_allclose(T_0P.translation + tw[:3] * dt, T_des.translation, atol=1e-12)
        np.testing.assert_allclose(pin.exp3(tw[3:] * dt) @ T_0P.rotation, T_des.rotation, atol=1e-12)


def test_body_energy():
    rng = np.random.default_rng(3)
    inertia = np.diag(rng.uniform(1, 5, 3))
    R, v, w = pin.exp3(rng.normal(size=3)), rng.normal(size=3), rng.normal(size=3)
    L = R @ inertia @ R.T @ w
    assert _k.body_energy(7.0, v, R, np.linalg.inv(inertia), L) == pytest.approx(
        3.5 * v @ v + 0.5 * w @ R @ inertia @ R.T @ w, rel=1e-14)


def test_sym_lstsq_equals_numpys_lstsq_at_every_rank():
    """The contact estimator's solve, on its own accumulated systems: one and two samples (rank 1
    and 2: the minimum-norm solution) and many."""
    rng = np.random.default_rng(4)
    for samples in (1, 2, 3, 50):
        for _ in range(10):
            A, y = np.zeros((3, 3)), np.zeros(3)
            for _ in range(samples):
                _k.ls_accumulate(A, y, rng.normal() * 1e-3, rng.normal() * 1e-2, rng.normal() * 100)
            assert np.linalg.matrix_rank(A) == min(samples, 3)
            ref = np.linalg.lstsq(A, y, rcond=1e-12)[0]
            np.testing.assert_allclose(_k.sym_lstsq(A, y, 1e-12), ref, rtol=1e-7, atol=1e-9 * np.abs(ref).max())


def test_the_lab_runtimes_gate_and_watchdog_kernels_equal_their_formulas():
    """motion_ok, following_error and first_at_range against the NumPy they replace, on random
    commands near the limits, with NaN among them."""
    rng = np.random.default_rng(5)
    dt, vlim, alim = 0.004, np.full(7, 0.3), np.full(7, 2.0)
    lo, hi = np.full(7, -1.0), np.full(7, 1.0)
    for _ in range(2000):
        q_prev, v_prev = rng.uniform(-0.99, 0.99, 7), rng.uniform(-0.3, 0.3, 7)
        q = q_prev + (v_prev + rng.normal(size=7) * alim * dt * 0.6) * dt
        if rng.uniform() < 0.05:
            q[rng.integers(7)] = np.nan
        v = (q - q_prev) / dt
        a = (v - v_prev) / dt
        expected = bool((np.abs(v) <= vlim).all() and (np.abs(a) <= alim).all() and (q >= lo).all() and (q <= hi).all())
        assert _k.motion_ok(q, q_prev, v_prev, dt, vlim, alim, lo, hi) == expected
        want, limit = q_prev, np.full(7, 0.0012)
        err = np.abs(q - want)
        if np.isfinite(q).all():
            worst, k = _k.following_error(q, want, limit)
            over = np.flatnonzero(err > limit)
            assert worst == err.max() and k == (over[0] if over.size else -1)
        w, tol = rng.normal(size=6) * 100, np.full(6, 150.0)
        at = np.flatnonzero(~(np.abs(w) < tol))
        assert _k.first_at_range(w, tol) == (at[0] if at.size else -1)
    assert _k.first_at_range(np.array([0.0, np.nan, 0, 0, 0, 0]), np.ones(6)) == 1


def test_the_commanded_streams_kernels_equal_the_numpy_and_the_list_they_replace():
    """stream_accept and stream_at against the NumPy stream and the list of (due, joints) they
    replace, bit for bit: 150 commands (the ring of 64 wraps twice), the stream read before its
    oldest kept command, at each command's due time, between them and after the newest; the
    following error of stream_error beside following_error."""
    rng = np.random.default_rng(11)
    N, dt = 64, 0.001
    zero, per_unit = rng.uniform(-1e8, 1e8, 7), rng.uniform(1e6, 1e8, 7)
    sq, sv, sa = rng.normal(size=7), np.zeros(7), np.zeros(7)
    q_ref, v_ref = sq.copy(), sv.copy()
    ht, hq, ring, counts, want = np.zeros(N), np.zeros((N, 7)), np.zeros(2, np.int64), np.zeros(7, np.int64), \
        np.zeros(7)
    history = []

    def at(t):  # the list's reading: linear between commands, the newest after it, None before
        if not history or t < history[0][0]:
            return None
        for j in range(len(history) - 1, -1, -1):
            if history[j][0] <= t:
                if j == len(history) - 1:
                    return history[j][1]
                (t0, q0), (t1, q1) = history[j], history[j + 1]
                return q0 + (q1 - q0) * (t - t0) / (t1 - t0)

    due = 0.3
    for k in range(150):
        q = q_ref + rng.normal(size=7) * 1e-3
        due += dt * (1 + 3 * (k % 17 == 0))  # (a late tick's gap now and then)
        _k.stream_accept(q, due, dt, sq, sv, sa, zero, per_unit, counts, ht, hq, ring)
        v = (q - q_ref) / dt
        a = (v - v_ref) / dt
        q_ref, v_ref = q.copy(), v
        np.testing.assert_array_equal(sq, q)
        np.testing.assert_array_equal(sv, v)
        np.testing.assert_array_equal(sa, a)
        np.testing.assert_array_equal(counts, _k.to_counts(q, zero, per_unit))
        history = (history + [(due, q.copy())])[-N:]
        assert ring[0] == len(history)
        for t in (history[0][0] - 1e-4, history[0][0], due, due + 1e-3, *rng.uniform(history[0][0], due, 5),
                  history[len(history) // 2][0]):
            ref = at(t)
            out = np.full(7, 7.0)
            assert _k.stream_at(t, ht, hq, ring, out) == (ref is not None), (k, t)
            if ref is None:
                assert (out == 7.0).all()  # untouched
                continue
            np.testing.assert_array_equal(out, ref)
            fb = ref + rng.normal(size=7) * 1e-3
            limit = np.full(7, 1.5e-3)
            found, worst, j = _k.stream_error(t, ht, hq, ring, fb, limit, want)
            assert found and (worst, j) == _k.following_error(fb, ref, limit)
    empty = np.zeros(2, np.int64)
    assert not _k.stream_at(1.0, ht, hq, empty, want)
    assert _k.stream_error(1.0, ht, hq, empty, sq, np.ones(7), want) == (False, 0.0, -1)


def test_an_array_a_kernel_writes_must_be_one_it_can_write_in_place():
    """A kernel writes its outputs in place: an output of another dtype or layout is refused (a
    converted copy would take the writes and drop them), an input is converted, and an array too
    short for what the kernel reads or writes is refused with its name and sizes."""
    R = np.eye(3)
    out = np.zeros(4)
    _k.quaternion_wxyz(R.T, out)  # (an input of another layout is converted)
    np.testing.assert_array_equal(out, [1.0, 0.0, 0.0, 0.0])
    for bad in (np.zeros(4, np.float32), np.zeros(8)[::2], [0.0] * 4):
        with pytest.raises(TypeError):
            _k.quaternion_wxyz(R, bad)
    with pytest.raises(ValueError, match="out: 3 values, needs 4"):
        _k.quaternion_wxyz(R, np.zeros(3))
    with pytest.raises(ValueError, match="R: 6 values, needs 9"):
        _k.log3(np.zeros(6))


def test_the_commanded_motion_of_a_short_history_is_the_motion_from_rest():
    """``cmd_motion`` of a history of no pose or one is at rest; of two, the twist between them
    and its change from rest (the row before the first is a zero twist, not another row's data);
    with no servo, no joint deviates from its command."""
    cap = 16
    B = np.zeros(_k.M_T + cap * (1 + _k.M_W))
    out = np.full(_k.MOTION_SIZE, np.nan)
    _k.cmd_motion(B, 0.0, 0.004, out)
    np.testing.assert_array_equal(out, np.zeros(_k.MOTION_SIZE))
    R, p, q = np.eye(3), np.zeros(3), np.zeros(7)
    _k.cmd_push(B, 0.0, R, p, q)
    _k.cmd_motion(B, 0.0, 0.004, out)
    np.testing.assert_array_equal(out, np.zeros(_k.MOTION_SIZE))
    _k.cmd_push(B, 0.004, R, p + [0.004 * 0.05, 0.0, 0.0], q + 1e-4)
    _k.cmd_motion(B, 0.004, 0.004, out)
    np.testing.assert_allclose(out[:6], [0.05, 0, 0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(out[6:12], [0.05 / 0.004, 0, 0, 0, 0, 0], atol=1e-9)
    np.testing.assert_array_equal(out[12:], np.zeros(_k.MOTION_SIZE - 12))


def test_a_full_history_is_refused_not_written_past():
    """A history the caller forgot to grow (:func:`rss_pin._kernels.grown`) is refused: the push
    would write past the array's end."""
    cap = 2
    B = np.zeros(_k.M_T + cap * (1 + _k.M_W))
    R, p, q = np.eye(3), np.zeros(3), np.zeros(7)
    assert not _k.cmd_push(B, 0.0, R, p, q)
    assert _k.cmd_push(B, 0.004, R, p, q)  # now full
    with pytest.raises(ValueError, match="history is full"):
        _k.cmd_push(B, 0.008, R, p, q)
    grown = _k.grown(B, _k.M_T, _k.M_W)
    assert not _k.cmd_push(grown, 0.008, R, p, q)
    A = np.zeros(_k.A_T + 8 * cap)
    _k.axes_push(A, 0.0, np.zeros(7))
    _k.axes_push(A, 0.004, np.zeros(7))
    with pytest.raises(ValueError, match="stream is full"):
        _k.axes_push(A, 0.008, np.zeros(7))
