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
  as measured. A slow calibration touch before the run gives its prior. Friction is learnt the same
  way (:meth:`ContactEstimator.update_friction`, Coulomb's coefficient from the sensed tangential
  force): once found, the sensed tangential force is taken out too, and the model's friction acts
  on the simulated slip.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _kernels as _k
from ..errors import ChoiceError
from .config import METHODS

# below this the sensed normal force is not taken as contact by the estimator [N]
CONTACT_THRESHOLD = 2.0
# the power law replaces the linear one when its residual on the calibration touch is below this
# fraction of the linear one's: a linear mechanism's own fit leaves only the sensors' noise
POWER_BETTER = 0.5
EXPONENTS = (1.0, 2.5)  # the power law's exponents tried
MEETING_SEARCH = 0.005  # m: how far before the shallowest sample in contact the meeting point is sought
MAX_SAMPLES = 20000  # samples in contact kept for choose_law
# friction is learnt from samples whose normal force is above this [N] and this share of the largest
# seen, where the sensors' noise is a small part of the tangential force
FRICTION_FORCE = 50.0
FRICTION_SHARE = 0.3
# a tangential force below this share of the normal is the sensors' noise and the reached normal's
# misalignment, not friction
FRICTION_FLOOR = 0.02


def linear_rms(d, dd, f) -> float:
    """The residual of the linear law's least-squares fit ``f = k d + c d' + b`` to samples.

    Args:
        d: The penetrations [m].
        dd: Their rates [m/s].
        f: The normal forces [N].

    Returns:
        The residual's RMS [N].
    """
    X = np.column_stack([d, dd, np.ones_like(d)])
    return float(np.sqrt(np.mean((X @ np.linalg.lstsq(X, f, rcond=None)[0] - f) ** 2)))


class ContactEstimator:
    r"""The contact's law, learnt from the sensed force and the reached penetration.

    Two models, least squares over every sample in contact (information form: ``A += phi phi^T``,
    ``y += phi f``), so the calibration touch and every later contact add up:

    * linear (the start): :math:`f_m = k d + c \dot d + b`, with ``d_0 = -b/k`` where the surfaces meet;
    * power: :math:`f_m = s^n (k + c \dot d)`, ``s = d - d_0``, once :meth:`choose_law` has found on
      the calibration touch's samples that it explains them far better than the linear one (a
      Hertzian or stiffening mechanism); ``n`` and ``d_0`` are then fixed and ``k``, ``c`` learnt on.

    :attr:`theta` is ``[k, c, b, n, d0]`` (``n = 0``: linear), as the compiled contact model takes it.
    """

    def __init__(self, threshold: float = CONTACT_THRESHOLD):
        self.A = np.zeros((3, 3))
        self.y = np.zeros(3)
        self.Ap = np.zeros((2, 2))
        self.yp = np.zeros(2)
        self.n = 0
        self.threshold = threshold
        self.theta = None
        self.exponent = 0.0  # 0: the linear model
        self.d0 = 0.0
        self.samples: list[tuple[float, float, float]] = []  # (d, dd, f) in contact, for choose_law
        self.deepest = -math.inf  # the deepest penetration in contact seen [m]
        self.friction = 0.0  # Coulomb's coefficient: 0 until a tangential force above the floor is sensed
        self._ratio = 0.0  # the largest tangential-to-normal ratio sensed
        self._f_peak = 0.0  # the largest normal force of those samples [N]

    def update(self, d: float, dd: float, f: float) -> None:
        """Add a sample in contact; one at or below :attr:`threshold` is ignored.

        Args:
            d: The reached penetration [m].
            dd: Its rate [m/s].
            f: The sensed normal force [N].
        """
        if f <= self.threshold:
            return
        if len(self.samples) < MAX_SAMPLES:
            self.samples.append((float(d), float(dd), float(f)))
        self.deepest = max(self.deepest, float(d))
        _k.ls_accumulate(self.A, self.y, float(d), float(dd), float(f))
        self.n += 1
        if self.exponent:
            s = d - self.d0
            if s > 0.0:
                self._accumulate_power(s, dd, f)
                self._solve_power()
        elif self.n >= 3:
            # least squares (minimum norm while the samples span fewer than three directions;
            # numpy.linalg.lstsq's, compiled)
            th = _k.sym_lstsq(self.A, self.y, 1e-12)
            if th[0] > 0:
                self.theta = np.array([th[0], th[1], th[2], 0.0, 0.0])

    def update_friction(self, f: float, f_t: float) -> None:
        """Add a sample of the sensed force in contact to the friction's estimate.

        Coulomb's coefficient is the largest ratio of the tangential to the normal force among the
        samples whose normal force is above :data:`FRICTION_FORCE` and :data:`FRICTION_SHARE` of the
        largest seen: the slip of a contact reaches its friction cone, where sticking stays inside
        it. A ratio below :data:`FRICTION_FLOOR` leaves it 0.

        Args:
            f: The sensed normal force [N].
            f_t: The sensed tangential force's magnitude [N].
        """
        if not f >= FRICTION_FORCE:
            return
        self._f_peak = max(self._f_peak, float(f))
        if f >= FRICTION_SHARE * self._f_peak:
            self._ratio = max(self._ratio, float(f_t) / float(f))
            self.friction = self._ratio if self._ratio >= FRICTION_FLOOR else 0.0

    def _accumulate_power(self, s, dd, f) -> None:
        sn = s ** self.exponent
        phi = np.array([sn, sn * dd])
        self.Ap += np.outer(phi, phi)
        self.yp += phi * f

    def _solve_power(self) -> None:
        th = np.linalg.lstsq(self.Ap, self.yp, rcond=1e-12)[0]
        if th[0] > 0:
            self.theta = np.array([th[0], th[1], 0.0, self.exponent, self.d0])

    def choose_law(self, better: float = POWER_BETTER) -> dict:
        """Fit both models to the samples so far (the calibration touch's) and keep the power law
        when its residual is below ``better`` times the linear one's.

        Args:
            better: The power law's residual, as a fraction of the linear law's, below which it is kept.

        Returns:
            ``{"law", "exponent", "rms_linear", "rms_power"}`` (the residuals in N).
        """
        from scipy.optimize import minimize_scalar  # (imported where used: it is slow to import)

        S = np.array(self.samples) if self.samples else np.zeros((0, 3))
        out = {"law": "linear", "exponent": None, "rms_linear": None, "rms_power": None}
        if len(S) < 10:
            return out
        d, dd, f = S.T
        rms_lin = linear_rms(d, dd, f)
        best = (math.inf, 0.0, 0.0)
        dmin = float(d.min())
        for n in np.arange(EXPONENTS[0], EXPONENTS[1] + 1e-9, 0.05):
            def rms(d0, n=n):
                sn = (d - d0) ** n
                Y = np.column_stack([sn, sn * dd])
                th = np.linalg.lstsq(Y, f, rcond=None)[0]
                return float(np.sqrt(np.mean((Y @ th - f) ** 2)))
            # the meeting point lies before every sample in contact; the residual is unimodal in it here
            sol = minimize_scalar(rms, bounds=(dmin - MEETING_SEARCH, dmin - 1e-9), method="bounded",
                                  options={"xatol": 1e-9})
            if sol.fun < best[0]:
                best = (float(sol.fun), float(n), float(sol.x))
        out.update(rms_linear=rms_lin, rms_power=best[0])
        if best[0] < better * rms_lin:
            self.exponent, self.d0 = best[1], best[2]
            self.Ap[:], self.yp[:] = 0.0, 0.0
            for di, ddi, fi in S:
                if di > self.d0:
                    self._accumulate_power(di - self.d0, ddi, fi)
            self._solve_power()
            out.update(law="power", exponent=self.exponent)
        return out

    @property
    def ready(self) -> bool:
        return self.theta is not None

    @property
    def stiffness(self) -> float:
        """``k`` [N/m, or N/m^n for the power law]."""
        return float(self.theta[0]) if self.ready else float("nan")

    @property
    def damping(self) -> float:
        """``c`` [N s/m, or N s/m^(n+1) for the power law]."""
        return float(self.theta[1]) if self.ready else float("nan")

    @property
    def meeting(self) -> float:
        """``d_0``: the nominal penetration at which the surfaces meet [m]."""
        if not self.ready:
            return float("nan")
        return float(self.d0) if self.exponent else float(-self.theta[2] / self.theta[0])

    def tangent_stiffness(self, d: float) -> float:
        """The model's ``df/dd`` at a penetration.

        At the deepest sample seen, if that is deeper: a contact stiffens as it goes in.

        Args:
            d: The penetration [m].

        Returns:
            ``k`` for the linear law, ``n k s^(n-1)`` for the power law [N/m]; NaN before the model is ready.
        """
        if not self.ready:
            return float("nan")
        if not self.exponent:
            return self.stiffness
        s = max(d, self.deepest) - self.d0
        return float(self.exponent * self.theta[0] * max(s, 0.0) ** (self.exponent - 1.0))

    def force(self, d: float, dd: float) -> float:
        """The model's normal force, unilateral and zero before the surfaces meet.

        Args:
            d: The penetration [m].
            dd: Its rate [m/s].

        Returns:
            The force [N]; 0 before the model is ready.
        """
        if not self.ready:
            return 0.0
        k, c, b, n, d0 = self.theta
        if n:
            s = d - d0
            return max(0.0, s ** n * (k + c * dd)) if s > 0.0 else 0.0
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
