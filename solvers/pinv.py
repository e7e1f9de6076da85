r"""``pinv``: Eq. 2, the (weighted) Moore-Penrose inverse over all seven columns.

The minimum-norm rates ``min a'^2 w_aux + |l'|^2`` subject to ``J7 [a'; l'] = t`` (``J7`` the 6x7
payload Jacobian, :func:`rss_pin.platform.kinematics.payload_jacobian`). Premultiplying the constraint by
the invertible ``J^{-1} T^T`` changes neither its solution set nor the minimiser, and turns it into
``l' = u - a' w``; the minimiser is then in closed form,

.. math:: a' = \frac{w^\top u}{w_{aux} + w^\top w},

equal to ``(W^{-1} J7^T (J7 W^{-1} J7^T)^{-1} t)_0`` (``w_aux = 1``: the plain pseudo-inverse; the
tests hold the two equal). A hard split, as in the system's first validation.
"""

from __future__ import annotations

from .base import Strategy, TickContext


class Pinv(Strategy):
    name = "pinv"
    hard = True

    def __init__(self, aux_weight: float = 1.0):
        if not aux_weight > 0:
            raise ValueError(f"aux_weight must be positive, got {aux_weight}")
        self.aux_weight = aux_weight

    def rate(self, ctx: TickContext) -> float:
        w, u = ctx.aux_share, ctx.twist_share
        return float(w @ u) / (self.aux_weight + float(w @ w))
