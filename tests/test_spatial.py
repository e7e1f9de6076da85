"""The spatial helpers against closed forms, round trips and the errors that name the field."""

import math

import numpy as np
import pytest

from rss_pin.errors import NonFiniteInputError, OutOfRangeError, RotationError, ShapeError
from rss_pin.spatial import (
    as_finite,
    as_rotation,
    as_unit_quaternion,
    cross,
    exp_so3,
    in_range,
    matrix_to_rpy,
    matrix_to_rpy_batch,
    rpy_to_matrix,
    rpy_to_matrix_batch,
    skew,
)


def test_rpy_is_yaw_pitch_roll_about_fixed_axes_and_round_trips():
    r, p, y = 0.3, -0.4, 1.2

    def about(axis, a):
        return exp_so3(a * np.eye(3)[axis])

    np.testing.assert_allclose(rpy_to_matrix(r, p, y), about(2, y) @ about(1, p) @ about(0, r), atol=1e-15)
    rng = np.random.default_rng(0)
    rpy = rng.uniform([-math.pi, -1.5, -math.pi], [math.pi, 1.5, math.pi], (500, 3))
    R = rpy_to_matrix_batch(rpy)
    np.testing.assert_allclose(R[7], rpy_to_matrix(*rpy[7]), atol=1e-15)
    np.testing.assert_allclose(matrix_to_rpy_batch(R), rpy, atol=1e-12)
    np.testing.assert_allclose(matrix_to_rpy(R[3]), rpy[3], atol=1e-12)


def test_rodrigues_is_the_matrix_exponential_and_skew_is_the_cross_product():
    from scipy.linalg import expm

    rng = np.random.default_rng(1)
    for w in (*rng.normal(size=(5, 3)), np.array([1e-10, -2e-10, 0.0]), np.array([math.pi, 0.0, 0.0])):
        np.testing.assert_allclose(exp_so3(w), expm(skew(w)), atol=1e-13)
        v = rng.normal(size=3)
        np.testing.assert_allclose(skew(w) @ v, np.cross(w, v), atol=1e-15)
        np.testing.assert_allclose(cross(w, v), np.cross(w, v), atol=1e-15)
    R = exp_so3(np.array([0.0, 0.0, math.pi / 2]))
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)


def test_the_checks_name_the_field_the_index_and_the_limit():
    assert as_finite([1, 2, 3], "v", (3,)).dtype == float
    with pytest.raises(ShapeError, match="v"):
        as_finite([1, 2], "v", (3,))
    with pytest.raises(NonFiniteInputError) as err:
        as_finite([1.0, math.nan, 3.0], "twist")
    assert err.value.field == "twist" and err.value.index == 1
    assert in_range(0.5, "gap", 0.0, 1.0) == 0.5
    with pytest.raises(OutOfRangeError, match="gap"):
        in_range(1.5, "gap", 0.0, 1.0)
    R = rpy_to_matrix(0.1, 0.2, 0.3)
    np.testing.assert_array_equal(as_rotation(R, "R"), R)
    with pytest.raises(RotationError, match="reflection"):
        as_rotation(-R, "R")
    with pytest.raises(RotationError):
        as_rotation(R * 1.01, "R")
    np.testing.assert_allclose(as_unit_quaternion([1.0 + 1e-9, 0, 0, 0], "q"), [1.0, 0, 0, 0], atol=1e-15)
    with pytest.raises(RotationError):
        as_unit_quaternion([2.0, 0, 0, 0], "q")
