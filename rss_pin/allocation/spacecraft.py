r"""Simulated spacecraft dynamics: Eq. 1 as an admittance, and a rigid body with the gyroscopic term.

The paper prints Eq. 1 as :math:`\mathcal F = M\ddot x - B\dot x + Kx`; physically a damper opposes
velocity, so here it is the usual admittance

.. math:: M \ddot x + B \dot x + K x = F ,

6-DoF, ``x = [position; rotation vector]`` of the spacecraft's centre of mass from its reference,
``F = [force; torque]`` at the centre of mass in {0} axes ([linear; angular] order throughout).
Zero-g is ``B = K = 0`` (the default).

Integration: **exact zero-order hold**. Over a tick the input wrench is held constant and the
linear system is advanced by its matrix exponential (computed once per ``dt``), so a constant force
gives the exact parabola and a spring the exact oscillation, at any ``dt``.

:class:`RigidBodySpacecraft` adds the gyroscopic term of a rotating body,
:math:`I\dot\omega + \omega \times I\omega = \tau` (body axes), integrated in momentum form: the
world angular momentum ``L`` advances exactly under a held torque, the orientation by the
exponential map at the implicit-midpoint angular velocity, so torque-free motion conserves ``L``
to rounding.

Defaults: a 500 kg spacecraft with principal inertia diag(120, 150, 100) kg m^2.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..errors import InertiaError
from ..spatial import as_finite, in_range

DEFAULT_MASS = 500.0
DEFAULT_INERTIA = (120.0, 150.0, 100.0)


def _spd(matrix, name: str, n: int) -> np.ndarray:
    M = as_finite(matrix, name, (n, n))
    if not np.allclose(M, M.T, atol=1e-12 * max(1.0, np.abs(M).max())):
        raise InertiaError(name, "not symmetric")
    if np.linalg.eigvalsh(M).min() <= 0:
        raise InertiaError(name, f"not positive definite (eigenvalues {np.linalg.eigvalsh(M).tolist()})")
    return M


def mass_matrix(mass: float = DEFAULT_MASS, inertia=DEFAULT_INERTIA) -> np.ndarray:
    """The spacecraft's 6x6 mass matrix ``M = blockdiag(m I3, I)``.

    Args:
        mass: The mass [kg].
        inertia: The principal moments (3,) or the (3, 3) inertia [kg m^2].

    Returns:
        ``M``.

    Raises:
        OutOfRangeError: The mass is not positive.
        InertiaError: ``M`` is not symmetric positive definite.
    """
    mass = in_range(mass, "mass", 0.0, None, open_lower=True)
    In = np.diag(as_finite(inertia, "inertia", (3,))) if np.ndim(inertia) == 1 else as_finite(
        inertia, "inertia", (3, 3))
    M = np.zeros((6, 6))
    M[:3, :3] = mass * np.eye(3)
    M[3:, 3:] = In
    return _spd(M, "M", 6)


@dataclass
class Spacecraft:
    """Eq. 1 admittance ``M x'' + B x' + K x = F`` with exact zero-order-hold steps of ``dt``.

    Attributes:
        M, B, K: 6x6 inertia [kg, kg m^2], damping and stiffness (``B = K = 0``: zero-g).
        dt: Tick [s].
        x: Displacement ``[position; rotation vector]`` of the centre of mass [m, rad].
        v: Twist ``[v; w]`` of the centre of mass in {0} [m/s, rad/s].
    """

    dt: float
    M: np.ndarray = field(default_factory=mass_matrix)
    B: np.ndarray = field(default_factory=lambda: np.zeros((6, 6)))
    K: np.ndarray = field(default_factory=lambda: np.zeros((6, 6)))
    x: np.ndarray = field(default_factory=lambda: np.zeros(6))
    v: np.ndarray = field(default_factory=lambda: np.zeros(6))

    def __post_init__(self):
        self.dt = in_range(self.dt, "dt", 0.0, None, open_lower=True)
        self.M = _spd(self.M, "M", 6)
        self.B = as_finite(self.B, "B", (6, 6))
        self.K = as_finite(self.K, "K", (6, 6))
        self.x = as_finite(self.x, "x", (6,)).copy()
        self.v = as_finite(self.v, "v", (6,)).copy()
        Minv = np.linalg.inv(self.M)
        # state s = [x; v]: s' = A s + G F; exact ZOH via the exponential of [[A, G], [0, 0]] dt
        Z = np.zeros((18, 18))
        Z[:6, 6:12] = np.eye(6)
        Z[6:12, :6] = -Minv @ self.K
        Z[6:12, 6:12] = -Minv @ self.B
        Z[6:12, 12:] = Minv
        from scipy.linalg import expm  # (scipy.linalg is slow to import, and the rigid body needs none of it)

        E = expm(Z * self.dt)
        self._Phi = E[:12, :12]
        self._Gam = E[:12, 12:]

    @property
    def mass(self) -> float:
        return float(self.M[0, 0])

    def step(self, wrench) -> np.ndarray:
        """Advance one tick under a wrench (exact zero-order hold).

        Args:
            wrench: ``[f; tau]`` at the centre of mass, in {0} [N, N m].

        Returns:
            The twist after the tick.

        Raises:
            NonFiniteInputError: The wrench is not six finite numbers.
        """
        F = np.asarray(wrench, dtype=float)
        if F.shape != (6,) or not np.isfinite(F).all():
            F = as_finite(wrench, "wrench", (6,))
        s = self._Phi @ np.concatenate([self.x, self.v]) + self._Gam @ F
        self.x, self.v = s[:6], s[6:]
        return self.v.copy()


@dataclass
class RigidBodySpacecraft:
    """A free rigid body: ``m c'' = f`` and ``I w' + w x I w = tau`` (body), momentum-form steps.

    Attributes:
        dt: Tick [s]; mass [kg]; inertia: 3x3 body inertia about the centre of mass [kg m^2].
        c, vc: Centre-of-mass position and velocity in {0}; R: orientation (body to {0});
        L: angular momentum in {0} [kg m^2/s].
    """

    dt: float
    mass: float = DEFAULT_MASS
    inertia: np.ndarray = field(default_factory=lambda: np.diag(DEFAULT_INERTIA))
    c: np.ndarray = field(default_factory=lambda: np.zeros(3))
    vc: np.ndarray = field(default_factory=lambda: np.zeros(3))
    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    L: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        self.inertia = _spd(self.inertia, "inertia", 3)
        self.inertia_inv = np.linalg.inv(self.inertia)
        self.M = mass_matrix(self.mass, self.inertia)

    def omega(self, R=None) -> np.ndarray:
        """The angular velocity in {0}, ``w = R I^-1 R^T L``.

        Args:
            R: An orientation to take (default: the body's).

        Returns:
            The angular velocity (3,) [rad/s].
        """
        R = self.R if R is None else R
        return R @ (self.inertia_inv @ (R.T @ self.L))

    @property
    def v(self) -> np.ndarray:
        """Twist ``[v; w]`` of the centre of mass in {0}."""
        return np.concatenate([self.vc, self.omega()])

    @v.setter
    def v(self, twist) -> None:
        t = as_finite(twist, "twist", (6,))
        self.vc = t[:3].copy()
        self.L = self.R @ self.inertia @ (self.R.T @ t[3:])

    def energy(self) -> float:
        """The kinetic energy.

        Returns:
            The energy [J].
        """
        w = self.omega()
        return 0.5 * self.mass * self.vc @ self.vc + 0.5 * w @ self.L

    def step(self, wrench) -> np.ndarray:
        """Advance one tick under a held wrench: exact translation, implicit-midpoint rotation.

        Args:
            wrench: As :meth:`Spacecraft.step`'s.

        Returns:
            The twist ``[v; w]`` of the centre of mass in {0} after the tick.

        Raises:
            NonFiniteInputError: The wrench is not six finite numbers.
        """
        F = as_finite(wrench, "wrench", (6,))
        dt = self.dt
        a = F[:3] / self.mass
        self.c = self.c + self.vc * dt + 0.5 * a * dt * dt
        self.vc = self.vc + a * dt
        L1 = self.L + F[3:] * dt  # exact under a held torque; torque-free: L1 == L
        # implicit midpoint for the rotation: w_mid = R_mid I^-1 R_mid^T L_mid, a few fixed-point passes
        R_new = self.R
        for _ in range(6):
            w0, w1 = self.omega(self.R), R_new @ (self.inertia_inv @ (R_new.T @ L1))
            R_new = pin.exp3(0.5 * (w0 + w1) * dt) @ self.R
        self.R, self.L = R_new, L1
        return self.v
