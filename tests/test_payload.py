"""FTS compensation: RNEA against the static closed form and a hand-written Modern Robotics form."""

import numpy as np
import pinocchio as pin
import pytest

from rss_pin.zerog.payload import (
    GRAVITY,
    Compensator,
    PayloadInertia,
    StreamingCompensator,
    body_regressor_batch,
    compensate_batch,
)


@pytest.fixture
def body():
    return PayloadInertia(79.5, [0.05, -0.08, 0.45], np.array([[8.0, 0.3, -0.2], [0.3, 9.0, 0.1], [-0.2, 0.1, 4.0]]))


@pytest.fixture
def M_PS():
    # {S} != {P}: offset and rotated
    return pin.SE3(pin.rpy.rpyToMatrix(0.2, -0.1, 0.7), np.array([0.03, -0.02, 0.11]))


def test_static_payload_reads_m_RT_g(body, M_PS):
    comp = Compensator(body, M_PS)
    rng = np.random.default_rng(0)
    for _ in range(10):
        R = pin.rpy.rpyToMatrix(*rng.uniform(-0.6, 0.6, 3))
        F = comp.dynamic_wrench(R, np.zeros(6), np.zeros(6))
        g_S = (R @ M_PS.rotation).T @ GRAVITY
        np.testing.assert_allclose(F[:3], body.mass * g_S, atol=1e-10)
        np.testing.assert_allclose(F[3:], np.cross(body.com, body.mass * g_S), atol=1e-10)  # r x f_weight


def _ad(V):
    """[ad_V] for V = [w; v] (Modern Robotics order)."""
    w, v = V[:3], V[3:]
    out = np.zeros((6, 6))
    out[:3, :3] = pin.skew(w)
    out[3:, 3:] = pin.skew(w)
    out[3:, :3] = pin.skew(v)
    return out


def _Ad(T):
    """[Ad_T] for T = (R, p), Modern Robotics order."""
    R, p = T.rotation, T.translation
    out = np.zeros((6, 6))
    out[:3, :3] = R
    out[3:, 3:] = R
    out[3:, :3] = pin.skew(p) @ R
    return out


def _mr_dynamic_wrench(body, M_PS, R_0P, v_P, a_P):
    """Eqs. 10-14 written with Modern Robotics adjoints, [angular; linear] order throughout."""
    sw = np.r_[3:6, 0:3]  # Pinocchio [lin; ang] -> MR [ang; lin]
    V_P, dV = v_P[sw], a_P[sw]
    dV0 = np.r_[np.zeros(3), -GRAVITY]  # Eq. 10: {0} accelerates at -g (gravity as a frame acceleration)
    T_P0 = pin.SE3(R_0P, np.zeros(3)).inverse()
    dVP = dV + _Ad(T_P0) @ dV0 + _ad(V_P) @ V_P  # Eq. 11 (its last term vanishes: [ad_V] V = 0)
    M_PD = M_PS * pin.SE3(np.eye(3), body.com)  # {D}: at the centre of mass, {S} axes
    T_DP = M_PD.inverse()
    V_D, dV_D = _Ad(T_DP) @ V_P, _Ad(T_DP) @ dVP  # Eq. 12
    G = np.zeros((6, 6))
    G[:3, :3], G[3:, 3:] = body.inertia, body.mass * np.eye(3)  # Eq. 13b
    F_D = G @ dV_D - _ad(V_D).T @ G @ V_D  # Eq. 13a
    T_DS = pin.SE3(np.eye(3), body.com).inverse()  # {S} in {D}
    F_S_mr = -_Ad(T_DS).T @ F_D  # Eq. 14, [torque; force] at {S}
    return F_S_mr[[3, 4, 5, 0, 1, 2]]


def test_rnea_equals_the_modern_robotics_form(body, M_PS):
    comp = Compensator(body, M_PS)
    rng = np.random.default_rng(1)
    for _ in range(50):
        R = pin.rpy.rpyToMatrix(*rng.uniform(-1, 1, 3))
        v, a = rng.normal(size=6), rng.normal(size=6) * 3
        np.testing.assert_allclose(comp.dynamic_wrench(R, v, a), _mr_dynamic_wrench(body, M_PS, R, v, a),
                                   rtol=0, atol=1e-10)


def test_batch_equals_streaming_rnea(body, M_PS):
    rng = np.random.default_rng(2)
    n = 40
    R = np.array([pin.rpy.rpyToMatrix(*rng.uniform(-1, 1, 3)) for _ in range(n)])
    v, a, F = rng.normal(size=(n, 6)), rng.normal(size=(n, 6)), rng.normal(size=(n, 6)) * 100
    bias = rng.normal(size=6)
    comp = Compensator(body, M_PS, bias[:3], bias[3:])
    batch = compensate_batch(body, M_PS, R, v, a, F, bias)
    one = np.array([comp.external_wrench(F[k], R[k], v[k], a[k]) for k in range(n)])
    np.testing.assert_allclose(batch, one, atol=1e-10)


def test_vectorised_regressor_is_pinocchios():
    rng = np.random.default_rng(3)
    v, a = rng.normal(size=(20, 6)), rng.normal(size=(20, 6))
    Y = body_regressor_batch(v, a)
    for k in range(20):
        np.testing.assert_allclose(Y[k], pin.bodyRegressor(pin.Motion(v[k]), pin.Motion(a[k])), atol=1e-13)


def test_streaming_feed_forward_uses_the_given_motion(body, M_PS):
    sc = StreamingCompensator(body, M_PS, 1e-3)
    v, a = np.array([0.1, 0, 0, 0, 0.2, 0]), np.array([0, 0.3, 0, 0.1, 0, 0])
    F = sc.update(np.zeros(3), [1, 0, 0, 0], np.zeros(6), v=v, a=a)
    np.testing.assert_allclose(F, -Compensator(body, M_PS).dynamic_wrench(np.eye(3), v, a), atol=1e-12)


def test_physically_impossible_payloads_are_refused():
    with pytest.raises(ValueError, match="not positive"):
        PayloadInertia(-1.0, [0, 0, 0], np.eye(3))
    with pytest.raises(ValueError, match="positive definite"):
        PayloadInertia(1.0, [0, 0, 0], np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="triangle"):
        PayloadInertia(1.0, [0, 0, 0], np.diag([1.0, 1.0, 3.0]))
    pi = PayloadInertia(2.0, [0.1, 0.2, 0.3], np.diag([1.0, 2.0, 2.5])).dynamic_parameters()
    back = PayloadInertia.from_dynamic_parameters(pi)
    np.testing.assert_allclose(back.com, [0.1, 0.2, 0.3], atol=1e-14)
    np.testing.assert_allclose(back.inertia, np.diag([1.0, 2.0, 2.5]), atol=1e-13)


def test_fast_compensator_equals_the_rnea_path():
    from rss_pin.zerog.payload import FastCompensator

    rng = np.random.default_rng(11)
    M_PS = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3) * 0.2)
    payload = PayloadInertia(42.0, np.array([0.1, -0.05, 0.3]), np.diag([2.0, 3.0, 4.0]) + 0.1)
    slow = Compensator(payload, M_PS, (1.0, 2.0, 3.0), (0.1, 0.2, 0.3))
    fast = FastCompensator(payload, M_PS, (1.0, 2.0, 3.0), (0.1, 0.2, 0.3))
    for _ in range(20):
        R = pin.exp3(rng.normal(size=3))
        v, a, F = rng.normal(size=6), rng.normal(size=6) * 3, rng.normal(size=6) * 50
        np.testing.assert_allclose(fast.external_wrench(F, R, v, a), slow.external_wrench(F, R, v, a), atol=1e-9)


# -- bad input (issue 12, group 2): the streaming compensator checked nothing --

@pytest.mark.parametrize("p,q,F", [
    (np.zeros(2), [1.0, 0, 0, 0], np.zeros(6)),            # read past the array: 5601 N out
    (np.zeros(3), [0.0, 0, 0, 0], np.zeros(6)),            # a zero quaternion
    (np.zeros(3), [2.0, 0, 0, 0], np.zeros(6)),            # a scaled one: a plausible wrong wrench
    (np.zeros(3), [np.nan, 0, 0, 0], np.zeros(6)),
    (np.zeros(3), [1.0, 0, 0, 0], np.r_[np.nan, np.zeros(5)]),
])
def test_streaming_refuses_a_bad_sample_and_keeps_its_state(p, q, F):
    from rss_pin import load_platform
    from rss_pin.errors import RssPinError

    P = load_platform("slide")
    payload = PayloadInertia(80.0, np.array([0.0, 0.05, 0.4]), np.diag([3.0, 3.0, 2.0]))
    good, bad = (StreamingCompensator(payload, P.sensor_placement, 0.004) for _ in range(2))
    q0 = np.array([1.0, 0, 0, 0])
    for k in range(30):
        for sc in (good, bad):
            sc.update(np.array([0.001 * k, 0, 2.9]), q0, np.zeros(6))
    with pytest.raises(RssPinError):
        bad.update(p, q, F)
    for k in range(30, 60):  # the refused sample left nothing behind: both agree to the last bit
        sample = (np.array([0.001 * k, 0, 2.9]), q0, np.zeros(6))
        np.testing.assert_array_equal(bad.update(*sample), good.update(*sample))


def test_a_non_symmetric_inertia_is_refused_naming_the_entries():
    from rss_pin.errors import InertiaError

    with pytest.raises(InertiaError, match=r"not symmetric: \[0\]\[1\] = 0.5, \[1\]\[0\] = 0"):
        PayloadInertia(1.0, [0, 0, 0], [[1.0, 0.5, 0], [0, 1.0, 0], [0, 0, 1.0]])


def test_payload_json_round_trips(body, tmp_path):
    import json

    from rss_pin.zerog.payload import load_payload

    path = tmp_path / "p.json"
    path.write_text(json.dumps({**body.to_dict(), "force_bias": [1, 2, 3], "torque_bias": [0.1, 0.2, 0.3]}))
    pl, fb, tb = load_payload(path)
    assert pl.mass == body.mass
    np.testing.assert_array_equal(pl.com, body.com)
    np.testing.assert_array_equal(pl.inertia, body.inertia)
    np.testing.assert_array_equal(np.r_[fb, tb], [1, 2, 3, 0.1, 0.2, 0.3])


@pytest.mark.parametrize("edit, field, says", [
    ({"force_bias": [1, 2]}, "force_bias", "expected 3 numbers"),
    ({"torque_bias": None}, "torque_bias", "is null, expected 3 numbers"),
    ({"force_bias": [1, "2", 3]}, "force_bias", "expected 3 numbers"),
    ({"force_bias": [True, 0, 0]}, "force_bias", "expected 3 numbers"),
    ({"inertia": [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]}, "inertia", "not symmetric"),
    ({"inertia": [[1, 0, 0], [0, 1, 0], [0, 0, 3]]}, "inertia", "triangle"),
    ({"inertia": [[1, 0], [0, 1]]}, "inertia", "expected 3x3 numbers"),
    ({"mass": -3.0, "inertia": None}, "mass", "is -3 kg, must be positive"),
    ({"mass": "heavy"}, "mass", "expected a number"),
    ({"mass": 1e400}, "mass", "not finite"),
    ({"com": [0, 0]}, "com", "expected 3 numbers"),
])
def test_bad_payload_json_names_the_field(tmp_path, body, edit, field, says):
    import json

    from rss_pin.errors import InputFileError
    from rss_pin.zerog.payload import load_payload

    path = tmp_path / "p.json"
    path.write_text(json.dumps({**body.to_dict(), **edit}).replace("Infinity", "1e400"))
    with pytest.raises(InputFileError) as exc:
        load_payload(path)
    assert exc.value.column == field and says in str(exc.value)


@pytest.mark.parametrize("text, says", [("", "not JSON"), ("[1, 2]", "expected a JSON object"),
                                        ('{"mass": 1,\n "com": [0, 0, 0],,}', "line 2")])
def test_payload_files_that_are_not_payload_json(tmp_path, text, says):
    from rss_pin.errors import InputFileError
    from rss_pin.zerog.payload import load_payload

    path = tmp_path / "p.json"
    path.write_text(text)
    with pytest.raises(InputFileError, match=says):
        load_payload(path)
    with pytest.raises(InputFileError, match="cannot open"):
        load_payload(tmp_path / "none.json")
