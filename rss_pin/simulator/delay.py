r"""Keeping the contact's energy true through a sampled, delayed loop.

A contact seen through a loop that samples at ``T`` and answers after ``tau`` acts on the simulated
bodies with the force of ``tau + T/2`` ago on average: for a spring ``k`` that is a negative damping
of about ``k (tau + T/2)`` (Zebenay et al. 2013-2014), and the bodies part faster than they met.
Each method here turns the sensed normal force ``f_m`` (or the sensed wrenches) into what the
simulated spacecraft receive, using only what a real lab gives -- the sensor samples, the joint
feedback (through forward kinematics: the penetration ``d_r`` and its rate at the reached poses),
the hardware's geometry, the loop's measured delay -- and what it learns itself:

* ``none``: the sensed wrench, held over the tick.
* ``damping``: virtual damping :math:`f = \max(0, f_m + \hat k (\tau + T/2)\, \dot d_{sim})` while in
  contact (``f_m`` above :data:`CONTACT_THRESHOLD`: the sensors' noise is no contact), with
  :math:`\hat k` the online stiffness estimate; cancels the loop's negative damping to first order
  in :math:`\omega_n (\tau + T/2)`.
* ``passivity``: a time-domain passivity observer and controller on the contact port (Hannaford and
  Ryu 2002; Ryu, Kwon and Hannaford 2004): the energy the contact has taken from the simulation,
  :math:`E_k = \sum_j f_j \Delta d_{sim,j}` (the textbook :math:`T \sum f v`, here the exact work of
  the held force), is kept non-negative by capping the force whenever the next tick would take it
  below zero (:class:`Passivity`). It guarantees that the contact never adds energy (``e <= 1``), not
  that it dissipates what the real one does.
* ``model`` (the default of ``dock``): a contact model (:class:`ContactEstimator`, e.g.
  :math:`\hat f = \max(0, \hat k (d - \hat d_0) + \hat c \dot d)`; ``d_0``, where the surfaces meet,
  is an unknown) fitted from the sensed force and the reached penetration, run on the
  *simulated* bodies' poses and sub-stepped within the tick; what the model does not explain (the
  sensed wrench minus the model at the reached poses: other forces, model error) is passed through
  as measured. A slow calibration touch before the run gives its law and prior
  (:mod:`~rss_pin.simulator.estimator`). Friction is learnt the same
  way (:meth:`ContactEstimator.update_friction`, Coulomb's coefficient from the sensed tangential
  force): once found, the sensed tangential force is taken out too, and the model's friction acts
  on the simulated slip.
"""

from __future__ import annotations

import numpy as np

from ..errors import ChoiceError
from .config import METHODS
from .estimator import CONTACT_THRESHOLD, ContactEstimator, linear_rms


class Method:
    """What the simulated bodies receive of the sensed contact (see the module docstring).

    ``mu`` is the reduced mass of the two simulated spacecraft along the contact normal [kg].
    """

    name = "none"
    substeps = False  # run a contact model on the simulated poses within the tick

    def __init__(self, estimator: ContactEstimator, dt: float, delay: float, mu: float):
        self.estimator = estimator
        self.dt = dt
        self.delay = delay
        self.mu = mu

    def normal_force(self, f_m: float, dd_sim: float) -> float:
        """The normal force to apply over the tick.

        Args:
            f_m: The sensed normal force [N].
            dd_sim: The simulated penetration's rate [m/s].

        Returns:
            The force [N].
        """
        return f_m

    def observe(self, f: float, delta_d: float) -> None:
        """Learn what the tick did.

        Args:
            f: The force applied over it [N].
            delta_d: The simulated penetration's change over it [m].
        """


class VirtualDamping(Method):
    name = "damping"

    def normal_force(self, f_m, dd_sim):
        """The sensed force plus a virtual damping of the delay's phase lag (see :meth:`Method.normal_force`)."""
        if f_m <= self.estimator.threshold or not self.estimator.ready:
            return f_m
        c_v = self.estimator.tangent_stiffness(0.0) * (self.delay + 0.5 * self.dt)
        return max(0.0, f_m + c_v * dd_sim)


class Passivity(Method):
    r"""The port's energy is the exact work of the held force, ``E += f (d_{k+1} - d_k)``; before a
    tick the force is capped so that it cannot take ``E`` below zero: over a tick the held ``f``
    changes the penetration by :math:`\dot d T - f T^2 / (2\mu)`, so ``E`` stays non-negative for
    every ``f`` up to the positive root of :math:`E + f \dot d T - f^2 T^2/(2\mu) = 0`."""

    name = "passivity"

    def __init__(self, estimator, dt, delay, mu):
        super().__init__(estimator, dt, delay, mu)
        self.energy = 0.0
        self.active = False

    def normal_force(self, f_m, dd_sim):
        """The sensed force, capped so that the port's energy stays non-negative (see :meth:`Method.normal_force`)."""
        self.active = f_m > self.estimator.threshold
        if not self.active:
            self.energy = 0.0  # out of contact (the sensors' noise aside): the next contact starts with an empty port
            return f_m
        T, E = self.dt, max(self.energy, 0.0)
        if E + f_m * dd_sim * T - f_m * f_m * T * T / (2.0 * self.mu) >= 0.0:
            return f_m
        root = self.mu / (T * T) * (dd_sim * T + np.sqrt(dd_sim * dd_sim * T * T + 2.0 * E * T * T / self.mu))
        return float(min(f_m, max(0.0, root)))

    def observe(self, f, delta_d):
        """Add the tick's work to the port's energy (see :meth:`Method.observe`)."""
        if self.active:
            self.energy += f * delta_d


class ModelBased(Method):
    name = "model"
    substeps = True


_CLASSES = {cls.name: cls for cls in (ModelBased, VirtualDamping, Passivity, Method)}


def make_method(name: str, estimator: ContactEstimator, dt: float, delay: float, mu: float) -> Method:
    """A delay compensation method by name.

    Args:
        name: One of :data:`~rss_pin.simulator.config.METHODS`.
        estimator: The contact estimator it reads.
        dt: The tick [s].
        delay: The lab's delay it compensates [s].
        mu: The reduced mass of the two spacecraft along the contact normal [kg].

    Returns:
        The method.

    Raises:
        ChoiceError: The name is unknown.
    """
    if name not in METHODS:
        raise ChoiceError("compensation", name, METHODS)
    return _CLASSES[name](estimator, dt, delay, mu)


__all__ = ["CONTACT_THRESHOLD", "ContactEstimator", "Method", "linear_rms", "make_method"]
