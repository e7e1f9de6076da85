r"""Leg loads: each actuator's axial force from the wrench the legs hold the top plate with.

The legs of a UPS hexapod are two-force members when their own mass is left out: leg ``i`` pushes
the plate along its unit direction :math:`n_i` (base to plate) with a force :math:`f_i`, positive
in compression. By virtual work their wrench on the plate, ``[f; tau]`` in {C} axes about the
origin of {P}, is the transpose of the inverse Jacobian (:func:`~.kinematics.inverse_jacobian`)
applied to the forces:

.. math:: W_{legs} = J^{-\top} f, \qquad f = J^{-\top\,-1} W_{legs} .

The plate's own Newton-Euler equations give that wrench from what acts on it
(:class:`LegLoads`): the plate assembly (the URDF's plate, sensor and mount links) needs
:math:`\mathrm{RNEA}_P(v, a, g)` to move, and the hardware on the sensor pushes on it with the
wrench ``F_S`` the sensor reads (its gravity, its inertia and the contact, tare removed), so

.. math:: W_{legs} = \mathrm{RNEA}_P(v, a, g) - X_{SP}^\top F_S .

The legs' own weight and inertia go to the base joints and are not in ``f``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .. import _kernels as _k
from ..errors import SingularPoseError
from ..spatial import as_finite, as_rotation
from .model import Platform

GRAVITY = np.array([0.0, 0.0, -9.81])


def plate_joint(platform: Platform) -> int:
    """The Pinocchio joint of the top plate's free flyer.

    Args:
        platform: The platform.

    Returns:
        The joint's id.

    Raises:
        ValueError: No joint has the plate's velocity index (a model not built by rss_pin).
    """
    model = platform.model
    for j in range(1, model.njoints):
        if model.joints[j].idx_v == platform.plate_v_index:
            return j
    raise ValueError(f"{platform.name}: no joint at velocity index {platform.plate_v_index}")


def plate_inertia(platform: Platform) -> pin.Inertia:
    """The plate assembly's inertia, expressed at the origin of {P} in {P} axes.

    Args:
        platform: The platform.

    Returns:
        The ``pin.Inertia`` of every link the URDF fixes to the plate (plate, sensor, mount).
    """
    return platform.model.inertias[plate_joint(platform)].copy()


def leg_forces(platform: Platform, p, R, wrench) -> np.ndarray:
    """Each leg's axial force that holds the plate with a given wrench.

    Args:
        platform: The platform.
        p: Position of {P} in {C} [m], (3,).
        R: Rotation of {P} in {C}, (3, 3).
        wrench: The legs' wrench on the plate ``[f; tau]`` [N, N m], {C} axes, about the origin
            of {P}, (6,).

    Returns:
        ``(6,)`` leg forces [N], positive in compression.

    Raises:
        SingularPoseError: The pose is singular: the legs cannot hold a general wrench there.
        ValueError: An input is not finite, of the wrong shape, or ``R`` is not a rotation.
    """
    p = as_finite(p, "p", (3,))
    R = as_rotation(R, "R")
    W = as_finite(wrench, "wrench", (6,))
    J = _k.inverse_jacobian(p, R, platform.base_anchors, platform.top_anchors)[0]
    s = np.linalg.svd(J, compute_uv=False)
    if not s[-1] > 1e-12 * s[0]:
        raise SingularPoseError(np.inf if s[-1] == 0 else float(s[0] / s[-1]))
    return np.linalg.solve(J.T, W)


class LegLoads:
    """Leg forces of one platform from its plate's motion and its sensor's reading.

    Args:
        platform: The platform.
        gravity: Gravity in {0} [m/s^2], (3,).
    """

    def __init__(self, platform: Platform, gravity=GRAVITY):
        self.platform = platform
        self.pi = np.ascontiguousarray(plate_inertia(platform).toDynamicParameters())
        self.X_SP = np.ascontiguousarray(platform.sensor_placement.inverse().action)
        self.g = as_finite(gravity, "gravity", (3,)).copy()

    def plate_wrench(self, R_0P, v, a, F_S) -> np.ndarray:
        """The legs' wrench on the plate, in {P} axes about its origin.

        Args:
            R_0P: Rotation of {P} in {0}, (3, 3).
            v: Body twist of {P} ``[v; w]`` in {P} axes [m/s, rad/s], (6,).
            a: Its spatial acceleration ``dv/dt`` [m/s^2, rad/s^2], (6,).
            F_S: The wrench the hardware puts on the sensor, in {S}, about its origin, its tare
                removed [N, N m], (6,).

        Returns:
            ``(6,)`` ``[f; tau]``.
        """
        move = _k.body_wrench(self.pi, np.asarray(R_0P, float), np.asarray(v, float), np.asarray(a, float), self.g)
        return move - self.X_SP.T @ np.asarray(F_S, float)

    def forces(self, p, R, R_0P, v, a, F_S) -> np.ndarray:
        """Each leg's axial force.

        Args:
            p: Position of {P} in {C} [m], (3,).
            R: Rotation of {P} in {C}, (3, 3).
            R_0P: Rotation of {P} in {0}, (3, 3).
            v: Body twist of {P} in {P} axes, (6,).
            a: Its spatial acceleration, (6,).
            F_S: The sensor's reading, tare removed, in {S} (see :meth:`plate_wrench`), (6,).

        Returns:
            ``(6,)`` leg forces [N], positive in compression.

        Raises:
            SingularPoseError: The pose is singular.
            ValueError: An input is not finite or of the wrong shape.
        """
        R = as_rotation(R, "R")
        Wp = self.plate_wrench(as_rotation(R_0P, "R_0P"), as_finite(v, "v", (6,)), as_finite(a, "a", (6,)),
                               as_finite(F_S, "F_S", (6,)))
        return leg_forces(self.platform, p, R, np.concatenate([R @ Wp[:3], R @ Wp[3:]]))


def peak(forces, effort) -> tuple[float, int, int]:
    """The largest leg force in magnitude over a run, and where it is.

    Args:
        forces: ``(N, 6)`` leg forces [N].
        effort: ``(6,)`` the legs' force limits [N].

    Returns:
        ``(peak, first tick over effort or -1, leg of that tick or -1)``.
    """
    f = np.abs(np.asarray(forces, float))
    if not f.size:
        return 0.0, -1, -1
    over = np.argwhere(f > np.asarray(effort, float))
    return float(np.nanmax(f)), (int(over[0, 0]) if over.size else -1), (int(over[0, 1]) if over.size else -1)


__all__ = ["GRAVITY", "LegLoads", "leg_forces", "peak", "plate_inertia", "plate_joint"]
