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
* ``model`` (the default of ``dock``): a contact model :math:`\hat f = \max(0, \hat k (d - \hat d_0)
  + \hat c \dot d)` estimated online from the sensed force and the reached penetration
  (:class:`ContactEstimator`; ``d_0``, where the surfaces meet, is an unknown), run on the
  *simulated* bodies' poses and sub-stepped within the tick; what the model does not explain (the
  sensed wrench minus the model at the reached poses: other forces, model error) is passed through
  as measured. A slow calibration touch before the run gives its prior.
"""

from __future__ import annotations

import numpy as np

from .. import _kernels as _k
from ..errors import ChoiceError
from .config import METHODS

# below this the sensed normal force is not taken as contact by the estimator [N]
CONTACT_THRESHOLD = 2.0


class ContactEstimator:
    r"""Least squares of :math:`f_m = k d + c \dot d + b` over every sample in contact (information
    form: ``A += phi phi^T``, ``y += phi f``), so the calibration touch and every later contact add
    up. ``d_0 = -b/k`` is where the surfaces meet."""

    def __init__(self, threshold: float = CONTACT_THRESHOLD):
        self.A = np.zeros((3, 3))
        self.y = np.zeros(3)
        self.n = 0
        self.threshold = threshold
        self.theta = None

    def update(self, d: float, dd: float, f: float) -> None:
        if f <= self.threshold:
            return
        _k.ls_accumulate(self.A, self.y, float(d), float(dd), float(f))
        self.n += 1
        if self.n >= 3:
            # least squares (minimum norm while the samples span fewer than three directions;
            # numpy.linalg.lstsq's, compiled)
            th = _k.sym_lstsq(self.A, self.y, 1e-12)
            if th[0] > 0:
                self.theta = th

    def warm(self) -> None:
        """Load the compiled calls of :meth:`update` -- made only in contact -- on copies of the
        estimate (it is left as it was): numba loads a cached kernel on its first call, a stall of
        ms that would fall on a run's first tick in contact."""
        A, y = self.A.copy(), self.y.copy()
        _k.ls_accumulate(A, y, 0.0, 0.0, 1.0)
        _k.sym_lstsq(A, y, 1e-12)

    @property
    def ready(self) -> bool:
        return self.theta is not None

    @property
    def stiffness(self) -> float:
        return float(self.theta[0]) if self.ready else float("nan")

    @property
    def damping(self) -> float:
        return float(self.theta[1]) if self.ready else float("nan")

    @property
    def meeting(self) -> float:
        """``d_0``: the nominal penetration at which the surfaces meet [m]."""
        return float(-self.theta[2] / self.theta[0]) if self.ready else float("nan")

    def force(self, d: float, dd: float) -> float:
        """The model's normal force (unilateral, zero before the surfaces meet)."""
        if not self.ready:
            return 0.0
        k, c, b = self.theta
        if k * d + b <= 0.0:
            return 0.0
        return max(0.0, k * d + c * dd + b)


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
        """The normal force to apply over the tick for the sensed ``f_m`` and the simulated rate."""
        return f_m

    def observe(self, f: float, delta_d: float) -> None:
        """After the tick: ``f`` was applied while the simulated penetration changed by ``delta_d``."""


class VirtualDamping(Method):
    name = "damping"

    def normal_force(self, f_m, dd_sim):
        if f_m <= self.estimator.threshold or not self.estimator.ready:
            return f_m
        c_v = self.estimator.stiffness * (self.delay + 0.5 * self.dt)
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
        if self.active:
            self.energy += f * delta_d


class ModelBased(Method):
    name = "model"
    substeps = True


_CLASSES = {cls.name: cls for cls in (ModelBased, VirtualDamping, Passivity, Method)}


def make_method(name: str, estimator: ContactEstimator, dt: float, delay: float, mu: float) -> Method:
    """A method by name (:data:`~rss_pin.simulator.config.METHODS`)."""
    if name not in METHODS:
        raise ChoiceError("compensation", name, METHODS)
    return _CLASSES[name](estimator, dt, delay, mu)
