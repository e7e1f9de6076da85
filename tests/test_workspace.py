"""Exact workspace intervals against limits and brute-force bisection; Eq. 5; the design box."""

import math

import numpy as np
import pytest
from conftest import random_reachable

from rss_pin import UnreachablePoseError, aux_interval, eq5_interval, spherical_interval, workspace_map
from rss_pin.platform.kinematics import cone_angles, leg_lengths, leg_vectors, reachable_batch
from rss_pin.platform.workspace import PLAT_MAX, bisection_interval, box_reachable, largest_box_scale
from rss_pin.spatial import rpy_to_matrix, rpy_to_matrix_batch


def _pose_at(P, p, R, s):
    """The pose with the aux-aligned coordinate moved to value s (offset convention)."""
    if P.aux.kind == "prismatic":
        x0 = (p - P.neutral_position) @ P.aux.axis_local
        return p + (s - x0) * P.aux.axis_local, R
    yaw0 = math.atan2(R[1, 0], R[0, 0])
    return p, rpy_to_matrix(0, 0, s - yaw0) @ R


def _slack(P, p, R):
    """Smallest margin over all limits (negative = violated) [m or rad]."""
    d = leg_vectors(P, p, R)
    L = np.linalg.norm(d, axis=1)
    au, as_ = cone_angles(P, R, d)
    Rr = R @ P.neutral_rotation.T
    yaw = math.atan2(Rr[1, 0], Rr[0, 0])
    return min((L - P.length_min).min(), (P.length_max - L).min(),
               (P.universal_cone - au).min(), (P.spherical_cone - as_).min(), P.yaw_limit - abs(yaw))


def test_bounds_sit_on_a_limit_and_inside_is_feasible(platform):
    p, R, _ = random_reachable(platform, 200, seed=5)
    for k in range(len(p)):
        iv = aux_interval(platform, p[k], R[k])
        assert iv.lo < iv.hi
        for s, inward in ((iv.lo, 1e-7), (iv.hi, -1e-7)):
            if abs(s) >= math.pi - 1e-9:
                continue  # a half turn of yaw: not a limit
            on = _slack(platform, *_pose_at(platform, p[k], R[k], s))
            assert abs(on) < 1e-9, (k, s, on)
            assert _slack(platform, *_pose_at(platform, p[k], R[k], s + inward)) > 0
        # the middle is feasible throughout
        mids = np.linspace(iv.lo, iv.hi, 41)[1:-1]
        assert all(_slack(platform, *_pose_at(platform, p[k], R[k], s)) > 0 for s in mids)


def test_exact_interval_matches_bisection(platform):
    p, R, _ = random_reachable(platform, 60, seed=6)
    for k in range(len(p)):
        iv = aux_interval(platform, p[k], R[k])
        lo, hi = bisection_interval(platform, p[k], R[k], tol=1e-11)
        assert abs(lo - iv.lo) < 1e-9 and abs(hi - iv.hi) < 1e-9


def test_limit_names_point_to_the_binding_leg(slide):
    p, R = slide.pose_from_offset([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    iv = aux_interval(slide, p, R)
    leg = int(iv.hi_limit.split()[1]) - 1
    ph, Rh = _pose_at(slide, p, R, iv.hi)
    assert "max length" in iv.hi_limit
    assert math.isclose(leg_lengths(slide, ph, Rh, check=False)[leg], slide.length_max[leg], abs_tol=1e-9)


def test_the_plate_yaw_limit_bounds_the_yaw_interval(rotary, slide):
    iv = aux_interval(rotary, rotary.neutral_position, rotary.neutral_rotation)
    assert (iv.lo, iv.hi) == (pytest.approx(-rotary.yaw_limit), pytest.approx(rotary.yaw_limit))
    assert iv.lo_limit == iv.hi_limit == "plate yaw limit"
    p, R = slide.pose_from_offset([0, 0, 0, 0, 0, slide.yaw_limit + 0.01])
    with pytest.raises(UnreachablePoseError, match="plate yaw .* by 0.01"):
        aux_interval(slide, p, R)


def test_interval_of_unreachable_pose_raises(platform):
    p = platform.neutral_position + [0, 0, 1.5]
    with pytest.raises(UnreachablePoseError):
        aux_interval(platform, p, platform.neutral_rotation)


def test_paper_box_is_inside_the_exact_workspace(platform):
    assert box_reachable(platform, PLAT_MAX)
    # cross-check the exact box test by dense sampling of the box and its faces
    g = np.linspace(-1, 1, 11)
    pts = np.array([[x, y, z] for x in g for y in g for z in g]) * PLAT_MAX + platform.neutral_position
    assert reachable_batch(platform, pts, np.broadcast_to(platform.neutral_rotation, (len(pts), 3, 3))).all()
    s = largest_box_scale(platform)
    assert 1.0 < s < 3.0
    assert not box_reachable(platform, np.multiply(s * 1.01, PLAT_MAX))


def test_thirty_degree_tilts_are_reachable_at_neutral(platform):
    a = np.radians(np.linspace(-30, 30, 61))
    rpy = [np.column_stack([a, 0 * a, 0 * a]), np.column_stack([0 * a, a, 0 * a]),
           np.column_stack([0 * a, 0 * a, a])]
    rr, pp = np.meshgrid(a, a)
    rpy.append(np.column_stack([rr.ravel(), pp.ravel(), 0 * rr.ravel()]))  # roll and pitch together
    for angles in rpy:
        R = rpy_to_matrix_batch(angles) @ platform.neutral_rotation
        pos = np.broadcast_to(platform.neutral_position, (len(angles), 3))
        assert reachable_batch(platform, pos, R).all()


def test_paper_identification_grid_is_reachable(platform):
    """Every roll, pitch, yaw combination in {-30, -15, 0, 15, 30} deg at the neutral position."""
    a = np.radians([-30, -15, 0, 15, 30])
    rpy = np.array([[r, p, y] for r in a for p in a for y in a])
    R = rpy_to_matrix_batch(rpy) @ platform.neutral_rotation
    assert reachable_batch(platform, np.broadcast_to(platform.neutral_position, (125, 3)), R).all()


def test_eq5_reproduced(slide, rotary):
    assert spherical_interval(slide, [0] * 6) == (-0.45, 0.45)
    lo, hi = spherical_interval(slide, [0.3, 0.225, 0.15, 0.2, 0, 0])  # x and orientation ignored
    assert math.isclose(hi, 0.45 * math.cos(math.pi / 4) ** 2, rel_tol=1e-15) and lo == -hi
    assert spherical_interval(slide, [0, 0.45, 0, 0, 0, 0])[1] < 1e-15
    assert spherical_interval(slide, [0, 0, 0.31, 0, 0, 0]) == (0.0, 0.0)
    assert math.isclose(spherical_interval(rotary, [0.225, 0, 0, 0, 0, 0])[1],
                        math.radians(30) * math.cos(math.pi / 4), rel_tol=1e-15)


def test_eq5_is_inside_the_exact_interval_on_the_paper_box(slide):
    """Eq. 5 is a conservative approximation of the true workspace for this design."""
    for y in np.linspace(-0.44, 0.44, 9):
        for z in np.linspace(-0.29, 0.29, 7):
            off = [0, y, z, 0, 0, 0]
            lo, hi = spherical_interval(slide, off)
            iv = aux_interval(slide, *slide.pose_from_offset(off))
            assert iv.lo <= lo and hi <= iv.hi


def test_workspace_map_shape_and_unreachable_points(slide):
    y = np.linspace(-0.2, 0.2, 5)
    z = np.array([0.0, 2.0])  # z = 2 m is out of reach
    m = workspace_map(slide, y, z, plane="yz")
    assert m.shape == (2, 5, 2)
    assert np.isfinite(m[0]).all() and np.isnan(m[1]).all()


def test_the_old_name_of_the_spherical_interval_warns_and_answers_the_same(slide):
    with pytest.warns(DeprecationWarning, match="eq5_interval is spherical_interval now"):
        assert eq5_interval(slide, [0, 0.2, 0.1, 0, 0, 0]) == spherical_interval(slide, [0, 0.2, 0.1, 0, 0, 0])
