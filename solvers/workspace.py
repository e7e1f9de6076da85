r"""``workspace`` and ``workspace-approx``: Section II-A, the Cartesian workspace method.

Error (Eq. 3) ``e = ws_plat - ws_aux`` (the signed ratios of :mod:`rss_pin.solvers.base`), control
force (Eq. 4) ``F_aux = K_d e' + K_p e`` with ``K_p = 1000`` and ``K_d = 2 sqrt(K_p M)``, integrated
to the aux rate (:class:`~rss_pin.solvers.base.PDIntegrator`). ``M`` is the simulated spacecraft's
mass (slide) or its inertia about the turntable axis (rotary).

``ws_plat`` comes from the exact interval of the hexapod coordinate at the current pose
(``workspace``, the default) or from the paper's Eq. 5 with ``plat_max = +-[0.45, 0.45, 0.30] m``
(``workspace-approx``); both are re-sized every tick as the pose changes.
"""

from __future__ import annotations

from rss_pin.platform.workspace import spherical_interval

from .base import PDStrategy, TickContext


class Workspace(PDStrategy):
    name = "workspace"

    def __init__(self, kp: float = 1000.0):
        self.kp = kp

    def ws_plat(self, ctx: TickContext) -> float:
        return ctx.ws_plat

    def error_signal(self, ctx: TickContext) -> float:
        return self.ws_plat(ctx) - ctx.ws_aux  # Eq. 3


class WorkspaceApprox(Workspace):
    """Eq. 5 instead of the exact interval (the paper's proof of concept)."""

    name = "workspace-approx"

    def ws_plat(self, ctx: TickContext) -> float:
        P = ctx.platform
        off = P.offset_from_pose(ctx.p, ctx.R)
        _, bound = spherical_interval(P, off)
        h = ctx.h
        if bound <= 1e-12:  # outside Eq. 5's box: the approximation says "at the edge"
            return 1.0 if h > 0 else -1.0 if h < 0 else 0.0
        return max(-1.0, min(1.0, h / bound))
