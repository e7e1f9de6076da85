r"""``barrier-cost``: a cost that rises steeply as any actuator nears its limit (the paper's II-C).

Each actuator's position is normalised to ``rho = 2 (q - q_lo)/(q_hi - q_lo) - 1`` in (-1, 1), and

.. math:: C = \sum_{legs} \phi(\rho_i) + \alpha_{aux}\,\phi(\rho_{aux}),\qquad
          \phi(\rho) = \rho^2 + \kappa\Big(\frac{1}{1-\rho^2} - 1\Big),

a parabola about mid-stroke that turns into a barrier at either end. Unlike Eq. 6 it is centred on
the middle of each stroke (not the neutral length) and it is steep where it matters, so a leg near
its limit dominates the sum and the aux moves to relieve it: under y motion the aux repositions
the hexapod where its legs have the most reach left; under z motion the legs' costs are balanced
with the hexapod centred above the carriage.

The aux follows a Newton flow along the redundancy (payload held, hexapod coordinate ``h`` moving
by ``-da``): with ``g = dC/da`` and its Gauss-Newton curvature ``k``, the rate is ``-g / (tau k)``,
i.e. the aux closes the distance to the minimum of ``C`` with time constant ``tau``, in any units.
"""

from __future__ import annotations

import numpy as np

from .base import Strategy, TickContext

_RHO_MAX = 1.0 - 1e-9


def _phi_derivatives(rho, kappa):
    rho = np.clip(rho, -_RHO_MAX, _RHO_MAX)
    s = 1.0 - rho * rho
    d1 = 2.0 * rho + kappa * 2.0 * rho / (s * s)
    d2 = 2.0 + kappa * (2.0 + 6.0 * rho * rho) / (s * s * s)
    return d1, d2


class BarrierCost(Strategy):
    name = "barrier-cost"

    def __init__(self, kappa: float = 0.05, alpha_aux: float = 0.05, tau: float = 0.5):
        if not (kappa > 0 and alpha_aux >= 0 and tau > 0):
            raise ValueError("kappa and tau must be positive, alpha_aux non-negative")
        self.kappa, self.alpha_aux, self.tau = kappa, alpha_aux, tau
        self._step = 0.0

    def reset(self, ctx: TickContext) -> None:
        P = ctx.platform
        self.l_mid = 0.5 * (P.length_min + P.length_max)
        self.l_scale = 2.0 / (P.length_max - P.length_min)
        self.a_mid = 0.5 * (P.aux.lower + P.aux.upper)
        self.a_scale = 2.0 / (P.aux.upper - P.aux.lower)

    def rate(self, ctx: TickContext) -> float:
        dl_dh = ctx.J_inv[:, ctx.aux_column] * self.l_scale  # d rho_i / dh
        d1, d2 = _phi_derivatives((ctx.lengths - self.l_mid) * self.l_scale, self.kappa)
        a1, a2 = _phi_derivatives(np.array([(ctx.aux - self.a_mid) * self.a_scale]), self.kappa)
        # moving the aux by +da moves h by -da
        g = -float(d1 @ dl_dh) + self.alpha_aux * float(a1[0]) * self.a_scale
        k = float(d2 @ (dl_dh * dl_dh)) + self.alpha_aux * float(a2[0]) * self.a_scale ** 2
        self._step = -g / k
        return self._step / self.tau

    @property
    def error(self) -> float:
        """The Newton step to the cost's minimum along the redundancy [m or rad]."""
        return self._step
