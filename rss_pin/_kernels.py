"""The per-tick hot paths, compiled: IK, the inverse Jacobian, FK Newton, the exact workspace
intervals, the controller's tick context, exact step and QP fill, and the simulator loop's (the
emulated lab's platforms, sensors and contact; the loop's reading, the bodies' steps).

Why compiled: each of these is a few hundred flops on 6x3 arrays. In NumPy the per-call overhead
of ~25 small array operations (~1 us each) dominates; compiled, a call takes ~1-3 us, which is
what a 1 kHz control tick with a QP inside can afford. The kernels are C++17 in
``rss_pin/_core`` (one file a domain: ``linalg``, ``platform``, ``allocation``, ``simulator``,
``hardware``, ``zerog``), bound by nanobind into :mod:`rss_pin._native` and built with the package:
nothing is compiled when rss_pin runs. This module re-exports them with the two helpers that build
their arrays in Python.

The loop's kernels update flat state arrays in place (their layouts, ``X_*``, ``U_*``, ``C_*``,
``K_*``, ``M_*``, ``A_*``, are named once, in ``rss_pin/_core/layout.hpp``, and exported here).
Arrays are float64 and C-contiguous: an input of another dtype or layout is converted, an array a
kernel writes into must already be one (else TypeError: a converted copy would drop the writes).
The public, documented functions live in :mod:`rss_pin.platform.kinematics` and
:mod:`rss_pin.platform.workspace`; this module holds plain-array kernels only. Status codes: 0 ok,
1 pose infeasible, 2 singular, 3 not converged.
"""

from __future__ import annotations

import math

import numpy as np

from . import _native
from ._native import *  # noqa: F403 (every kernel and layout constant)

__all__ = [name for name in dir(_native) if not name.startswith("_")] + ["pack_geometry", "grown"]


def pack_geometry(P, margin, speed_margin, dt) -> np.ndarray:
    """The platform's constants as one flat array, each at its offset of ``rss_pin/_core/layout.hpp``'s ``G``.

    Args:
        P: The platform (:class:`rss_pin.platform.model.Platform`).
        margin: The legs' stroke margin [m].
        speed_margin: The fraction of each speed limit the controller may use.
        dt: The controller's tick [s].

    Returns:
        The flat float64 array (``GEO_SIZE`` values).
    """
    M = P.carriage_placement
    geo = np.zeros(_native.GEO_SIZE)
    parts = ((_native.GEO_AXIS_LOCAL, P.aux.axis_local), (_native.GEO_AXIS, P.aux.axis), (_native.GEO_MROT, M.rotation),
             (_native.GEO_MTRANS, M.translation), (_native.GEO_BASE, P.base_anchors), (_native.GEO_TOP, P.top_anchors),
             (_native.GEO_NU, P.universal_axes), (_native.GEO_NS, P.spherical_axes), (_native.GEO_LMIN, P.length_min),
             (_native.GEO_LMAX, P.length_max), (_native.GEO_NEUTRAL_P, P.neutral_position),
             (_native.GEO_NEUTRAL_R, P.neutral_rotation), (_native.GEO_VLEG, P.leg_velocity))
    for at, x in parts:
        v = np.ravel(np.asarray(x, float))
        geo[at:at + v.size] = v
    sc = geo[_native.GEO_SC:]
    for at, x in ((_native.GEO_REVOLUTE, float(P.aux.kind == "revolute")),
                  (_native.GEO_COS_U, math.cos(P.universal_cone)), (_native.GEO_COS_S, math.cos(P.spherical_cone)),
                  (_native.GEO_CONE_U, P.universal_cone), (_native.GEO_CONE_S, P.spherical_cone),
                  (_native.GEO_AUX_LO, P.aux.lower), (_native.GEO_AUX_HI, P.aux.upper), (_native.GEO_MARGIN, margin),
                  (_native.GEO_SPEED_MARGIN, speed_margin), (_native.GEO_VAUX, P.aux.velocity), (_native.GEO_DT, dt),
                  (_native.GEO_YAW_LIMIT, P.yaw_limit)):
        sc[at] = x
    return geo


def grown(B, head: int, width: int) -> np.ndarray:
    """A history array ``[header (head), count at 0, times (cap), rows (cap x width)]``, full,
    copied into one of twice the capacity (:func:`cmd_push`'s and :func:`axes_push`'s)."""
    cap = (B.size - head) // (1 + width)
    n = int(B[0])
    new = np.zeros(head + 2 * (1 + width) * cap)
    new[:head + n] = B[:head + n]
    new[head + 2 * cap:head + 2 * cap + width * n] = B[head + cap:head + cap + width * n]
    return new
