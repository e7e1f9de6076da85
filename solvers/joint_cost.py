r"""``joint-cost``: Section II-B, the joint-based cost function method.

.. math:: C = \sum_{i=1}^{7} \alpha_i (q_i - q_{0,i})^2 ,\qquad
          e = \frac{\partial C}{\partial x} = \sum_{legs} 2(l_i - l_{0,i})\frac{\partial l_i}{\partial x}
              - 2\alpha_{aux}(a - a_0)

(Eq. 7: ``dq_aux/dx = -1``, the hexapod moving opposite to the aux to hold the payload), with
``alpha = 1`` for the legs and ``alpha_aux = 0.30``; ``x`` is the aux-aligned hexapod coordinate
(yaw for the rotary) and ``dl_i/dx`` a column of the inverse Jacobian. Eq. 8:
``F_aux = K_d e' + K_p e``, ``K_p = 200``, ``K_d = 2 sqrt(K_p M)``, integrated to the aux rate.
"""

from __future__ import annotations

from rss_pin.platform.kinematics import leg_lengths

from .base import PDStrategy, TickContext


class JointCost(PDStrategy):
    name = "joint-cost"

    def __init__(self, kp: float = 200.0, alpha_aux: float = 0.30, alpha_legs: float = 1.0):
        self.kp = kp
        self.alpha_aux = alpha_aux
        self.alpha_legs = alpha_legs

    def reset(self, ctx: TickContext) -> None:
        P = ctx.platform
        self.l0 = leg_lengths(P, P.neutral_position, P.neutral_rotation)
        super().reset(ctx)

    def gradient(self, ctx: TickContext) -> float:
        """The gradient of the joint cost along the aux axis (Eq. 7), the error signal it drives to zero.

        Args:
            ctx: The tick's context.

        Returns:
            ``2 alpha_legs (l - l0) . dl/daux - 2 alpha_aux aux``.
        """
        dl = ctx.J_inv[:, ctx.aux_column]
        return float(2.0 * self.alpha_legs * ((ctx.lengths - self.l0) @ dl) - 2.0 * self.alpha_aux * ctx.aux)

    error_signal = gradient
