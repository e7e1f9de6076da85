r"""Contact between the chaser's probe and the target's face: geometry, laws, the 1-DoF ideal.

Geometry: the probe tip ``x`` (a point fixed in the chaser) and the face (a point ``f`` and an
outward unit normal ``n``, fixed in the target, a square of half side ``h``). The penetration and
its rate are

.. math:: d = (f - x)\cdot n, \qquad
          \dot d = (\dot f - \dot x)\cdot n + (f - x)\cdot(\omega_t \times n)
                 = (v_t(x) - \dot x)\cdot n,

with ``f'`` and ``x'`` the velocities of the material points and ``v_t(x)`` that of the target's
material point under the tip. The normal force ``f_n(d, d')`` acts
at the tip: ``+f_n n`` on the chaser, ``-f_n n`` on the target (equal and opposite), only while
``d > 0`` and the tip is over the face.

Laws (:class:`ContactLaw`):

* ``linear`` (default): :math:`f_n = \max(0, k d + c \dot d)` -- unilateral, it never pulls, so the
  contact ends when the force reaches zero, before ``d`` does;
* ``power``: :math:`f_n = \max(0, d^n (k + c \dot d))` with ``n`` in [1, 3], whose force starts and
  ends at zero; ``hunt-crossley`` is the power law with ``n = 3/2`` (Hunt and Crossley 1975), the
  Hertzian exponent of metal on metal;
* ``stiffening``: :math:`f_n = \max(0, k d (1 + (d/d_1)^2) + c \dot d)`, a mechanism whose springs
  engage as it goes in; ``flores``: Hunt-Crossley with Flores's damping, which scales with the
  contact's onset speed (Flores et al., Nonlinear Dyn. 65, 2011);
* an optional Coulomb friction ``mu`` on the tangential slip, regularised below ``slip`` [m/s].

:func:`restitution_1dof` is the continuous-time restitution of two bodies colliding centrally
under the linear law, in closed form: the ideal the loop must meet.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .. import _kernels as _k
from ..spatial import cross

if TYPE_CHECKING:
    from .lab import Lab

LAWS = ("linear", "hunt-crossley", "power", "stiffening", "flores")
EXPONENT_RANGE = (1.0, 3.0)  # of the power law: from a flat punch to beyond Hertz's 3/2
_KINDS = {"linear": _k.LAW_LINEAR, "hunt-crossley": _k.LAW_POWER, "power": _k.LAW_POWER,
          "stiffening": _k.LAW_STIFFENING, "flores": _k.LAW_FLORES}


@dataclass(frozen=True)
class ContactLaw:
    """Normal law and friction: the contact's truth, in the emulated lab and the ideal.

    ``stiffness`` [N/m, or N/m^n for the power laws], ``damping`` [N s/m, or N s/m^(n+1)], ``law`` one
    of :data:`LAWS`, ``exponent`` the power law's ``n`` (``hunt-crossley`` and ``flores`` fix it at
    1.5; the linear and stiffening laws have none), ``depth`` the stiffening law's ``d_1`` [m],
    ``restitution`` Flores's ``e``, ``friction`` Coulomb's coefficient, regularised below ``slip`` [m/s].
    """

    stiffness: float
    damping: float
    law: str = "linear"
    friction: float = 0.0
    slip: float = 1e-3
    exponent: float = 1.5
    depth: float = 1e-3
    restitution: float = 0.8

    @functools.cached_property
    def array(self) -> np.ndarray:
        """The law as the compiled calls take it (``LAW_SIZE`` values from ``LAW_KIND``)."""
        n = 1.5 if self.law in ("hunt-crossley", "flores") else float(self.exponent)
        return np.array([_KINDS[self.law], self.stiffness, self.damping, n, self.depth, self.restitution], float)

    def normal_force(self, d: float, dd: float, v0: float = 0.0) -> float:
        """The normal force at a penetration and its rate.

        * ``linear``: :math:`\\max(0, k d + c \\dot d)`;
        * ``hunt-crossley`` and ``power``: :math:`\\max(0, d^n (k + c \\dot d))`;
        * ``stiffening``: :math:`\\max(0, k d (1 + (d/d_1)^2) + c \\dot d)`;
        * ``flores``: :math:`\\max(0, k d^{3/2} (1 + \\tfrac{8 (1 - e)}{5 e} \\dot d / v_0))` (Flores et
          al. 2011), ``v0`` the contact's onset speed, taken no less than ``FLORES_ONSET`` m/s.

        Args:
            d: The penetration [m] (negative: apart).
            dd: Its rate [m/s].
            v0: The speed at which this contact began [m/s] (Flores's law only).

        Returns:
            The force [N]; zero out of contact (no law pulls).
        """
        return _k.law_force(self.array, float(d), float(dd), float(v0))


@dataclass
class ContactState:
    """Penetration ``d`` [m], its rate ``dd`` [m/s], the tip ``x`` and normal ``n`` in {L}, the
    tangential slip velocity of the tip over the face ``slip`` [m/s], and whether the tip is over
    the face (``inside``)."""

    d: float
    dd: float
    x: np.ndarray
    n: np.ndarray
    slip: np.ndarray
    inside: bool


def contact_state(tip_B, face_B, normal_B, half_size, c_c, R_c, v_c, w_c, c_t, R_t, v_t, w_t) -> ContactState:
    """The contact's kinematics from both bodies' states in {L}.

    The penetration's rate is that of the target's material point under the tip against the tip's,
    along the normal (the normal's turning drops out). The slip is the tip's over the face. The tip
    is over the face when its offset within the face's plane, in the face's axes, is within
    ``half_size`` (any, for ``half_size <= 0``).

    Args:
        tip_B: The probe's tip in the chaser's body frame (3,) [m].
        face_B: A point of the face in the target's body frame (3,) [m].
        normal_B: The face's outward normal in the target's body frame (3,).
        half_size: The face's half size [m].
        c_c: The chaser's centre of mass in {L} (3,) [m].
        R_c: The chaser's orientation (3, 3).
        v_c: The chaser's velocity (3,) [m/s].
        w_c: The chaser's angular velocity (3,) [rad/s].
        c_t: The target's centre of mass in {L} (3,) [m].
        R_t: The target's orientation (3, 3).
        v_t: The target's velocity (3,) [m/s].
        w_t: The target's angular velocity (3,) [rad/s].

    Returns:
        The penetration, its rate, the tip, the normal, the slip and whether the tip is over the face.
    """
    f = np.asarray
    return ContactState(*_k.pair_kinematics(f(tip_B, float), f(face_B, float), f(normal_B, float), float(half_size),
                                            f(c_c, float), f(R_c, float), f(v_c, float), f(w_c, float), f(c_t, float),
                                            f(R_t, float), f(v_t, float), f(w_t, float))[:6])


def restitution_1dof(stiffness: float, damping: float, m1: float, m2: float) -> float:
    r"""The restitution of a central impact under :math:`f = \max(0, k d + c\dot d)`, in continuous time.

    With the reduced mass :math:`\mu = m_1 m_2/(m_1+m_2)`, :math:`\omega_n = \sqrt{k/\mu}`,
    :math:`\zeta = c/(2\sqrt{k\mu})`, the compression starts at ``d = 0, d' = v_0`` and, while the
    force is positive, :math:`d = (v_0/\omega_d) e^{-\zeta\omega_n t}\sin\omega_d t`. The bodies part
    when ``k d + c d' = 0`` (at :math:`\tan\omega_d t = -c\omega_d/(k - c\zeta\omega_n)`, in the
    second quarter period); then :math:`e = -\dot d(t_e)/v_0`. This is not
    :math:`e^{-\zeta\pi/\sqrt{1-\zeta^2}}`, which holds for a force that may pull.

    Args:
        stiffness: ``k`` [N/m].
        damping: ``c`` [N s/m].
        m1: One body's mass [kg].
        m2: The other's [kg].

    Returns:
        The restitution ``e`` in [0, 1].
    """
    from scipy.optimize import brentq  # (scipy.optimize is slow to import, and a loop needs none of it)

    k, c = float(stiffness), float(damping)
    mu = m1 * m2 / (m1 + m2)
    wn = math.sqrt(k / mu)
    z = c / (2.0 * math.sqrt(k * mu))
    if c == 0.0:
        return 1.0
    if z < 1.0:
        wd = wn * math.sqrt(1.0 - z * z)

        def force(t):  # per unit v0
            e = math.exp(-z * wn * t)
            d = e * math.sin(wd * t) / wd
            dd = e * (math.cos(wd * t) - z * wn / wd * math.sin(wd * t))
            return k * d + c * dd

        te = brentq(force, 0.5 * math.pi / wd * 1e-6 + 1e-12, math.pi / wd, xtol=1e-15, rtol=1e-15)
        e = math.exp(-z * wn * te)
        return -(e * (math.cos(wd * te) - z * wn / wd * math.sin(wd * te)))
    # over-damped: the force k d + c d' decays to zero only as t -> inf or crosses once; integrate
    r1 = -wn * (z - math.sqrt(z * z - 1.0))
    r2 = -wn * (z + math.sqrt(z * z - 1.0))

    def d_and_dd(t):
        A = 1.0 / (r1 - r2)
        return A * (math.exp(r1 * t) - math.exp(r2 * t)), A * (r1 * math.exp(r1 * t) - r2 * math.exp(r2 * t))

    def force(t):
        d, dd = d_and_dd(t)
        return k * d + c * dd

    hi = 1.0 / wn
    while force(hi) > 0.0 and hi < 1e6 / wn:
        hi *= 2.0
    if force(hi) > 0.0:
        return 0.0
    te = brentq(force, 1e-12, hi, xtol=1e-15, rtol=1e-15)
    return -d_and_dd(te)[1]


@dataclass(frozen=True)
class PairGeometry:
    """The contact geometry in the two spacecraft's body frames {B}: the probe tip in the chaser's,
    the face point, its outward normal and half size in the target's."""

    tip: np.ndarray
    face: np.ndarray
    normal: np.ndarray
    half_size: float

    def state(self, chaser, target) -> ContactState:
        """:func:`contact_state` of two bodies, in one compiled call.

        Args:
            chaser: The chaser's :class:`~rss_pin.simulator.bodies.Body`.
            target: The target's.

        Returns:
            The contact's state.
        """
        return ContactState(*self.state_and_units(chaser, target)[:6])

    def state_and_units(self, chaser, target) -> tuple:
        """:meth:`state`'s fields and the wrench of a unit normal force at the tip on each body.

        Args:
            chaser: The chaser's :class:`~rss_pin.simulator.bodies.Body`.
            target: The target's.

        Returns:
            ``(d, dd, x, n, slip, inside, U_chaser, U_target)``, the wrenches about each centre of mass
            in {L} axes.
        """
        return _k.pair_state(self.tip, self.face, self.normal, float(self.half_size), chaser.c, chaser.R, chaser.v,
                             chaser.L, chaser.inertia_inv, target.c, target.R, target.v, target.L, target.inertia_inv)

    def wrenches(self, force, friction: float = 0.0, slip: float = 1e-3):
        """The contact's wrenches for a normal force law and Coulomb friction.

        Args:
            force: The normal force law ``force(d, dd)`` [N].
            friction: Coulomb's coefficient.
            slip: The slip speed below which friction is regularised [m/s].

        Returns:
            ``contact(chaser, target) -> (W_chaser, W_target)``, equal and opposite at the tip, about
            each centre of mass, {L} axes.
        """

        def contact(a, b):
            cs = self.state(a, b)
            f = force(cs.d, cs.dd) if cs.inside else 0.0
            if f <= 0.0:
                return np.zeros(6), np.zeros(6)
            F = f * cs.n
            if friction > 0.0:
                s = float(np.linalg.norm(cs.slip))
                if s > 0.0:
                    F = F - friction * f * cs.slip / max(s, slip)
            return np.concatenate([F, cross(cs.x - a.c, F)]), np.concatenate([-F, cross(cs.x - b.c, -F)])

        return contact


def pair_geometry(lab: Lab, tip_offset) -> PairGeometry:
    """The contact geometry in the spacecraft's body frames {B} (axes of {S}, origin at the centre of mass).

    Args:
        lab: The layout, whose chaser carries the probe and whose target carries the face.
        tip_offset: The probe tip's offset from its nominal point, in the chaser's {S} [m].

    Returns:
        The probe's tip and the face's point, normal and half size.
    """
    ch, tg = lab.chaser, lab.target
    return PairGeometry(ch.point_S + tip_offset - ch.com_S, tg.point_S - tg.com_S, tg.normal_S, tg.half_size)
