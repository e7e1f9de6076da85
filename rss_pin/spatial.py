"""Small rotation and validation helpers shared by the library.

Conventions: a rotation from roll, pitch, yaw is ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (the
URDF ``rpy`` convention); angles in [rad].
"""

from __future__ import annotations

import math

import numpy as np

from .errors import NonFiniteInputError, OutOfRangeError, RotationError, ShapeError


def as_finite(x, field: str, shape: tuple | None = None) -> np.ndarray:
    """Check that an input is a finite float array of a shape.

    Args:
        x: The input.
        field: Its name, for the error.
        shape: The shape it must have; ``-1`` for a free dimension (``None``: any).

    Returns:
        ``x`` as a float array.

    Raises:
        ShapeError: It does not have ``shape``.
        NonFiniteInputError: An entry is not finite (the first one named).
    """
    a = np.asarray(x, dtype=float)
    if shape is not None:
        if a.ndim != len(shape) or any(s != -1 and s != n for s, n in zip(shape, a.shape, strict=False)):
            want = "(" + ", ".join("N" if s == -1 else str(s) for s in shape) + ")"
            raise ShapeError(field, a.shape, want)
    if not np.isfinite(a).all():
        i = int(np.flatnonzero(~np.isfinite(a.ravel()))[0])
        raise NonFiniteInputError(field, i, float(a.ravel()[i]))
    return a


def in_range(value, field: str, lower: float | None = None, upper: float | None = None, *,
             open_lower: bool = False) -> float:
    """Check that a value is a finite number within a range.

    Args:
        value: The value.
        field: Its name, for the error.
        lower: The lowest allowed (``None``: no bound).
        upper: The highest allowed (``None``: no bound).
        open_lower: Exclude ``lower`` itself.

    Returns:
        ``value`` as a float.

    Raises:
        OutOfRangeError: It is not a number, not finite, a bool, or outside the range (the field,
            the value and the range named).
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise OutOfRangeError(field, value, lower, upper, open_lower) from None
    below = lower is not None and (x < lower or (open_lower and x == lower))
    above = upper is not None and x > upper
    if isinstance(value, bool) or not math.isfinite(x) or below or above:
        raise OutOfRangeError(field, value, lower, upper, open_lower)
    return x


ROTATION_TOLERANCE = 1e-6  # max |R^T R - I| of a rotation matrix accepted
QUATERNION_TOLERANCE = 1e-3  # max | |q| - 1 | of a unit quaternion accepted (as the sensor logs)


def as_rotation(R, field: str, tolerance: float = ROTATION_TOLERANCE) -> np.ndarray:
    """Check that an input is a finite 3x3 rotation matrix.

    Args:
        R: The matrix.
        field: Its name, for the error.
        tolerance: The largest ``|R^T R - I|`` accepted.

    Returns:
        ``R`` as a float array.

    Raises:
        RotationError: A reflection, or a scaled or sheared matrix.
        ShapeError: It is not 3x3.
        NonFiniteInputError: An entry is not finite.
    """
    R = as_finite(R, field, (3, 3))
    with np.errstate(over="ignore", invalid="ignore"):  # huge entries overflow: refused below
        dev = float(np.abs(R.T @ R - np.eye(3)).max())
    if not dev <= tolerance:
        raise RotationError(field, dev, tolerance)
    if np.linalg.det(R) < 0:
        raise RotationError(field, float("inf"), tolerance, "rotation matrix (it is a reflection)")
    return R


def as_unit_quaternion(q, field: str, tolerance: float = QUATERNION_TOLERANCE) -> np.ndarray:
    """Check that an input is a finite unit quaternion ``[w, x, y, z]``, and normalise it.

    Args:
        q: The quaternion.
        field: Its name, for the error.
        tolerance: The largest ``| |q| - 1 |`` accepted.

    Returns:
        ``q / |q|``.

    Raises:
        RotationError: Its norm is further than ``tolerance`` from 1.
        ShapeError: It does not have four entries.
        NonFiniteInputError: An entry is not finite.
    """
    q = as_finite(q, field, (4,))
    with np.errstate(over="ignore"):  # huge entries overflow to inf: refused below
        n = float(np.linalg.norm(q))
    if not abs(n - 1.0) <= tolerance:
        raise RotationError(field, abs(n - 1.0), tolerance, "unit quaternion")
    return q / n


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """The rotation matrix ``Rz(yaw) Ry(pitch) Rx(roll)``.

    Args:
        roll: About x [rad].
        pitch: About y [rad].
        yaw: About z [rad].

    Returns:
        The (3, 3) rotation.
    """
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def rpy_to_matrix_batch(rpy: np.ndarray) -> np.ndarray:
    """Vectorised :func:`rpy_to_matrix`.

    Args:
        rpy: ``(N, 3)`` roll, pitch and yaw [rad].

    Returns:
        ``(N, 3, 3)`` rotations.
    """
    cr, cp, cy = np.cos(rpy).T
    sr, sp, sy = np.sin(rpy).T
    R = np.empty((rpy.shape[0], 3, 3))
    R[:, 0, 0] = cy * cp
    R[:, 0, 1] = cy * sp * sr - sy * cr
    R[:, 0, 2] = cy * sp * cr + sy * sr
    R[:, 1, 0] = sy * cp
    R[:, 1, 1] = sy * sp * sr + cy * cr
    R[:, 1, 2] = sy * sp * cr - cy * sr
    R[:, 2, 0] = -sp
    R[:, 2, 1] = cp * sr
    R[:, 2, 2] = cp * cr
    return R


def matrix_to_rpy(R: np.ndarray) -> np.ndarray:
    """The roll, pitch and yaw of a rotation: the inverse of :func:`rpy_to_matrix`.

    Args:
        R: A (3, 3) rotation.

    Returns:
        ``[roll, pitch, yaw]`` [rad], pitch in [-pi/2, pi/2].
    """
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    return np.array([roll, pitch, yaw])


def matrix_to_rpy_batch(R: np.ndarray) -> np.ndarray:
    """Vectorised :func:`matrix_to_rpy`.

    Args:
        R: ``(N, 3, 3)`` rotations.

    Returns:
        ``(N, 3)`` roll, pitch and yaw [rad].
    """
    pitch = np.arctan2(-R[:, 2, 0], np.hypot(R[:, 0, 0], R[:, 1, 0]))
    roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    yaw = np.arctan2(R[:, 1, 0], R[:, 0, 0])
    return np.stack([roll, pitch, yaw], axis=1)


def skew(w) -> np.ndarray:
    """The skew-symmetric matrix of a 3-vector.

    Args:
        w: The vector (3,).

    Returns:
        The (3, 3) ``[w]`` with ``[w] @ v == cross(w, v)``.
    """
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def exp_so3(w) -> np.ndarray:
    """Rodrigues' formula: the rotation of a rotation vector.

    Args:
        w: The rotation vector (3,) [rad].

    Returns:
        The (3, 3) rotation ``exp([w])``.
    """
    th2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    K = skew(w)
    if th2 < 1e-16:
        return np.eye(3) + K + 0.5 * (K @ K)
    th = math.sqrt(th2)
    return np.eye(3) + (math.sin(th) / th) * K + ((1.0 - math.cos(th)) / th2) * (K @ K)


def cross(a, b) -> np.ndarray:
    """The cross product of two 3-vectors, without ``np.cross``'s overhead for general shapes.

    Args:
        a: A 3-vector.
        b: A 3-vector.

    Returns:
        ``a x b`` (3,).
    """
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
