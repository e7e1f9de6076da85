"""IK, closed configuration, FK and Jacobians against closed forms and finite differences."""

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_reachable

from rss_pin import (
    ConvergenceError,
    ForwardKinematics,
    NonFiniteInputError,
    ShapeError,
    UnreachablePoseError,
    check_pose,
    closed_configuration,
    condition_number,
    forward_kinematics,
    inverse_jacobian,
    inverse_jacobian_pinocchio,
    leg_lengths,
    leg_lengths_batch,
    loop_closure_residual,
    payload_jacobian,
)
from rss_pin.spatial import exp_so3, rpy_to_matrix


def test_ik_at_neutral_equals_anchor_distances(platform):
    P = platform
    expected = [math.dist(P.neutral_position + b, a) for a, b in zip(P.base_anchors, P.top_anchors, strict=True)]
    got = leg_lengths(P, P.neutral_position, P.neutral_rotation)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-15)
    # the design: a 6-fold equal neutral length (three-fold symmetric hexapod)
    np.testing.assert_allclose(got, got[0], atol=1e-12)


def test_actuators_are_buildable(platform):
    # retracted length >= stroke + 0.25 m
    assert (platform.length_min >= platform.stroke + 0.25).all()


def test_batch_ik_equals_single(platform):
    p, R, _ = random_reachable(platform, 50, seed=1)
    batch = leg_lengths_batch(platform, p, R)
    single = np.array([leg_lengths(platform, pp, RR) for pp, RR in zip(p, R, strict=True)])
    np.testing.assert_allclose(batch, single, rtol=0, atol=1e-14)


def test_ik_fk_round_trip_1000_poses(platform):
    p, R, _ = random_reachable(platform, 1000, seed=2)
    L = leg_lengths_batch(platform, p, R)
    fk = ForwardKinematics(platform)
    worst_p = worst_R = 0.0
    for k in range(len(L)):
        fk.reset()  # cold start from neutral: the hard case
        pp, RR = fk.solve(L[k])
        worst_p = max(worst_p, float(np.abs(pp - p[k]).max()))
        worst_R = max(worst_R, float(np.abs(RR - R[k]).max()))
        assert np.abs(leg_lengths(platform, pp, RR) - L[k]).max() < 1e-10
    assert worst_p < 1e-9 and worst_R < 1e-9


def test_fk_warm_start_takes_few_iterations(slide):
    fk = ForwardKinematics(slide)
    for t in np.linspace(0, 1, 50):
        p, R = slide.pose_from_offset([0.2 * t, -0.1 * t, 0.05 * t, 0.1 * t, 0.0, -0.2 * t])
        fk.solve(leg_lengths(slide, p, R))
        assert fk.iterations <= 3


def test_closed_configuration_closes_every_loop(platform):
    p, R, _ = random_reachable(platform, 40, seed=3)
    model = platform.model
    for k in range(len(p)):
        q = closed_configuration(platform, p[k], R[k], aux=0.3)
        assert loop_closure_residual(platform, q) < 1e-12
        # cone limits imply the URDF's per-axis joint limits
        assert (q[:-7] >= model.lowerPositionLimit[:-7] - 1e-12).all()
        assert (q[:-7] <= model.upperPositionLimit[:-7] + 1e-12).all()
        # the plate's free-flyer places {P} where asked
        data = model.createData()
        pin.framesForwardKinematics(model, data, q)
        o, Rc = platform.carriage_pose(0.3)
        M = data.oMf[model.getFrameId("plate")]
        np.testing.assert_allclose(M.translation, o + Rc @ p[k], atol=1e-12)
        np.testing.assert_allclose(M.rotation, Rc @ R[k], atol=1e-12)


def _fd_inverse_jacobian(P, p, R, eps=1e-6):
    J = np.empty((6, 6))
    for j in range(6):
        tw = np.zeros(6)
        tw[j] = eps
        lp = leg_lengths(P, p + tw[:3], exp_so3(tw[3:]) @ R, check=False)
        lm = leg_lengths(P, p - tw[:3], exp_so3(-tw[3:]) @ R, check=False)
        J[:, j] = (lp - lm) / (2 * eps)
    return J


def test_jacobians_agree_pinocchio_analytic_finite_differences(platform):
    p, R, _ = random_reachable(platform, 25, seed=4)
    for k in range(len(p)):
        Ja = inverse_jacobian(platform, p[k], R[k])
        Jp = inverse_jacobian_pinocchio(platform, closed_configuration(platform, p[k], R[k], aux=-0.7))
        Jfd = _fd_inverse_jacobian(platform, p[k], R[k])
        np.testing.assert_allclose(Jp, Ja, rtol=0, atol=1e-10)
        np.testing.assert_allclose(Jfd, Ja, rtol=0, atol=1e-7)


def test_payload_jacobian_matches_finite_differences(platform):
    P = platform
    p, R = P.pose_from_offset([0.1, -0.15, 0.08, 0.1, -0.05, 0.2])
    aux = 0.4
    L = leg_lengths(P, p, R)
    J = payload_jacobian(P, aux, p, R)
    eps = 1e-6

    def world(aux_, L_):
        pp, RR = forward_kinematics(P, L_, guess=(p, R))
        return P.world_pose(aux_, pp, RR)

    for j in range(7):
        da = eps if j == 0 else 0.0
        dl = np.zeros(6)
        if j:
            dl[j - 1] = eps
        (p1, R1), (p0, R0) = world(aux + da, L + dl), world(aux - da, L - dl)
        v = (p1 - p0) / (2 * eps)
        w = pin.log3(R1 @ R0.T) / (2 * eps)
        np.testing.assert_allclose(J[:3, j], v, atol=1e-7)
        np.testing.assert_allclose(J[3:, j], w, atol=1e-7)


def test_condition_number_respects_the_three_fold_symmetry(platform):
    """Turning a pose by 120 deg about the {C} z axis (p -> Rz p, R -> Rz R Rz^T) maps legs onto
    legs: the same lengths, permuted, and the same conditioning."""
    P = platform
    p, R, _ = random_reachable(P, 10, seed=8)
    Rz = rpy_to_matrix(0, 0, 2 * math.pi / 3)
    for k in range(len(p)):
        c = condition_number(P, p[k], R[k])
        assert 1.0 <= c < 1e3
        p2, R2 = Rz @ p[k], Rz @ R[k] @ Rz.T
        assert math.isclose(condition_number(P, p2, R2), c, rel_tol=1e-9)
        np.testing.assert_allclose(np.sort(leg_lengths(P, p2, R2)),
                                   np.sort(leg_lengths(P, p[k], R[k])), atol=1e-12)


def test_unreachable_pose_names_leg_and_excess(slide):
    p = slide.neutral_position + [0.0, 0.0, 1.2]  # far above the top of the strokes
    with pytest.raises(UnreachablePoseError) as exc:
        leg_lengths(slide, p, slide.neutral_rotation)
    e = exc.value
    assert "length" in e.joint and e.joint.startswith("leg ")
    d = math.dist(p + slide.top_anchors[int(e.joint.split()[1]) - 1],
                  slide.base_anchors[int(e.joint.split()[1]) - 1])
    assert math.isclose(e.value, d, abs_tol=1e-12)
    assert math.isclose(e.excess, d - slide.length_max[0], abs_tol=1e-12) and e.excess > 0
    assert "by" in str(e)


def test_cone_violation_is_named(slide):
    # a large tilt at a low pose: lengths fine, but the spherical joints leave their cones
    p, R = slide.pose_from_offset([0.0, 0.0, -0.2, 0.0, 1.2, 0.0])
    with pytest.raises(UnreachablePoseError, match="cone"):
        check_pose(slide, p, R)


def test_non_finite_and_misshapen_inputs_raise(slide):
    R = slide.neutral_rotation
    with pytest.raises(NonFiniteInputError, match=r"p\[1\] is nan"):
        leg_lengths(slide, [0, float("nan"), 2], R)
    with pytest.raises(NonFiniteInputError):
        leg_lengths_batch(slide, np.full((2, 3), np.inf), np.broadcast_to(R, (2, 3, 3)))
    with pytest.raises(ShapeError):
        leg_lengths(slide, [0, 0], R)
    with pytest.raises(NonFiniteInputError, match="lengths"):
        ForwardKinematics(slide).solve([2.0, 2.0, np.nan, 2.0, 2.0, 2.0])


def test_fk_rejects_lengths_out_of_stroke(slide):
    with pytest.raises(UnreachablePoseError, match="leg 4 length"):
        ForwardKinematics(slide).solve([2.2, 2.2, 2.2, 3.5, 2.2, 2.2])


def test_fk_reports_non_convergence(slide):
    # each length within its stroke, but no pose has them together: Newton cannot converge
    L = np.array([1.66, 2.97, 1.66, 2.97, 1.66, 2.97])
    with pytest.raises((ConvergenceError, UnreachablePoseError)):
        ForwardKinematics(slide, max_iter=30).solve(L)


def test_world_pose_of_rotary_turns_about_z(rotary):
    p, R = rotary.neutral_position, rotary.neutral_rotation
    o, Rw = rotary.world_pose(math.pi / 2, p + [0.3, 0, 0], R)
    np.testing.assert_allclose(o[:2], [0.0, 0.3], atol=1e-12)
    np.testing.assert_allclose(Rw, rpy_to_matrix(0, 0, math.pi / 2), atol=1e-12)


# -- bad input (issue 12, group 3): each of these leaked NaN, read out of bounds or passed silently --

def test_bad_poses_raise_instead_of_leaking(platform):
    from rss_pin.errors import RotationError

    p0, R0 = platform.neutral_position, platform.neutral_rotation
    with pytest.raises(ShapeError):
        payload_jacobian(platform, 0.0, p0[:2], R0)  # read past the array: 36 NaNs
    with pytest.raises(NonFiniteInputError):
        payload_jacobian(platform, 0.0, np.array([np.nan, 0.0, 2.4]), R0)
    with pytest.raises(NonFiniteInputError):
        check_pose(platform, np.array([np.nan, 0.0, 2.4]), R0)  # was "reachable"
    with pytest.raises(RotationError):
        leg_lengths(platform, p0, 2.0 * R0)
    with pytest.raises(RotationError):
        leg_lengths(platform, p0, np.diag([1.0, 1.0, -1.0]))  # a reflection
    fk = ForwardKinematics(platform)
    with pytest.raises(RotationError):
        fk.solve(leg_lengths(platform, p0, R0), guess=(p0, 2.0 * R0))


def test_singular_pose_is_named(platform):
    from rss_pin import jacobian
    from rss_pin.errors import SingularPoseError

    p, R = platform.pose_from_offset([0, 0, 0, 0, 0, np.pi / 2])  # this hexapod's singularity: 90 deg yaw
    with pytest.raises(SingularPoseError):
        jacobian(platform, p, R)


def test_fk_accepts_legs_exactly_at_their_limits(platform):
    fk = ForwardKinematics(platform)
    for L in (platform.length_min.copy(), platform.length_max.copy()):
        try:
            p, R = fk.solve(L)
        except UnreachablePoseError as exc:  # another limit (a cone) may bind there, never the stroke
            assert "length" not in exc.joint
        else:
            np.testing.assert_allclose(leg_lengths(platform, p, R, check=False), L, atol=1e-9)


def test_fk_checks_and_solves_in_one_compiled_call_as_the_python_checks_do(slide):
    """Without a guess, ``solve`` checks the lengths, solves and tests the limits in one compiled
    call; with one it takes the Python checks: the same pose to the last bit, the same error in the
    same words."""
    fast, checked = ForwardKinematics(slide), ForwardKinematics(slide)
    rng = np.random.default_rng(4)
    for _ in range(50):
        p = slide.neutral_position + rng.uniform(-0.05, 0.05, 3)
        R = pin.exp3(rng.uniform(-0.05, 0.05, 3)) @ slide.neutral_rotation
        L = leg_lengths(slide, p, R)
        a = fast.solve(L)
        b = checked.solve(L, guess=(checked.p, checked.R))
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
        assert fast.iterations == checked.iterations
    for bad in ([2.2] * 5, [2.2, 2.2, 2.2, 3.5, 2.2, 2.2], [2.0, 2.0, np.nan, 2.0, 2.0, 2.0], [[2.2] * 6],
                np.full(6, np.inf)):
        errors = []
        for fk, guess in ((fast, None), (checked, (checked.p, checked.R))):
            with pytest.raises(Exception) as e:
                fk.solve(bad, guess)
            errors.append(e.value)
        assert type(errors[0]) is type(errors[1]) and str(errors[0]) == str(errors[1]), errors
