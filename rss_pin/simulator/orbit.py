r"""Translational dynamics of the simulated spacecraft in {L}: free (zero-g) or Clohessy-Wiltshire.

Both are linear, so a held acceleration ``u`` over a step ``h`` is integrated exactly (zero-order
hold) by the transition ``Phi(h) = exp(A h)`` and the input matrix ``Gamma(h) = int_0^h Phi(t) B dt``
of

.. math:: \dot s = A s + B u, \quad B = \begin{bmatrix} 0 \\ I \end{bmatrix}, \qquad
          s = \begin{bmatrix} r \\ v \end{bmatrix} ,

both in closed form (:func:`transition`): a step length first met mid-contact -- the contact
model's sub-steps change with its stiffness estimate -- costs microseconds, not a matrix
exponential's milliseconds.

Clohessy-Wiltshire about a circular reference orbit of mean motion ``n`` [rad/s], in the Hill
frame (radial ``X`` outward, along-track ``Y``, cross-track ``Z`` along the orbit normal) with ``r``
relative to the reference (the target's initial position):

.. math:: \ddot X = 3 n^2 X + 2 n \dot Y, \quad \ddot Y = -2 n \dot X, \quad \ddot Z = -n^2 Z .

The ``approach`` says how the lab's axes lie in that frame (:data:`APPROACHES`), so that the
docking axis, lab x, points along the approach flown:

* ``vbar`` (the V-bar approach along the velocity vector): lab x = ``Y``, lab y = ``Z``, lab z =
  ``X``;
* ``rbar`` (the R-bar approach along the radial): lab x = ``X``, lab y = ``-Z``, lab z = ``Y``.

Both are rotations (determinant +1), so {L} stays right-handed.

Time-scaled orbits (``n`` far above a real 1.1e-3 rad/s) are a normal ground-test choice: any
``n > 0`` is accepted. :func:`cw_closed_form` is the textbook solution (e.g. Curtis, *Orbital
Mechanics for Engineering Students*, Sec. 7.4), which the tests hold the propagator to.
"""

from __future__ import annotations

import math

import numpy as np

# the Hill frame's radial (X), along-track (Y) and cross-track (Z) indices
RADIAL, ALONG, CROSS = 0, 1, 2

# each approach's rotation from Hill axes to lab axes: lab = P @ hill
APPROACHES = {
    "vbar": np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]),
    "rbar": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
}


def lab_from_hill(approach: str = "vbar") -> np.ndarray:
    """The rotation that takes Hill-frame axes to lab axes for an approach.

    Args:
        approach: ``vbar`` or ``rbar``.

    Returns:
        The 3x3 rotation ``P`` with ``lab = P @ hill``.

    Raises:
        ValueError: ``approach`` is neither.
    """
    try:
        return APPROACHES[approach]
    except KeyError:
        raise ValueError(f"orbit approach {approach!r} is not one of {sorted(APPROACHES)}") from None


def _to_lab(M: np.ndarray, P: np.ndarray) -> np.ndarray:
    """A matrix between ``[r; v]`` (or accelerations) in Hill axes, taken to lab axes."""
    rows = np.kron(np.eye(M.shape[0] // 3), P)
    cols = np.kron(np.eye(M.shape[1] // 3), P)
    # P is a signed permutation: its products are exact, so vbar keeps its earlier bits
    return rows @ M @ cols.T


def system_matrix(mean_motion: float | None, approach: str = "vbar") -> np.ndarray:
    """The 6x6 ``A`` of ``[r; v]`` in lab axes (``None`` or 0: free motion).

    Args:
        mean_motion: The reference orbit's mean motion [rad/s], or ``None`` for free motion.
        approach: How the lab lies in the Hill frame: ``vbar`` or ``rbar``.

    Returns:
        ``A`` with ``d[r; v]/dt = A [r; v] + [0; u]``.
    """
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    if mean_motion:
        n = float(mean_motion)
        A[3 + RADIAL, RADIAL] = 3.0 * n * n
        A[3 + RADIAL, 3 + ALONG] = 2.0 * n
        A[3 + ALONG, 3 + RADIAL] = -2.0 * n
        A[3 + CROSS, CROSS] = -n * n
    return _to_lab(A, lab_from_hill(approach))


class Propagator:
    """Exact held-acceleration steps of ``[r; v]``, with ``(Phi, Gamma)`` cached per step length."""

    def __init__(self, mean_motion: float | None = None, origin=(0.0, 0.0, 0.0), approach: str = "vbar"):
        self.mean_motion = mean_motion
        self.approach = approach
        self._P = lab_from_hill(approach)
        self.origin = np.asarray(origin, float).copy()
        self._cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    @classmethod
    def of(cls, orbit: dict | None, origin) -> Propagator:
        """The propagator of a docking configuration's ``orbit`` block.

        Args:
            orbit: ``{mean_motion, approach}``, or ``None`` (free motion).
            origin: The reference point in {L}, which the target's centre of mass starts at [m].

        Returns:
            The propagator.
        """
        if not orbit:
            return cls(None, origin)
        return cls(orbit["mean_motion"], origin, orbit.get("approach", "vbar"))

    def matrices(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """The exact held-acceleration step's matrices in lab axes, cached per step length.

        Args:
            h: The step [s].

        Returns:
            ``(Phi, Gamma)``, with ``Phi [r; v] + Gamma a`` the ``[r; v]`` after the step.
        """
        m = self._cache.get(h)
        if m is None:
            Phi, Gam = transition(self.mean_motion, h)
            m = self._cache[h] = (_to_lab(Phi, self._P), _to_lab(Gam, self._P))
        return m

    def step(self, c, v, accel, h: float) -> tuple[np.ndarray, np.ndarray]:
        """The position and velocity after a step under a held acceleration.

        Args:
            c: The position in {L} (3,) [m].
            v: The velocity (3,) [m/s].
            accel: The held acceleration (3,) [m/s^2].
            h: The step [s].

        Returns:
            ``(c, v)`` after the step.
        """
        Phi, Gam = self.matrices(h)
        s = np.concatenate([c - self.origin, v])
        s = Phi @ s + Gam @ accel
        return s[:3] + self.origin, s[3:]


def _x_minus_sin(x: float) -> float:
    """``x - sin(x)`` without its cancellation for small ``x`` (the series to x^11, relative error
    below 1e-16 for ``|x| < 0.1``)."""
    if abs(x) >= 0.1:
        return x - math.sin(x)
    x2 = x * x
    return x * x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0 * (1.0 - x2 / 110.0))))


def transition(mean_motion: float | None, h: float) -> tuple[np.ndarray, np.ndarray]:
    """The matrices of a held-acceleration step in Hill axes (see the module docstring).

    ``Phi`` is the Clohessy-Wiltshire state transition (the closed form of :func:`cw_closed_form`)
    and ``Gamma`` its integral over the step.

    Args:
        mean_motion: The orbit's mean motion [rad/s]; ``None`` or 0: free motion.
        h: The step [s].

    Returns:
        ``(Phi, Gamma)``, (6, 6) and (6, 3).
    """
    Phi, Gam = np.eye(6), np.zeros((6, 3))
    Phi[:3, 3:] = h * np.eye(3)
    Gam[:3] = 0.5 * h * h * np.eye(3)
    Gam[3:] = h * np.eye(3)
    if not mean_motion:
        return Phi, Gam
    n = float(mean_motion)
    x = n * h
    S, C = math.sin(x), math.cos(x)
    one_c = 2.0 * math.sin(0.5 * x) ** 2  # 1 - cos(x), without its cancellation
    x_s = _x_minus_sin(x)
    X, Y, Z, U, V, W = RADIAL, ALONG, CROSS, 3 + RADIAL, 3 + ALONG, 3 + CROSS
    for i, j, value in (
            # the transition: row (X, Y, Z, U, V, W) from column (X0, Y0, Z0, U0, V0, W0)
            (X, X, 1.0 + 3.0 * one_c), (X, U, S / n), (X, V, 2.0 * one_c / n),
            (Y, X, -6.0 * x_s), (Y, U, -2.0 * one_c / n), (Y, V, (4.0 * S - 3.0 * x) / n),
            (Z, Z, C), (Z, W, S / n),
            (U, X, 3.0 * n * S), (U, U, C), (U, V, 2.0 * S),
            (V, X, -6.0 * n * one_c), (V, U, -2.0 * S), (V, V, 4.0 * C - 3.0),
            (W, Z, -n * S), (W, W, C)):
        Phi[i, j] = value
    R, A, K = RADIAL, ALONG, CROSS  # Gamma's columns: the acceleration's lab axes
    for i, j, value in (
            # the integral of the transition's velocity columns over the step
            (X, R, one_c / (n * n)), (X, A, 2.0 * x_s / (n * n)),
            (Y, R, -2.0 * x_s / (n * n)), (Y, A, 4.0 * one_c / (n * n) - 1.5 * h * h),
            (Z, K, one_c / (n * n)),
            (U, R, S / n), (U, A, 2.0 * one_c / n),
            (V, R, -2.0 * one_c / n), (V, A, 4.0 * S / n - 3.0 * h),
            (W, K, S / n)):
        Gam[i, j] = value
    return Phi, Gam


def cw_closed_form(r0, v0, n: float, t: float, approach: str = "vbar") -> tuple[np.ndarray, np.ndarray]:
    """Free Clohessy-Wiltshire motion, the textbook solution.

    Args:
        r0: Position relative to the reference at ``t = 0``, lab axes [m], (3,).
        v0: Velocity at ``t = 0``, lab axes [m/s], (3,).
        n: Mean motion [rad/s].
        t: Time [s].
        approach: How the lab lies in the Hill frame: ``vbar`` or ``rbar``.

    Returns:
        Position and velocity at ``t``, lab axes.
    """
    P = lab_from_hill(approach)
    h0, w0 = P.T @ np.asarray(r0, float), P.T @ np.asarray(v0, float)
    X0, Y0, Z0 = h0
    U0, V0, W0 = w0
    s, c = math.sin(n * t), math.cos(n * t)
    X = (4 - 3 * c) * X0 + s / n * U0 + 2 / n * (1 - c) * V0
    Y = 6 * (s - n * t) * X0 + Y0 - 2 / n * (1 - c) * U0 + (4 * s - 3 * n * t) / n * V0
    Z = c * Z0 + s / n * W0
    U = 3 * n * s * X0 + c * U0 + 2 * s * V0
    V = 6 * n * (c - 1) * X0 - 2 * s * U0 + (4 * c - 3) * V0
    W = -n * s * Z0 + c * W0
    return P @ np.array([X, Y, Z]), P @ np.array([U, V, W])
