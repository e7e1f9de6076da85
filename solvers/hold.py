"""``hold``: the aux held where it stands, the hexapod alone moving the payload.

A hard split for short, slow motions near contact (the calibration touch): each axis's servo is
its own, so an aux that re-centres the hexapod against the legs moves the reached plate by the
difference of their responses -- a press that should stand still would slide along the face.
Not one of :data:`~rss_pin.solvers.STRATEGIES`: a run of any length needs the aux.
"""

from __future__ import annotations

from .base import Strategy, TickContext


class Hold(Strategy):
    name = "hold"
    hard = True

    def rate(self, ctx: TickContext) -> float:
        """The aux rate: none.

        Args:
            ctx: The tick's context.

        Returns:
            0.0.
        """
        return 0.0
