r"""The two simulated spacecraft as rigid bodies in {L}, stepped under held wrenches.

A :class:`Body` holds its centre of mass ``c`` and velocity ``v`` in {L}, its orientation ``R``
(body {B} to {L}) and its angular momentum ``L`` in {L}. A step of length ``h`` under a held wrench
``[f; tau]`` (about the centre of mass, {L} axes):

* translation exactly, by the :class:`~rss_pin.simulator.orbit.Propagator` (free or
  Clohessy-Wiltshire, with ``f / m`` held);
* rotation in momentum form as :class:`~rss_pin.allocation.spacecraft.RigidBodySpacecraft`:
  ``L`` advances exactly by ``tau h``, ``R`` by the exponential map at the implicit-midpoint
  angular velocity, so a torque-free body keeps ``L`` (and its energy) to rounding.

:func:`advance_pair` steps both bodies over a tick with a contact force that depends on their
state, in ``n`` sub-steps by the explicit midpoint rule (the force at the half-step state, held
over the sub-step): second order, so ``n`` of 10-40 per tick keeps the contact's energy to a
fraction of a per cent (the tests hold the pair, sub-stepped, to the closed-form restitution).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import _kernels as _k
from .orbit import Propagator


@dataclass
class Body:
    """A rigid spacecraft: ``mass`` [kg], body ``inertia`` about the centre of mass [kg m^2].

    The simulator loop's compiled tick (:func:`rss_pin._kernels.pair_advance_held`) writes ``c``,
    ``v``, ``R`` and ``L`` in place: to keep a value, copy it (:meth:`state`). ``inertia_inv`` is
    the inverse of ``inertia``, made once (the compiled calls read it)."""

    mass: float
    inertia: np.ndarray
    c: np.ndarray = field(default_factory=lambda: np.zeros(3))
    v: np.ndarray = field(default_factory=lambda: np.zeros(3))
    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    L: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        self.inertia = np.asarray(self.inertia, float)
        self.inertia_inv = np.linalg.inv(self.inertia)
        self.c, self.v, self.L = (np.asarray(x, float).copy() for x in (self.c, self.v, self.L))
        self.R = np.ascontiguousarray(self.R, float)

    def omega(self, R=None, L=None) -> np.ndarray:
        """The angular velocity in {L}, ``R I^-1 R^T L``.

        Args:
            R: An orientation to take (default: the body's).
            L: An angular momentum to take (default: the body's).

        Returns:
            The angular velocity (3,) [rad/s].
        """
        R = self.R if R is None else R
        return R @ (self.inertia_inv @ (R.T @ (self.L if L is None else L)))

    @property
    def twist(self) -> np.ndarray:
        """``[v; w]`` of the centre of mass, {L} axes."""
        return np.concatenate([self.v, self.omega()])

    def set_twist(self, twist) -> None:
        """Set the velocity and the angular momentum from a twist.

        Args:
            twist: ``[v; w]`` of the centre of mass, {L} axes [m/s, rad/s].
        """
        t = np.asarray(twist, float)
        self.v = t[:3].copy()
        self.L = self.R @ self.inertia @ (self.R.T @ t[3:])

    def energy(self) -> float:
        """The kinetic energy.

        Returns:
            The energy [J].
        """
        return float(_k.body_energy(self.mass, self.v, self.R, self.inertia_inv, self.L))

    def state(self):
        """A copy of the state, for :meth:`restore`.

        Returns:
            ``(c, v, R, L)``.
        """
        return self.c.copy(), self.v.copy(), self.R.copy(), self.L.copy()

    def restore(self, s) -> None:
        """Restore a state of :meth:`state`.

        Args:
            s: ``(c, v, R, L)``.
        """
        self.c, self.v, self.R, self.L = (x.copy() for x in s)

    def step(self, wrench, h: float, prop: Propagator) -> None:
        """Advance by a step under a held wrench.

        Three fixed-point passes of the implicit midpoint (see the module docstring), compiled.

        Args:
            wrench: ``[f; tau]`` at the centre of mass, {L} axes [N, N m].
            h: The step [s].
            prop: The translation's propagator (free, or Clohessy-Wiltshire).
        """
        Phi, Gam = prop.matrices(h)
        self.c, self.v, self.R, self.L = _k.body_step(self.c, self.v, self.R, self.L, self.inertia_inv, self.mass,
                                                      np.asarray(wrench, float), Phi, Gam, prop.origin, h)


def advance_pair(a: Body, b: Body, held_a, held_b, h: float, n: int, prop: Propagator, contact=None) -> np.ndarray:
    """Step two bodies under held wrenches plus a contact, sub-stepped (explicit midpoint).

    Args:
        a: One body, stepped in place.
        b: The other.
        held_a: The wrench held on ``a`` over the step, ``[f; tau]`` at its centre of mass.
        held_b: The wrench held on ``b``.
        h: The step [s].
        n: The sub-steps (0, or no ``contact``: one held step each).
        prop: The translation's propagator.
        contact: ``contact(a, b) -> (W_a, W_b)`` (:meth:`~rss_pin.simulator.contact.PairGeometry.wrenches`).

    Returns:
        The contact's mean wrench on ``a`` over the step (its impulse over ``h``), ``[f; tau]``.
    """
    if contact is None or n <= 0:
        a.step(held_a, h, prop)
        b.step(held_b, h, prop)
        return np.zeros(6)
    hs = h / n
    impulse = np.zeros(6)
    for _ in range(n):
        sa, sb = a.state(), b.state()
        Wa, Wb = contact(a, b)
        a.step(held_a + Wa, 0.5 * hs, prop)
        b.step(held_b + Wb, 0.5 * hs, prop)
        Wa, Wb = contact(a, b)
        a.restore(sa)
        b.restore(sb)
        a.step(held_a + Wa, hs, prop)
        b.step(held_b + Wb, hs, prop)
        impulse += Wa * hs
    return impulse / h
