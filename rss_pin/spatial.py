"""Small rotation and validation helpers shared by the library.

Conventions: a rotation from roll, pitch, yaw is ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (the
URDF ``rpy`` convention); angles in [rad].
"""

from __future__ import annotations

import math

import numpy as np

from .errors import NonFiniteInputError, OutOfRangeError, RotationError, ShapeError


def as_finite(x, field: str, shape: tuple | None = None) -> np.ndarray:
    """Return ``x`` as a float array, raising if it is not finite or not of ``shape``.

    ``shape`` may hold ``-1`` for a free dimension.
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
    """``value`` as a finite float within ``[lower, upper]`` (``(lower, upper]`` with ``open_lower``),
    else :class:`~rss_pin.errors.OutOfRangeError` naming the field, the value and the range."""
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
    """``R`` as a finite 3x3 rotation matrix, or :class:`~rss_pin.errors.RotationError` (a
    reflection, a scaled or sheared matrix) / ``ShapeError`` / ``NonFiniteInputError``."""
    R = as_finite(R, field, (3, 3))
    with np.errstate(over="ignore", invalid="ignore"):  # huge entries overflow: refused below
        dev = float(np.abs(R.T @ R - np.eye(3)).max())
    if not dev <= tolerance:
        raise RotationError(field, dev, tolerance)
    if np.linalg.det(R) < 0:
        raise RotationError(field, float("inf"), tolerance, "rotation matrix (it is a reflection)")
    return R


def as_unit_quaternion(q, field: str, tolerance: float = QUATERNION_TOLERANCE) -> np.ndarray:
    """``q = [w, x, y, z]`` as a finite unit quaternion (normalised), or an error naming ``field``."""
    q = as_finite(q, field, (4,))
    with np.errstate(over="ignore"):  # huge entries overflow to inf: refused below
        n = float(np.linalg.norm(q))
    if not abs(n - 1.0) <= tolerance:
        raise RotationError(field, abs(n - 1.0), tolerance, "unit quaternion")
    return q / n


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation matrix ``Rz(yaw) Ry(pitch) Rx(roll)``."""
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
    """Vectorised :func:`rpy_to_matrix`: ``(N, 3)`` angles to ``(N, 3, 3)`` matrices."""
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
    """Inverse of :func:`rpy_to_matrix` (pitch in [-pi/2, pi/2])."""
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    return np.array([roll, pitch, yaw])


def matrix_to_rpy_batch(R: np.ndarray) -> np.ndarray:
    """Vectorised :func:`matrix_to_rpy`: ``(N, 3, 3)`` to ``(N, 3)``."""
    pitch = np.arctan2(-R[:, 2, 0], np.hypot(R[:, 0, 0], R[:, 1, 0]))
    roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    yaw = np.arctan2(R[:, 1, 0], R[:, 0, 0])
    return np.stack([roll, pitch, yaw], axis=1)


def skew(w) -> np.ndarray:
    """The 3x3 matrix ``[w]`` with ``[w] @ v == cross(w, v)``."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def exp_so3(w) -> np.ndarray:
    """Rodrigues' formula: the rotation ``exp([w])`` for a rotation vector ``w`` [rad]."""
    th2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    K = skew(w)
    if th2 < 1e-16:
        return np.eye(3) + K + 0.5 * (K @ K)
    th = math.sqrt(th2)
    return np.eye(3) + (math.sin(th) / th) * K + ((1.0 - math.cos(th)) / th2) * (K @ K)


def cross(a, b) -> np.ndarray:
    """``a x b`` for two 3-vectors (``np.cross`` costs ~10 us a call on 3-vectors; this ~1 us)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
