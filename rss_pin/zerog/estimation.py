r"""Velocity and acceleration of the platform from logged poses: offline and causal.

Both fit low-degree polynomials by least squares over a window (Savitzky-Golay), to the position
and to the unit-quaternion components, and read the derivatives off the fit. With ``q`` the
orientation of {P} (body to {0}) and ``p`` its position:

.. math:: \omega = 2\,\mathrm{vec}(q^* \otimes \dot q), \quad
          \dot\omega = 2\,\mathrm{vec}(q^* \otimes \ddot q), \quad
          v = R^\top \dot p, \quad a = R^\top \ddot p - \omega \times v ,

i.e. the body twist ``[v; w]`` of {P} and its time derivative, the inputs of
:mod:`rss_pin.zerog.payload`. (``2 vec(q* x q'')`` is exact for a unit quaternion: the real part of
``q'* x q'`` drops out.)

* :func:`offline` -- a centred window: zero lag, for identification. Default 0.3 s, degree 5 (a
  lower degree or a longer window biases the accelerations of a 0.4 Hz motion enough to show in
  the identified biases).
* :class:`CausalEstimator` -- past samples only, for the control loop: the polynomial fitted to
  the last ``window`` seconds is evaluated at the newest sample. Its lag: none on any motion that is
  a polynomial of degree <= ``degree`` over the window (the defaults: 0.16 s, degree 3); on other
  smooth motion the error grows as (window x frequency)^(degree + 1), while encoder noise is averaged
  over the window. On the dynamic identification program (0.035-0.3 Hz, up to 30 deg and 0.9 rad/s^2)
  the compensated external wrench is then within about 1 N and 0.6 N m rms of the truth, at 250 Hz
  and at 1 kHz, sensor noise included; a degree-2 fit over 0.12 s leaves several times that. The
  tests hold both properties.
* :func:`commanded_body_motion` -- the commanded motion as feed-forward when the controller
  knows it.

Encoder noise of micrometres and ~1e-5 rad is what the windows are sized for: differentiating it
twice with an interpolating spline or a raw difference turns it into accelerations of m/s^2.
"""

from __future__ import annotations

import numpy as np

from .. import _native
from ..errors import OutOfRangeError
from ..spatial import as_finite, in_range


def _continuous(q: np.ndarray) -> np.ndarray:
    """Flip quaternion signs so consecutive samples agree (q and -q are the same rotation)."""
    q = q.copy()
    flips = np.cumsum(np.r_[False, (q[1:] * q[:-1]).sum(axis=1) < 0]) % 2 == 1
    q[flips] *= -1
    return q


def _body(p_d1, p_d2, q, q_d1, q_d2):
    """Body twist and acceleration from derivatives of p (world) and q = [w, x, y, z]."""
    w, x = q[:, :1], q[:, 1:]
    n2 = (q * q).sum(axis=1, keepdims=True)

    def vec(d):
        return 2.0 * (w * d[:, 1:] - d[:, :1] * x - np.cross(x, d[:, 1:])) / n2

    omega = vec(q_d1)
    alpha = vec(q_d2)
    R = quat_to_matrix_batch(q / np.sqrt(n2))
    v = np.einsum("nji,nj->ni", R, p_d1)
    a = np.einsum("nji,nj->ni", R, p_d2) - np.cross(omega, v)
    return np.hstack([v, omega]), np.hstack([a, alpha])


def quat_to_matrix_batch(q: np.ndarray) -> np.ndarray:
    """Unit quaternions to rotation matrices, vectorised.

    Args:
        q: ``(N, 4)`` unit quaternions ``[w, x, y, z]``.

    Returns:
        ``(N, 3, 3)`` rotations.
    """
    w, x, y, z = q.T
    R = np.empty((len(q), 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - z * w)
    R[:, 0, 2] = 2 * (x * z + y * w)
    R[:, 1, 0] = 2 * (x * y + z * w)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - x * w)
    R[:, 2, 0] = 2 * (x * z - y * w)
    R[:, 2, 1] = 2 * (y * z + x * w)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def offline(t, p, q, window: float = 0.3, degree: int = 5):
    """The zero-lag motion estimate of a whole log (Savitzky-Golay), in the body frame of {P}.

    Args:
        t: ``(N,)`` sample times, increasing and near uniform [s].
        p: ``(N, 3)`` positions [m].
        q: ``(N, 4)`` quaternions ``[w, x, y, z]``.
        window: The smoothing window [s].
        degree: The smoothing polynomial's degree.

    Returns:
        ``(v, a)``: body twists and accelerations, each ``(N, 6)``.

    Raises:
        OutOfRangeError: Too few samples for the window, or times that do not increase (the sample
            named).
        NonFiniteInputError: An input is not finite.
    """
    t = as_finite(t, "t", (-1,))
    p = as_finite(p, "p", (len(t), 3))
    q = _continuous(as_finite(q, "q", (len(t), 4)))
    shortest = (degree + 2) | 1  # the smallest odd window that fits a polynomial of this degree
    if len(t) < shortest:
        raise OutOfRangeError(f"samples in the log (a degree-{degree} smoothing window needs {shortest})",
                              len(t), shortest)
    steps = np.diff(t)
    if not (steps > 0).all():
        k = int(np.flatnonzero(~(steps > 0))[0])
        raise OutOfRangeError(f"t[{k + 1}] - t[{k}] (time must increase)", float(steps[k]), 0.0, open_lower=True)
    dt = float(np.median(steps))
    n = max(degree + 2, int(round(window / dt)) | 1)
    n = min(n, len(t) - (1 - len(t) % 2))
    from scipy.signal import savgol_filter  # (scipy.signal is slow to import, and a run rarely fits)

    kw = dict(window_length=n, polyorder=degree, delta=dt, axis=0, mode="interp")
    pd1, pd2 = savgol_filter(p, deriv=1, **kw), savgol_filter(p, deriv=2, **kw)
    qs = savgol_filter(q, deriv=0, **kw)
    qd1, qd2 = savgol_filter(q, deriv=1, **kw), savgol_filter(q, deriv=2, **kw)
    return _body(pd1, pd2, qs, qd1, qd2)


def causal_weights(dt: float, window: float, degree: int) -> np.ndarray:
    """The FIR weights of a causal least-squares polynomial fit.

    Args:
        dt: The sample period [s].
        window: The window's length [s].
        degree: The polynomial's degree.

    Returns:
        ``(3, N)`` weights giving the value, first and second derivative at the newest of ``N``
        samples (oldest sample first).
    """
    n = max(degree + 2, int(round(window / dt)))
    tau = (np.arange(n) - (n - 1)) * dt
    V = np.vander(tau, degree + 1, increasing=True)
    P = np.linalg.pinv(V)
    W = np.zeros((3, n))
    W[0] = P[0]
    W[1] = P[1]
    if degree >= 2:
        W[2] = 2.0 * P[2]
    return W


#: Shift the newest sample into the window, fit, and give the body motion of {S} (through the
#: motion transform ``X``) and the orientation of {S} as Pinocchio's ``[x, y, z, w]``: the compiled
#: core's ``stream_step`` (``rss_pin/_core/zerog.cpp``); until the window has filled, zero motion.
_stream_step = _native.stream_step


class CausalEstimator:
    """Streaming estimate from past samples only (see the module docstring for its lag).

    ``update(p, q)`` with the newest position and quaternion ``[w, x, y, z]`` returns the body
    twist ``v``, its derivative ``a`` (both ``(6,)``) and the rotation ``R`` of {P}. Until the
    window has filled, it returns zero motion.
    """

    def __init__(self, dt: float, window: float = 0.16, degree: int = 3):
        dt = in_range(dt, "dt", 0.0, None, open_lower=True)
        window = in_range(window, "window", 0.0, None, open_lower=True)
        if isinstance(degree, bool) or not isinstance(degree, int | np.integer) or not 2 <= degree <= 8:
            raise OutOfRangeError("degree", degree, 2, 8)
        if window / dt > 1e5:
            raise OutOfRangeError("window / dt (samples in the window)", window / dt, None, 1e5)
        self.W = causal_weights(dt, window, degree)
        self.buf = np.zeros((self.W.shape[1], 7))
        self.count = 0
        self.lag_free_degree = degree

    def update(self, p, q):
        """Add the newest pose and estimate the motion at it from the past alone.

        Args:
            p: The position (3,) [m].
            q: The quaternion ``[w, x, y, z]`` (4,).

        Returns:
            ``(v, a, R)``: the body twist and acceleration of {P}, and its rotation.
        """
        q = np.asarray(q, float)
        v, a, _ = _stream_step(self.buf, self.W, self.count, np.asarray(p, float), q, _Q_IDENTITY, _X_IDENTITY)
        self.count += 1
        return v, a, quat_to_matrix_batch(q[None] / np.linalg.norm(q))[0]


_Q_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
_X_IDENTITY = np.eye(6)


def causal_batch(t, p, q, window: float = 0.16, degree: int = 3):
    """:class:`CausalEstimator` over a whole log at once, each row seeing only its past.

    Args:
        t: ``(N,)`` sample times [s].
        p: ``(N, 3)`` positions [m].
        q: ``(N, 4)`` quaternions ``[w, x, y, z]``.
        window: The window's length [s].
        degree: The polynomial's degree.

    Returns:
        ``(v, a)``, each ``(N, 6)``; zero before the window fills.

    Raises:
        NonFiniteInputError: An input is not finite.
    """
    t = as_finite(t, "t", (-1,))
    p = as_finite(p, "p", (len(t), 3))
    q = _continuous(as_finite(q, "q", (len(t), 4)))
    dt = float(np.median(np.diff(t)))
    W = causal_weights(dt, window, degree)
    n = W.shape[1]
    X = np.hstack([p, q])
    if len(t) < n:
        return np.zeros((len(t), 6)), np.zeros((len(t), 6))
    win = np.lib.stride_tricks.sliding_window_view(X, n, axis=0)  # (N - n + 1, 7, n)
    d = np.einsum("kn,mjn->mkj", W, win)
    v, a = _body(d[:, 1, :3], d[:, 2, :3], d[:, 0, 3:], d[:, 1, 3:], d[:, 2, 3:])
    pad = np.zeros((n - 1, 6))
    return np.vstack([pad, v]), np.vstack([pad, a])


def commanded_body_motion(R_0P, twist_world, accel_world):
    """The feed-forward body motion of {P} from a commanded twist and its derivative in {0}.

    Args:
        R_0P: The orientation of {P} in {0} (3, 3).
        twist_world: ``[v; w]`` in {0}, ``v`` of the origin of {P} (6,).
        accel_world: Its time derivative (6,).

    Returns:
        ``(v_b, a_b)``: the body twist and acceleration of {P}.

    Raises:
        NonFiniteInputError: The twist or its derivative is not finite.
    """
    R = np.asarray(R_0P, float)
    t = as_finite(twist_world, "twist", (6,))
    dt_ = as_finite(accel_world, "acceleration", (6,))
    w_b = R.T @ t[3:]
    v_b = R.T @ t[:3]
    a_b = R.T @ dt_[:3] - np.cross(w_b, v_b)
    return np.concatenate([v_b, w_b]), np.concatenate([a_b, R.T @ dt_[3:]])
