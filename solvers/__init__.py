"""Allocation strategies, installed as ``rss_pin.solvers``: how each commanded payload twist is
split between the aux axis and the hexapod. Each strategy proposes an aux rate; the one QP of
:mod:`rss_pin.solvers.qp` turns it into aux and leg rates within every limit.

===================== ==================================================================
``equal``             prior work: half the aux-axis motion to the aux (hard split)
``pinv``              Eq. 2, the (weighted) pseudo-inverse over all seven columns (hard)
``workspace``         Sec. II-A, Eqs. 3-4, exact workspace interval
``workspace-approx``    Sec. II-A with the paper's Eq. 5 approximation
``joint-cost``        Sec. II-B, Eqs. 6-8
``barrier-cost``      new: mid-stroke parabola + barrier, Newton flow along the redundancy
===================== ==================================================================
"""

from __future__ import annotations

from rss_pin.errors import ChoiceError

from .barrier_cost import BarrierCost
from .base import PDIntegrator, PDStrategy, Strategy, TickContext
from .equal import Equal
from .hold import Hold
from .joint_cost import JointCost
from .pinv import Pinv
from .qp import AllocationQP
from .workspace import Workspace, WorkspaceApprox

STRATEGIES = {cls.name: cls for cls in (Equal, Pinv, Workspace, WorkspaceApprox, JointCost, BarrierCost)}


def make_strategy(name: str, **params) -> Strategy:
    """A new strategy by name (see the table above).

    Args:
        name: The strategy's name, a key of :data:`STRATEGIES`.
        **params: Its parameters (``kp``, ``alpha_aux``, ...).

    Returns:
        The strategy.

    Raises:
        ChoiceError: The name is unknown (a ``ValueError``; the strategies listed).
    """
    try:
        cls = STRATEGIES[name]
    except (KeyError, TypeError):
        raise ChoiceError("strategy", name, STRATEGIES) from None
    return cls(**params)


__all__ = ["STRATEGIES", "AllocationQP", "BarrierCost", "Equal", "Hold", "JointCost", "PDIntegrator", "PDStrategy",
           "Pinv", "Strategy", "TickContext", "Workspace", "WorkspaceApprox", "make_strategy"]
