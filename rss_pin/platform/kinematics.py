r"""Closed-chain kinematics of a platform: leg lengths, closed configuration, FK, Jacobians.

Pose of {P} in {C}: position ``p`` [m] and rotation ``R``. Leg ``i`` runs from base anchor
:math:`a_i` (in {C}) to top anchor :math:`b_i` (in {P}):

.. math:: d_i = p + R b_i - a_i, \qquad l_i = \lVert d_i \rVert, \qquad n_i = d_i / l_i .

Twists are ordered ``[linear; angular]`` (Pinocchio's order): ``[v; w]`` with ``v`` the velocity
of the origin of {P} and ``w`` the angular velocity, both in {C} axes. Then

.. math:: \dot l_i = n_i^\top v + ((R b_i) \times n_i)^\top \omega ,

the rows of the inverse Jacobian :func:`inverse_jacobian`.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .. import _kernels as _k
from ..errors import ConvergenceError, SingularPoseError, UnreachablePoseError
from ..spatial import as_finite, as_rotation
from .model import Platform


def leg_vectors(platform: Platform, p, R) -> np.ndarray:
    """The six leg vectors :math:`d_i = p + R b_i - a_i`, in {C}.

    Args:
        platform: The platform.
        p: Position of {P} in {C} (3,) [m].
        R: Rotation of {P} in {C} (3, 3).

    Returns:
        ``(6, 3)`` leg vectors [m], base anchor to top anchor.
    """
    return p + platform.top_anchors @ R.T - platform.base_anchors


def cone_angles(platform: Platform, R, d) -> tuple[np.ndarray, np.ndarray]:
    """Each leg's angles from its universal cone axis and from its spherical axis.

    Args:
        platform: The platform.
        R: Rotation of {P} in {C} (3, 3).
        d: The leg vectors (:func:`leg_vectors`) (6, 3) [m].

    Returns:
        ``(universal, spherical)``, two (6,) arrays [rad], the first in {C}, the second in {P}.
    """
    u = d / np.sqrt((d * d).sum(axis=1))[:, None]
    cu = (u * platform.universal_axes).sum(axis=1)
    cs = ((u @ R) * platform.spherical_axes).sum(axis=1)
    return np.arccos(np.clip(cu, -1.0, 1.0)), np.arccos(np.clip(cs, -1.0, 1.0))


def check_pose(platform: Platform, p, R, tolerance: float = 0.0) -> None:
    """Check that a pose is within every stroke, cone and the plate's yaw limit.

    Args:
        platform: The platform.
        p: Position of {P} in {C} (3,) [m].
        R: Rotation of {P} in {C} (3, 3).
        tolerance: How far past a limit still passes [m or rad].

    Raises:
        UnreachablePoseError: The worst limit the pose passes by more than ``tolerance``, with the
            leg, the value and the limit.
        NonFiniteInputError: ``p`` or ``R`` is not finite (a NaN pose is never reachable).
        RotationError: ``R`` is not a rotation.
    """
    P = platform
    p = as_finite(p, "p", (3,))
    R = as_rotation(R, "R")
    excess, kind, leg, value = _k.worst_violation(
        p, R, P.base_anchors, P.top_anchors,
        P.universal_axes, P.spherical_axes, P.length_min, P.length_max,
        P.universal_cone, P.spherical_cone, P.yaw_limit, P.neutral_rotation)
    if excess <= tolerance:
        return
    _raise_violation(P, kind, leg, value)


def _raise_violation(P: Platform, kind: int, leg: int, value: float) -> None:
    """Raise the :class:`UnreachablePoseError` of the limit ``kind`` of :func:`rss_pin._kernels.worst_violation`."""
    if kind == 4:
        raise UnreachablePoseError("plate yaw", value, -P.yaw_limit, P.yaw_limit, "rad")
    name = f"leg {leg + 1}"
    if kind < 2:
        raise UnreachablePoseError(f"{name} length", value, P.length_min[leg], P.length_max[leg], "m")
    joint, limit = ("universal", P.universal_cone) if kind == 2 else ("spherical", P.spherical_cone)
    raise UnreachablePoseError(f"{name} {joint} cone angle", value, None, limit, "rad")


def leg_lengths(platform: Platform, p, R, check: bool = True) -> np.ndarray:
    """Inverse kinematics: the six leg lengths for a pose of {P} in {C}.

    Args:
        platform: The platform.
        p: Position of {P} in {C} (3,) [m].
        R: Rotation of {P} in {C} (3, 3).
        check: Check the input and every stroke and cone first (:func:`check_pose`).

    Returns:
        The six leg lengths (6,) [m].

    Raises:
        UnreachablePoseError: With ``check``, the pose passes a limit (the leg and the excess named).
        NonFiniteInputError: With ``check``, ``p`` or ``R`` is not finite.
        RotationError: With ``check``, ``R`` is not a rotation.
    """
    if check:
        p = as_finite(p, "p", (3,))
        R = as_rotation(R, "R")
        check_pose(platform, p, R)
    d = leg_vectors(platform, p, R)
    return np.sqrt((d * d).sum(axis=1))


def _batch_poses(positions, rotations):
    """The batch's positions ``(N, 3)`` and rotations ``(N, 3, 3)``, checked."""
    P = as_finite(positions, "positions", (-1, 3))
    return P, as_finite(rotations, "rotations", (P.shape[0], 3, 3))


def _batch_leg_vectors(platform: Platform, positions, rotations):
    P, Rs = _batch_poses(positions, rotations)
    # d[n, i, :] = P[n] + Rs[n] @ b_i - a_i, as one matmul over the batch
    d = np.matmul(platform.top_anchors, Rs.transpose(0, 2, 1))
    d += P[:, None, :] - platform.base_anchors
    return d, Rs


def leg_lengths_batch(platform: Platform, positions, rotations) -> np.ndarray:
    """Vectorised inverse kinematics, without limit checks (see :func:`reachable_batch`).

    Args:
        platform: The platform.
        positions: ``(N, 3)`` positions of {P} in {C} [m].
        rotations: ``(N, 3, 3)`` rotations of {P} in {C}.

    Returns:
        ``(N, 6)`` leg lengths [m].

    Raises:
        NonFiniteInputError: An input is not finite.
        ShapeError: The shapes do not match.
    """
    Ps, Rs = _batch_poses(positions, rotations)
    return _k.lengths_batch(Ps, Rs, platform.base_anchors, platform.top_anchors)  # (without the GIL)


def reachable_batch(platform: Platform, positions, rotations) -> np.ndarray:
    """Whether each pose is within every stroke, every cone and the plate's yaw limit.

    Args:
        platform: The platform.
        positions: ``(N, 3)`` positions of {P} in {C} [m].
        rotations: ``(N, 3, 3)`` rotations of {P} in {C}.

    Returns:
        ``(N,)`` booleans.

    Raises:
        NonFiniteInputError: An input is not finite.
        ShapeError: The shapes do not match.
    """
    d, Rs = _batch_leg_vectors(platform, positions, rotations)
    L = np.sqrt(np.einsum("nij,nij->ni", d, d))
    u = d / L[..., None]
    cu = np.einsum("nij,ij->ni", u, platform.universal_axes)
    cs = np.einsum("nij,njk,ik->ni", u, Rs, platform.spherical_axes)
    ok = ((L >= platform.length_min) & (L <= platform.length_max)
          & (cu >= math.cos(platform.universal_cone)) & (cs >= math.cos(platform.spherical_cone)))
    Rr = Rs @ platform.neutral_rotation.T
    yaw = np.arctan2(Rr[:, 1, 0], Rr[:, 0, 0])
    return ok.all(axis=1) & (np.abs(yaw) <= platform.yaw_limit)


def closed_configuration(platform: Platform, p, R, aux: float = 0.0, check: bool = True) -> np.ndarray:
    """The full Pinocchio configuration that closes all six loops, in closed form.

    Universal angles come from the leg direction in the universal joint's frame
    (``Rx(u1) Ry(u2) e_z = [sin u2, -sin u1 cos u2, cos u1 cos u2]``), the prismatic extension from
    the length, the spherical angles from ``Rx(s1) Ry(s2) Rz(s3) = R_leg^T R R_socket``, and the
    plate's free-flyer from its offset to the neutral placement.

    Args:
        platform: The platform.
        p: Position of {P} in {C} (3,) [m].
        R: Rotation of {P} in {C} (3, 3).
        aux: The aux axis's coordinate [m or rad].
        check: Check the pose's limits first (:func:`check_pose`).

    Returns:
        The configuration ``q`` (``model.nq``,).

    Raises:
        UnreachablePoseError: With ``check``, the pose passes a limit.
        NonFiniteInputError: ``p`` or ``R`` is not finite.
    """
    p = as_finite(p, "p", (3,))
    R = as_finite(R, "R", (3, 3))
    if check:
        check_pose(platform, p, R)
    model = platform.model
    q = pin.neutral(model)
    q[platform.aux.q_index] = aux
    d = leg_vectors(platform, p, R)
    lengths = np.sqrt((d * d).sum(axis=1))
    for i in range(6):
        Ru = platform.universal_rotations[i]
        w = Ru.T @ (d[i] / lengths[i])
        u2 = math.asin(max(-1.0, min(1.0, w[0])))
        u1 = math.atan2(-w[1], w[2])
        c1, s1, c2, s2 = math.cos(u1), math.sin(u1), math.cos(u2), math.sin(u2)
        R_leg = Ru @ np.array([[c2, 0.0, s2], [s1 * s2, c1, -s1 * c2], [-c1 * s2, s1, c1 * c2]])
        M = R_leg.T @ R @ platform.socket_rotations[i]
        b = math.asin(max(-1.0, min(1.0, M[0, 2])))
        a = math.atan2(-M[1, 2], M[2, 2])
        c = math.atan2(-M[0, 1], M[0, 0])
        q[platform.leg_q_index[i]] = (u1, u2, lengths[i] - platform.retracted_offset[i], a, b, c)
    neutral = pin.SE3(platform.neutral_rotation, platform.neutral_position)
    rel = neutral.actInv(pin.SE3(R, p))
    q[platform.plate_q_index:platform.plate_q_index + 7] = pin.SE3ToXYZQUAT(rel)
    return q


def loop_closure_residual(platform: Platform, q) -> float:
    """How far a configuration is from closing the six loops.

    Args:
        platform: The platform.
        q: A Pinocchio configuration (``model.nq``,).

    Returns:
        The largest norm over the six closures of ``log6(tip^-1 socket)``.
    """
    model = platform.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    worst = 0.0
    for cm in platform.constraint_models:
        M1 = data.oMi[cm.joint1_id] * cm.joint1_placement
        M2 = data.oMi[cm.joint2_id] * cm.joint2_placement
        worst = max(worst, float(np.linalg.norm(pin.log6(M1.actInv(M2)).vector)))
    return worst


def inverse_jacobian(platform: Platform, p, R) -> np.ndarray:
    """The analytic map from the plate's twist to the leg rates.

    Row ``i`` is ``[n_i; (R b_i) x n_i]``, with ``n_i`` the unit vector of leg ``i``.

    Args:
        platform: The platform.
        p: Position of {P} in {C} (3,) [m].
        R: Rotation of {P} in {C} (3, 3).

    Returns:
        The ``(6, 6)`` leg rates [m/s] per unit twist ``[v; w]`` of {P} in {C}.
    """
    return _k.inverse_jacobian(np.asarray(p, float), np.asarray(R, float),
                               platform.base_anchors, platform.top_anchors)[0]


def inverse_jacobian_pinocchio(platform: Platform, q) -> np.ndarray:
    r"""The inverse Jacobian from Pinocchio's constraint Jacobians, as an independent check.

    With the stacked 36 x 43 Jacobian :math:`J_c` of the six 6D closures, every admissible velocity
    satisfies :math:`J_c \dot q = 0`. Holding the aux joint still and prescribing the plate's
    free-flyer velocity :math:`\nu` (body frame), the leg joints follow from
    :math:`J_{c,legs} \dot q_{legs} = -J_{c,plate} \nu`; the prismatic rows are the leg rates. The
    body velocity is then re-expressed as the twist ``[v; w]`` in {C}.

    Args:
        platform: The platform.
        q: A closed configuration (:func:`closed_configuration`).

    Returns:
        The ``(6, 6)`` leg rates [m/s] per unit twist ``[v; w]`` of {P} in {C}.
    """
    model = platform.model
    data = model.createData()
    cdatas = pin.StdVec_RigidConstraintData()
    for cm in platform.constraint_models:
        cdatas.append(cm.createData())
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    for cm, cd in zip(platform.constraint_models, cdatas, strict=False):
        cm.calc(model, data, cd)
    Jc = pin.getConstraintsJacobian(model, data, platform.constraint_models, cdatas)
    legs = platform.leg_v_index.ravel()
    plate = np.arange(platform.plate_v_index, platform.plate_v_index + 6)
    X = np.linalg.solve(Jc[:, legs], -Jc[:, plate])  # (36, 6): leg joint rates per unit nu
    act = X.reshape(6, 6, 6)[:, 2, :]  # prismatic rows, in leg order
    # the free-flyer's body frame is {P}: nu = [R^T v; R^T w] with R the rotation of {P} in {C}
    R = (pin.SE3(platform.neutral_rotation, platform.neutral_position)
         * pin.XYZQUATToSE3(q[platform.plate_q_index:platform.plate_q_index + 7])).rotation
    T = np.zeros((6, 6))
    T[:3, :3] = R.T
    T[3:, 3:] = R.T
    return act @ T


def jacobian(platform: Platform, p, R) -> np.ndarray:
    """The forward Jacobian: the plate's twist per unit leg rate.

    Args:
        platform: The platform.
        p: Position of {P} in {C} (3,) [m].
        R: Rotation of {P} in {C} (3, 3).

    Returns:
        The ``(6, 6)`` twist ``[v; w]`` of {P} in {C} per unit leg rate.

    Raises:
        SingularPoseError: The inverse Jacobian's condition number is 1e12 or more.
        NonFiniteInputError: ``p`` or ``R`` is not finite.
        RotationError: ``R`` is not a rotation.
    """
    p = as_finite(p, "p", (3,))
    R = as_rotation(R, "R")
    Ji = inverse_jacobian(platform, p, R)
    cond = condition_number(platform, p, R)
    if not cond < 1e12:
        raise SingularPoseError(cond)
    return np.linalg.inv(Ji)


def condition_number(platform: Platform, p, R) -> float:
    """The 2-norm condition number of the inverse Jacobian.

    Angular columns are scaled by the top radius so that the number is unit-consistent.

    Args:
        platform: The platform.
        p: Position of {P} in {C} (3,) [m].
        R: Rotation of {P} in {C} (3, 3).

    Returns:
        The condition number (``inf`` at a singular pose).
    """
    J = inverse_jacobian(platform, p, R)
    scale = float(np.max(np.linalg.norm(platform.top_anchors, axis=1)))
    J[:, 3:] /= scale
    s = np.linalg.svd(J, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else math.inf


def payload_jacobian(platform: Platform, aux: float, p, R) -> np.ndarray:
    """The combined map of Eq. 2: the twist of {P} in {0} per aux rate and leg rates.

    The twist ``[v; w]`` is the velocity of the origin of {P} and the angular velocity, in {0} axes.
    Column 0 is the aux axis (a translation along it, or a rotation about it through the carriage
    origin); columns 1..6 are the hexapod's Jacobian rotated into {0}.

    Args:
        platform: The platform.
        aux: The aux axis's coordinate [m or rad].
        p: Position of {P} in {C} (3,) [m].
        R: Rotation of {P} in {C} (3, 3).

    Returns:
        The ``(6, 7)`` twist per ``[aux rate, l1..l6 rates]``.

    Raises:
        SingularPoseError: The hexapod is at a singular pose.
        NonFiniteInputError: An input is not finite.
        RotationError: ``R`` is not a rotation.
    """
    aux = float(as_finite(aux, "aux", ()))
    p = as_finite(p, "p", (3,))
    R = as_rotation(R, "R")
    o, Rc = platform.carriage_pose(aux)
    J = np.empty((6, 7))
    a = platform.aux.axis  # in {0}; a rotation about it leaves it fixed
    if platform.aux.kind == "prismatic":
        J[:3, 0] = a
        J[3:, 0] = 0.0
    else:
        r = Rc @ p  # origin of {P} relative to the carriage origin, which is on the axis
        J[:3, 0] = np.cross(a, r)
        J[3:, 0] = a
    Jh = jacobian(platform, p, R)
    J[:3, 1:] = Rc @ Jh[:3]
    J[3:, 1:] = Rc @ Jh[3:]
    return J


class ForwardKinematics:
    """Forward kinematics by Newton's method on the closed chain, warm-started.

    Solves :math:`l(p, R) = l^*` for the pose of {P} in {C}: each step solves
    :math:`J^{-1}(p, R)\\,\\delta = l^* - l(p, R)` for a twist ``delta`` and updates
    ``p += delta_v``, ``R = exp([delta_w]) R``. Converges when the largest leg-length residual is
    below ``tol`` [m]. The last solution is the next call's starting guess.
    """

    def __init__(self, platform: Platform, tol: float = 1e-10, max_iter: int = 30):
        self.platform = platform
        self.tol = tol
        self.max_iter = max_iter
        self._geo = _k.pack_geometry(platform, 0.0, 1.0, 1.0)  # (the limits: margins and tick unused)
        self.reset()
        self.iterations = 0

    def reset(self) -> None:
        """Restart from the neutral pose."""
        self.p = self.platform.neutral_position.copy()
        self.R = self.platform.neutral_rotation.copy()

    def solve(self, lengths, guess: tuple | None = None, check: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """The pose of {P} in {C} with the given six leg lengths.

        Args:
            lengths: The six leg lengths (6,) [m].
            guess: ``(p, R)`` to start from (default: the last solution).
            check: Check every cone too (the strokes are always checked).

        Returns:
            ``(p, R)``, position (3,) [m] and rotation (3, 3).

        Raises:
            UnreachablePoseError: A length is outside its stroke, or (``check``) the pose passes a cone.
            ConvergenceError: Newton's method did not converge (a singular pose, or lengths that are
                unreachable together).
            NonFiniteInputError: An input is not finite.
        """
        P = self.platform
        if guess is None:
            # the checks, the solve and the limits in one compiled call; an input it refuses, or a
            # solve that fails, takes the path below, which names what is wrong
            try:
                code, p, R, it, err, status, kind, leg, value = _k.fk_solve(
                    lengths, self.p, self.R, self._geo, self.tol, self.max_iter, check)
            except TypeError:  # (not an array of numbers)
                code = 1
            if code in (0, 4):  # solved: within every limit (0), or past one (4)
                self.iterations = it
                self.p, self.R = p, R
                if code == 4:
                    _raise_violation(P, kind, leg, value)
                return p.copy(), R.copy()
        target = as_finite(lengths, "lengths", (6,))
        # a length within the solver's tolerance of its limit is at the limit, not past it
        bad = np.flatnonzero((target < P.length_min - self.tol) | (target > P.length_max + self.tol))
        if bad.size:
            i = int(bad[0])
            raise UnreachablePoseError(f"leg {i + 1} length", target[i], P.length_min[i],
                                       P.length_max[i], "m")
        p, R = (self.p, self.R) if guess is None else (
            as_finite(guess[0], "guess position", (3,)), as_rotation(guess[1], "guess rotation"))
        p, R, it, err, status = _k.fk_newton(target, p, R, P.base_anchors, P.top_anchors,
                                             self.tol, self.max_iter)
        self.iterations = it
        if status == 0:
            self.p, self.R = p, R
            if check:
                check_pose(P, p, R, tolerance=self.tol)
            return p.copy(), R.copy()
        hint = ("singular pose" if status == 2
                else "the lengths may be unreachable together, or the guess too far")
        raise ConvergenceError("forward kinematics", it, err, hint)


def forward_kinematics(platform: Platform, lengths, guess: tuple | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One-shot forward kinematics (:class:`ForwardKinematics`).

    Args:
        platform: The platform.
        lengths: The six leg lengths (6,) [m].
        guess: ``(p, R)`` to start from (default: the neutral pose).

    Returns:
        ``(p, R)``, position (3,) [m] and rotation (3, 3) of {P} in {C}.

    Raises:
        UnreachablePoseError: A length is outside its stroke, or the pose passes a cone.
        ConvergenceError: Newton's method did not converge.
    """
    return ForwardKinematics(platform).solve(lengths, guess)


def fastest_scale(platform: Platform, aux: float, p, R, twist) -> float:
    """How far a twist of the plate can be scaled and still be followed, at a pose.

    The aux axis and the legs share the twist (Eq. 2): the largest ``s >= 0`` for which some aux
    rate within its speed limit leaves every leg within its own, for the plate twist ``s twist``.
    A small linear program in ``(s, aux rate)``.

    Args:
        platform: The platform.
        aux: The aux axis' position [m or rad].
        p: Position of {P} in {C} [m], (3,).
        R: Rotation of {P} in {C}, (3, 3).
        twist: The plate's twist ``[v; w]`` in {0}: the velocity of the origin of {P} and the
            angular velocity [m/s, rad/s], (6,).

    Returns:
        ``s`` (``inf`` for a zero twist): the twist can be followed if ``s >= 1``.

    Raises:
        SingularPoseError: The pose is singular.
        ValueError: An input is not finite or of the wrong shape.
    """
    from scipy.optimize import linprog

    t = as_finite(twist, "twist", (6,))
    if not np.any(t):
        return math.inf
    J = payload_jacobian(platform, aux, p, R)
    M = np.linalg.inv(J[:, 1:])  # leg rates per plate twist in {0}
    mt, m0 = M @ t, M @ J[:, 0]
    A = np.vstack([np.column_stack([mt, -m0]), np.column_stack([-mt, m0])])
    b = np.concatenate([platform.leg_velocity, platform.leg_velocity])
    va = platform.aux.velocity
    res = linprog([-1.0, 0.0], A_ub=A, b_ub=b, bounds=[(0, None), (-va, va)], method="highs")
    return float(res.x[0]) if res.status == 0 else math.inf
