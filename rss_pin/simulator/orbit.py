r"""Translational dynamics of the simulated spacecraft in {L}: free (zero-g) or Clohessy-Wiltshire.

Both are linear, so a held acceleration ``u`` over a step ``h`` is integrated exactly by the
matrix exponential of the augmented system (exact zero-order hold):

.. math:: \dot s = A s + \begin{bmatrix} 0 \\ I \end{bmatrix} u, \qquad s = \begin{bmatrix} r \\ v \end{bmatrix} .

Clohessy-Wiltshire about a circular reference orbit of mean motion ``n`` [rad/s], with radial
``X`` = lab z, along-track ``Y`` = lab x, cross-track ``Z`` = lab y and ``r`` relative to the
reference (the target's initial position):

.. math:: \ddot X = 3 n^2 X + 2 n \dot Y, \quad \ddot Y = -2 n \dot X, \quad \ddot Z = -n^2 Z .

Time-scaled orbits (``n`` far above a real 1.1e-3 rad/s) are a normal ground-test choice: any
``n > 0`` is accepted. :func:`cw_closed_form` is the textbook solution (e.g. Curtis, *Orbital
Mechanics for Engineering Students*, Sec. 7.4), which the tests hold the propagator to.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

# lab axis index of the radial (X), along-track (Y) and cross-track (Z) directions
RADIAL, ALONG, CROSS = 2, 0, 1


def system_matrix(mean_motion: float | None) -> np.ndarray:
    """The 6x6 ``A`` of ``[r; v]`` in lab axes (``None`` or 0: free motion)."""
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    if mean_motion:
        n = float(mean_motion)
        A[3 + RADIAL, RADIAL] = 3.0 * n * n
        A[3 + RADIAL, 3 + ALONG] = 2.0 * n
        A[3 + ALONG, 3 + RADIAL] = -2.0 * n
        A[3 + CROSS, CROSS] = -n * n
    return A


class Propagator:
    """Exact held-acceleration steps of ``[r; v]``, with ``(Phi, Gamma)`` cached per step length."""

    def __init__(self, mean_motion: float | None = None, origin=(0.0, 0.0, 0.0)):
        self.mean_motion = mean_motion
        self.origin = np.asarray(origin, float).copy()
        self._A = system_matrix(mean_motion)
        self._cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def matrices(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        m = self._cache.get(h)
        if m is None:
            Z = np.zeros((9, 9))
            Z[:6, :6] = self._A
            Z[3:6, 6:] = np.eye(3)
            E = expm(Z * h)
            m = self._cache[h] = (E[:6, :6].copy(), E[:6, 6:].copy())
        return m

    def step(self, c, v, accel, h: float) -> tuple[np.ndarray, np.ndarray]:
        """Position (in {L}) and velocity after ``h`` under the held acceleration ``accel``."""
        Phi, Gam = self.matrices(h)
        s = np.concatenate([c - self.origin, v])
        s = Phi @ s + Gam @ accel
        return s[:3] + self.origin, s[3:]


def cw_closed_form(r0, v0, n: float, t: float) -> tuple[np.ndarray, np.ndarray]:
    """Free Clohessy-Wiltshire motion: position and velocity (lab axes, relative to the reference)
    after ``t`` from ``r0``, ``v0``."""
    X0, Y0, Z0 = r0[RADIAL], r0[ALONG], r0[CROSS]
    U0, V0, W0 = v0[RADIAL], v0[ALONG], v0[CROSS]
    s, c = math.sin(n * t), math.cos(n * t)
    X = (4 - 3 * c) * X0 + s / n * U0 + 2 / n * (1 - c) * V0
    Y = 6 * (s - n * t) * X0 + Y0 - 2 / n * (1 - c) * U0 + (4 * s - 3 * n * t) / n * V0
    Z = c * Z0 + s / n * W0
    U = 3 * n * s * X0 + c * U0 + 2 * s * V0
    V = 6 * n * (c - 1) * X0 - 2 * s * U0 + (4 * c - 3) * V0
    W = -n * s * Z0 + c * W0
    r, v = np.zeros(3), np.zeros(3)
    r[RADIAL], r[ALONG], r[CROSS] = X, Y, Z
    v[RADIAL], v[ALONG], v[CROSS] = U, V, W
    return r, v
