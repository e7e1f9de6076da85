"""``equal``: prior work -- motion along the aux axis split equally between aux and hexapod.

A hard split: the aux takes half of the commanded payload velocity along its axis (m/s along the
track, rad/s about the turntable axis), the hexapod the rest, whatever its limits; the run
saturates when the hexapod's half runs out of stroke.
"""

from __future__ import annotations

from .base import Strategy, TickContext


class Equal(Strategy):
    name = "equal"
    hard = True

    def rate(self, ctx: TickContext) -> float:
        a = ctx.platform.aux.axis
        part = ctx.twist[:3] if ctx.platform.aux.kind == "prismatic" else ctx.twist[3:]
        return 0.5 * float(part @ a)
