r"""Exact workspace of the aux-aligned hexapod coordinate, the paper's Eq. 5, and maps.

For the current pose of {P} in {C}, :func:`aux_interval` returns the exact interval of the hexapod
coordinate aligned with the aux axis -- ``x`` for the slide (a translation of {P} along the
carriage x axis), ``yaw`` for the rotary (a rotation of {P} about the carriage z axis through its
origin) -- over which every leg stays within its stroke and every joint within its cone, all
other pose coordinates held. Every constraint is written :math:`g(s) \ge 0` and solved in closed
form:

* along a line, :math:`\lVert d_i(s)\rVert^2` and the cone function
  :math:`(d_i \cdot n)^2 - \cos^2\theta\,\lVert d_i\rVert^2` are quadratics in ``s``;
* along yaw, :math:`\lVert d_i(\psi)\rVert^2 = A + B\cos\psi + C\sin\psi` (two roots by
  ``acos``), and the cone function is a trigonometric polynomial of degree 2, a quartic in
  :math:`t = \tan(\psi/2)`, solved by Ferrari's method (each root polished by Newton) -- only for
  cones that a Lipschitz bound on the cone angle cannot rule out inside the stroke-limited window.

The plate's yaw limit (a stand-in for leg interference) bounds the yaw interval too. The interval
is returned in the offset convention of the CLI (``x`` offset from neutral [m], or ``yaw``
[rad]), with the name of the limit met at each end.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .. import _kernels as _k
from ..spatial import as_finite, rpy_to_matrix
from .kinematics import check_pose, reachable_batch
from .model import Platform

#: The paper's reduced platform volume for Eq. 5: +-[0.45, 0.45, 0.30] m.
PLAT_MAX = (0.45, 0.45, 0.30)
#: Yaw half-range used by the rotary analogue of Eq. 5 [rad] (not in the paper; see eq5_interval).
YAW_MAX = math.radians(30.0)

_KINDS = ("max length", "min length", "universal cone", "spherical cone")


class Interval(NamedTuple):
    """``[lo, hi]`` of the coordinate and the limit met at each end (e.g. ``"leg 3 max length"``)."""

    lo: float
    hi: float
    lo_limit: str
    hi_limit: str


def _name(k: int) -> str:
    if k == 24:
        return "plate yaw limit"
    return f"leg {k % 6 + 1} {_KINDS[k // 6]}" if k >= 0 else "half turn"


def _finish(platform: Platform, p, R, out, x0: float) -> Interval:
    lo, klo, hi, khi, status = out
    if status:
        check_pose(platform, p, R)  # raises, naming the leg and the excess
    return Interval(x0 + lo, x0 + hi, _name(klo), _name(khi))


def _args(platform: Platform, p, R):
    return (p, R, platform.base_anchors, platform.top_anchors, platform.aux.axis_local,
            platform.universal_axes, platform.spherical_axes, platform.length_min,
            platform.length_max, math.cos(platform.universal_cone), math.cos(platform.spherical_cone))


def _yaw_args(platform: Platform, p, R):
    return _args(platform, p, R) + (platform.yaw_limit, platform.neutral_rotation)


def x_interval(platform: Platform, p, R) -> Interval:
    """The exact interval of the x offset of {P} along the aux axis, in {C}, at a pose.

    Args:
        platform: The platform.
        p: Position of {P} in {C} (3,) [m].
        R: Rotation of {P} in {C} (3, 3).

    Returns:
        The interval [m] and the limit met at each end.

    Raises:
        UnreachablePoseError: The pose itself is not reachable (the leg and the excess named).
        NonFiniteInputError: ``p`` or ``R`` is not finite.
    """
    p = as_finite(p, "p", (3,))
    R = as_finite(R, "R", (3, 3))
    x0 = float((p - platform.neutral_position) @ platform.aux.axis_local)
    if abs(_k.plate_yaw(R, platform.neutral_rotation)) > platform.yaw_limit:
        check_pose(platform, p, R)  # raises: the plate's yaw is past its limit, for any x
    return _finish(platform, p, R, _k.x_interval(*_args(platform, p, R)), x0)


def yaw_interval(platform: Platform, p, R) -> Interval:
    """The exact interval of the yaw of {P} about the aux axis, in {C}, at a pose.

    The yaw coordinate is the one of ``R = Rz(yaw) Ry(pitch) Rx(roll)``: rotating {P} about the
    carriage z axis through its own origin, position held.

    Args:
        platform: The platform.
        p: Position of {P} in {C} (3,) [m].
        R: Rotation of {P} in {C} (3, 3).

    Returns:
        The interval [rad], within a half turn of the current yaw, and the limit met at each end.

    Raises:
        UnreachablePoseError: As :func:`x_interval`.
        NonFiniteInputError: As :func:`x_interval`.
    """
    p = as_finite(p, "p", (3,))
    R = as_finite(R, "R", (3, 3))
    yaw0 = _k.plate_yaw(R, platform.neutral_rotation)
    return _finish(platform, p, R, _k.yaw_interval(*_yaw_args(platform, p, R)), yaw0)


def aux_interval(platform: Platform, p, R) -> Interval:
    """The exact interval along the aux axis: :func:`x_interval` or :func:`yaw_interval` by its kind.

    Args:
        platform: The platform.
        p: Position of {P} in {C} (3,) [m].
        R: Rotation of {P} in {C} (3, 3).

    Returns:
        The interval [m or rad] and the limit met at each end.

    Raises:
        UnreachablePoseError: The pose itself is not reachable (the leg and the excess named).
        NonFiniteInputError: ``p`` or ``R`` is not finite.
    """
    return x_interval(platform, p, R) if platform.aux.kind == "prismatic" else yaw_interval(platform, p, R)


def spherical_interval(platform: Platform, offset, plat_max=PLAT_MAX, yaw_max: float = YAW_MAX) -> tuple[float, float]:
    r"""The paper's Eq. 5 approximation of the interval, from the pose offset.

    .. math:: x_{bound} = x_{max} \cos\!\big(\tfrac{\pi}{2}\tfrac{y}{y_{max}}\big)
              \cos\!\big(\tfrac{\pi}{2}\tfrac{z}{z_{max}}\big)

    with ``plat_max = +-[0.45, 0.45, 0.30] m``, ignoring orientation. For the rotary platform the
    paper gives no formula; the analogue used here is
    ``yaw_bound = yaw_max cos(pi/2 x/x_max) cos(pi/2 y/y_max) cos(pi/2 z/z_max)``.

    Args:
        platform: The platform (its aux axis's kind picks the formula).
        offset: ``[x, y, z, roll, pitch, yaw]`` from neutral [m, rad].
        plat_max: The box's half extents ``[x_max, y_max, z_max]`` [m].
        yaw_max: The rotary analogue's largest yaw [rad].

    Returns:
        ``(-bound, bound)``; ``(0, 0)`` outside the box.

    Raises:
        NonFiniteInputError: ``offset`` is not six finite numbers.
    """
    o = as_finite(offset, "offset", (6,))
    xm, ym, zm = plat_max

    def c(v, vmax):
        return math.cos(0.5 * math.pi * v / vmax) if abs(v) < vmax else 0.0

    if platform.aux.kind == "prismatic":
        bound = xm * c(o[1], ym) * c(o[2], zm)
    else:
        bound = yaw_max * c(o[0], xm) * c(o[1], ym) * c(o[2], zm)
    return -bound, bound



def eq5_interval(platform: Platform, offset, plat_max=PLAT_MAX, yaw_max: float = YAW_MAX) -> tuple[float, float]:
    """Deprecated: :func:`spherical_interval` (the name said the paper's equation, not what it returns).

    Args:
        platform: The platform.
        offset: The pose offset.
        plat_max: The box's half extents [m].
        yaw_max: The yaw bound [rad].

    Returns:
        :func:`spherical_interval`'s ``(lower, upper)``.
    """
    import warnings

    warnings.warn("eq5_interval is spherical_interval now; the old name goes in the next release",
                  DeprecationWarning, stacklevel=2)
    return spherical_interval(platform, offset, plat_max, yaw_max)


def bisection_interval(platform: Platform, p, R, tol: float = 1e-12, span: float | None = None) -> tuple[float, float]:
    """A brute-force reference for :func:`aux_interval`: march out, then bisect the feasibility edge.

    Slow on purpose; the tests and the benchmark's baseline use it.

    Args:
        platform: The platform.
        p: Position of {P} in {C} (3,) [m].
        R: Rotation of {P} in {C} (3, 3).
        tol: The bisection's tolerance [m or rad].
        span: How far to march each way (default 2 m, or a half turn).

    Returns:
        ``(lo, hi)`` [m or rad].
    """
    e = platform.aux.axis_local
    prismatic = platform.aux.kind == "prismatic"
    span = span if span is not None else (2.0 if prismatic else math.pi)

    def pose(s):
        if prismatic:
            return p + s * e, R
        return p, rpy_to_matrix(0.0, 0.0, s) @ R

    def ok(s):
        pp, RR = pose(s)
        return bool(reachable_batch(platform, pp[None], RR[None])[0])

    out = []
    for sign in (-1.0, 1.0):
        step, s = span / 256, 0.0
        while s + step <= span and ok(sign * (s + step)):
            s += step
        a, b = s, min(s + step, span)
        while b - a > tol:
            mid = 0.5 * (a + b)
            a, b = (mid, b) if ok(sign * mid) else (a, mid)
        out.append(sign * a)
    x0 = float((p - platform.neutral_position) @ e) if prismatic else _k.plate_yaw(R, platform.neutral_rotation)
    return x0 + out[0], x0 + out[1]


def workspace_map(platform: Platform, u, v, plane: str = "yz", offset=None) -> np.ndarray:
    """The exact interval over a grid of offsets in a plane.

    Args:
        platform: The platform.
        u: The first coordinate's values [m].
        v: The second coordinate's values [m].
        plane: The two offset coordinates varied: ``"yz"``, ``"xy"`` or ``"xz"``.
        offset: The other coordinates, ``[x, y, z, roll, pitch, yaw]`` (default: neutral).

    Returns:
        ``(len(v), len(u), 2)`` values ``[lo, hi]``, one a grid point; NaN where it is unreachable.

    Raises:
        NonFiniteInputError: ``offset`` is not six finite numbers.
    """
    base = np.zeros(6) if offset is None else as_finite(offset, "offset", (6,)).copy()
    idx = ["xyz".index(plane[0]), "xyz".index(plane[1])]
    out = np.full((len(v), len(u), 2), np.nan)
    for j, vv in enumerate(v):
        for i, uu in enumerate(u):
            o = base.copy()
            o[idx[0]], o[idx[1]] = uu, vv
            p, R = platform.pose_from_offset(o)
            try:
                iv = aux_interval(platform, p, R)
            except ValueError:
                continue
            out[j, i] = iv.lo, iv.hi
    return out


def box_reachable(platform: Platform, half_extents, R=None, center=None) -> bool:
    """Whether the whole axis-aligned box ``center +- half_extents`` is reachable at ``R``, exactly.

    At fixed orientation each leg's feasible positions are a spherical shell intersected with two
    convex cones (apex at the universal centre). The box lies inside a ball or a convex cone iff its
    8 corners do, and misses the inner ball iff its distance to the ball's centre is at least
    ``length_min``; so corners plus one clamp per leg decide it exactly.

    Args:
        platform: The platform.
        half_extents: The box's half extents (3,) [m].
        R: The orientation (default: neutral).
        center: The box's centre in {C} (default: the neutral position) [m].

    Returns:
        Whether every point of the box is reachable.

    Raises:
        NonFiniteInputError: An input is not finite.
    """
    h = as_finite(half_extents, "half_extents", (3,))
    R = platform.neutral_rotation if R is None else as_finite(R, "R", (3, 3))
    c = platform.neutral_position if center is None else as_finite(center, "center", (3,))
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    corners = c + signs * h
    if not reachable_batch(platform, corners, np.broadcast_to(R, (8, 3, 3))).all():
        return False
    # the box point nearest to each leg's inner-ball centre a_i - R b_i
    centres = platform.base_anchors - platform.top_anchors @ R.T
    nearest = np.clip(centres, c - h, c + h)
    return bool((np.linalg.norm(nearest - centres, axis=1) >= platform.length_min).all())


def largest_box_scale(platform: Platform, shape=PLAT_MAX, tol: float = 1e-6) -> float:
    """The largest scale of a box about neutral that is reachable (bisection on :func:`box_reachable`).

    Args:
        platform: The platform.
        shape: The box's half extents at scale 1 [m].
        tol: The bisection's tolerance.

    Returns:
        The largest ``s`` with the box ``+- s * shape`` reachable.
    """
    lo, hi = 0.0, 1.0
    while box_reachable(platform, np.multiply(hi, shape)):
        lo, hi = hi, 2 * hi
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if box_reachable(platform, np.multiply(mid, shape)) else (lo, mid)
    return lo
