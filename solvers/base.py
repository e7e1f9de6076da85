r"""The interface shared by the allocation strategies, and the per-tick context they read.

A strategy turns the tick's context into a desired aux rate ``rate`` [m/s or rad/s]. *Soft*
strategies are followed as closely as the limits allow (the QP's cost); *hard* ones (the fixed
splits of prior work) are imposed as ``aux rate = s * rate``, scaled with the command.

Workspace ratios, logged for every strategy: the hexapod's aux-aligned coordinate ``h`` (x [m] or
yaw [rad] offset) sits in its exact interval ``[lo, hi]``, the aux position ``a`` in
``[a_lo, a_hi]``;

.. math:: ws_{plat} = 2\frac{h - lo}{hi - lo} - 1, \qquad ws_{aux} = 2\frac{a - a_{lo}}{a_{hi} - a_{lo}} - 1,

both in [-1, 1] (-1 at the lower end). The paper's "percentage of workspace remaining" is this
ratio read from the other end; the signed form gives the error ``e = ws_plat - ws_aux`` (Eq. 3) a
direction: ``e > 0`` asks the aux to move up and take over the hexapod's excursion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class TickContext:
    """What a strategy may read at a tick (filled by the controller; SI units).

    Attributes:
        platform: The :class:`~rss_pin.platform.model.Platform`.
        dt: Tick [s].
        aux, aux_rate: Aux position and its last rate.
        p, R: Pose of {P} in {C}; ``h`` the aux-aligned hexapod coordinate (offset).
        lengths: Leg lengths [m]; ``J_inv`` the 6x6 inverse Jacobian at the pose.
        twist: Commanded payload twist ``[v; w]`` of {P} in {0}.
        aux_share: Leg-rate response to a unit aux rate with the payload held (``l' = -aux_share
            * rate``), and ``twist_share`` the leg rates of the command with the aux held.
        lo, hi: Exact interval of ``h``; ``ws_plat``, ``ws_aux``, ``e``: the ratios above.
        mass: The simulated spacecraft's mass (slide) or inertia about the aux axis (rotary).
    """

    platform: object
    dt: float
    mass: float
    aux: float = 0.0
    aux_rate: float = 0.0
    p: np.ndarray | None = None
    R: np.ndarray | None = None
    h: float = 0.0
    lengths: np.ndarray | None = None
    J_inv: np.ndarray | None = None
    twist: np.ndarray | None = None
    aux_share: np.ndarray | None = None
    twist_share: np.ndarray | None = None
    lo: float = -math.inf
    hi: float = math.inf
    ws_plat: float = 0.0
    ws_aux: float = 0.0
    e: float = 0.0

    @property
    def aux_column(self) -> int:
        """Column of the C-frame twist aligned with the aux axis: 0 (v_x) or 5 (w_z)."""
        return 0 if self.platform.aux.kind == "prismatic" else 5


class Strategy:
    """Base class: override :meth:`rate`. ``hard`` strategies impose their rate."""

    name = "strategy"
    hard = False

    def reset(self, ctx: TickContext) -> None:
        """Prepare for a run; called once before the first tick.

        Args:
            ctx: The first tick's context.
        """

    def rate(self, ctx: TickContext) -> float:
        """The aux rate this strategy wants at this tick.

        Args:
            ctx: The tick's context (pose, Jacobian, leg lengths, workspace ratios).

        Returns:
            The desired aux rate [m/s or rad/s].
        """
        raise NotImplementedError

    def observe(self, ctx: TickContext, applied_rate: float) -> None:
        """Learn the rate the QP applied, for the anti-windup of integrating strategies.

        Args:
            ctx: The tick's context.
            applied_rate: The aux rate applied [m/s or rad/s].
        """

    @property
    def error(self) -> float | None:
        """The strategy's own error signal (Eq. 3 or Eq. 7) when it has one, else ``None``."""
        return None


class PDIntegrator:
    """``F = K_d e' + K_p e`` (Eq. 4 / Eq. 8) integrated as ``rate += F / M dt``.

    ``K_d = 2 sqrt(K_p M)`` (critically damped); ``e'`` by backward finite difference as in the
    paper. The integrated rate is reset to the rate actually applied, so limits cause no windup.
    """

    def __init__(self, kp: float, mass: float):
        if not (kp > 0 and mass > 0):
            raise ValueError(f"K_p and M must be positive, got {kp}, {mass}")
        self.kp = kp
        self.kd = 2.0 * math.sqrt(kp * mass)
        self.mass = mass
        self.reset()

    def reset(self, e0: float | None = None) -> None:
        """Start again: no previous error, and a zero rate.

        Args:
            e0: The error to difference the first one against (``None``: the first's rate of change is 0).
        """
        self.e_prev = e0
        self.v = 0.0

    def update(self, e: float, dt: float) -> float:
        """Integrate one tick.

        Args:
            e: The error signal now.
            dt: The tick [s].

        Returns:
            The integrated rate.
        """
        de = 0.0 if self.e_prev is None else (e - self.e_prev) / dt
        self.e_prev = e
        self.v += (self.kd * de + self.kp * e) / self.mass * dt
        return self.v


class PDStrategy(Strategy):
    """A strategy that drives an error signal to zero through :class:`PDIntegrator` (Eqs. 4, 8).

    Subclasses give ``kp`` and :meth:`error_signal`; the mass is the context's.
    """

    kp = 1.0

    def reset(self, ctx: TickContext) -> None:
        """Start the PD integrator from the context's aux rate (see :meth:`Strategy.reset`)."""
        self.pd = PDIntegrator(self.kp, ctx.mass)
        self.pd.v = ctx.aux_rate
        self._e = 0.0

    def error_signal(self, ctx: TickContext) -> float:
        """The error signal the strategy drives to zero (Eq. 3 or Eq. 7).

        Args:
            ctx: The tick's context.

        Returns:
            The error signal.
        """
        raise NotImplementedError

    def rate(self, ctx: TickContext) -> float:
        """The PD integrator's rate on :meth:`error_signal` (see :meth:`Strategy.rate`)."""
        self._e = self.error_signal(ctx)
        return self.pd.update(self._e, ctx.dt)

    def observe(self, ctx: TickContext, applied_rate: float) -> None:
        """Reset the integrated rate to the one applied: no windup (see :meth:`Strategy.observe`)."""
        self.pd.v = applied_rate

    @property
    def error(self) -> float:
        return self._e
