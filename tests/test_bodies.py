"""The simulated spacecraft: momentum-form rigid bodies and the sub-stepped contact."""

import numpy as np
import pytest

from rss_pin.simulator.bodies import Body, advance_pair
from rss_pin.simulator.contact import restitution_1dof
from rss_pin.simulator.orbit import Propagator


def test_torque_free_spin_keeps_momentum_and_energy():
    b = Body(500.0, np.diag([120.0, 150.0, 100.0]))
    b.set_twist([0, 0, 0, 0.3, 0.5, -0.2])
    L0, E0 = b.L.copy(), b.energy()
    prop = Propagator(None)
    for _ in range(2000):
        b.step(np.zeros(6), 0.004, prop)
    np.testing.assert_allclose(b.L, L0, atol=1e-12)
    assert b.energy() == pytest.approx(E0, rel=1e-3)
    np.testing.assert_allclose(b.R.T @ b.R, np.eye(3), atol=1e-12)


@pytest.mark.parametrize("k,c,n", [(1e5, 600.0, 8), (1e6, 3000.0, 30)])
def test_substepped_pair_meets_the_closed_form(k, c, n):
    a = Body(500.0, np.eye(3) * 100, np.zeros(3), np.array([0.05, 0, 0]))
    b = Body(800.0, np.eye(3) * 100, np.zeros(3), np.zeros(3))
    prop = Propagator(None)

    def contact(x, y):
        d, dd = x.c[0] - y.c[0], x.v[0] - y.v[0]
        f = max(0.0, k * d + c * dd) if d > 0 else 0.0
        return np.array([-f, 0, 0, 0, 0, 0.0]), np.array([f, 0, 0, 0, 0, 0.0])

    for _ in range(200):
        advance_pair(a, b, np.zeros(6), np.zeros(6), 0.004, n, prop, contact)
    e = -(a.v[0] - b.v[0]) / 0.05
    assert e == pytest.approx(restitution_1dof(k, c, 500.0, 800.0), abs=2e-3)
    assert 500.0 * a.v[0] + 800.0 * b.v[0] == pytest.approx(25.0, rel=1e-12)


@pytest.mark.parametrize("friction", [0.0, 0.3])
def test_compiled_model_substeps_equal_the_python_pair(friction):
    from rss_pin.simulator.contact import PairGeometry
    from rss_pin.simulator.loop import _substep_model

    geo = PairGeometry(np.array([1.0, 0.1, -0.05]), np.array([-1.0, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]), 0.4)
    from rss_pin import _kernels as K

    theta = (1e5, 600.0, -1e5 * 0.001)  # meets at d = 1 mm
    model = np.zeros(K.MODEL_SIZE)  # the same linear law, as the compiled model takes it
    model[[K.MODEL_A1, K.MODEL_C0, K.MODEL_D0, K.MODEL_MU, K.MODEL_SLIP]] = 1e5, 600.0, 0.001, friction, 1e-3
    prop = Propagator(0.2, origin=[2.0, 0, 0])

    def pair():
        a = Body(500.0, np.diag([120.0, 150.0, 100.0]), np.zeros(3), np.array([0.05, 0, 0]))
        a.set_twist([0.05, 0.0, 0.0, 0.01, -0.02, 0.03])
        b = Body(800.0, np.diag([200.0, 220.0, 180.0]), np.array([1.9985, 0.0, 0.0]), np.zeros(3))
        return a, b

    def force(d, dd):
        k, c, bb = theta
        return max(0.0, k * d + c * dd + bb) if k * d + bb > 0 else 0.0

    a1, b1 = pair()
    a2, b2 = pair()
    held = np.array([1.0, -2.0, 0.5, 0.1, 0.0, -0.1])
    for _ in range(10):
        W1 = advance_pair(a1, b1, held, -held, 0.004, 12, prop, geo.wrenches(force, friction, 1e-3))
        W2 = _substep_model(a2, b2, held, -held, geo, model, prop, 0.004, 12)
        np.testing.assert_allclose(W2, W1, atol=1e-9)
    for x, y in ((a1, a2), (b1, b2)):
        np.testing.assert_allclose(y.c, x.c, atol=1e-12)
        np.testing.assert_allclose(y.v, x.v, atol=1e-12)
        np.testing.assert_allclose(y.R, x.R, atol=1e-12)
        np.testing.assert_allclose(y.L, x.L, atol=1e-12)
    assert np.abs(W1).max() > 1.0  # they touched
    if friction:  # ... and slid: the friction's force lies in the face's plane
        assert np.abs(W1[1:3]).max() > 0.05 * abs(W1[0])


def test_the_loops_held_step_is_the_held_wrenches_step_or_none():
    """``pair_advance_held`` (the loop's tick where the contact model does not act): both bodies
    stepped as :meth:`Body.step` under ``W - f U``, in place; a tick whose motion comes within
    the margin of where the surfaces meet is left untouched, for the caller to sub-step."""
    from rss_pin import _kernels as _k
    from rss_pin.simulator.contact import PairGeometry

    geo = PairGeometry(np.array([1.0, 0.1, -0.05]), np.array([-1.0, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]), 0.4)
    prop = Propagator(0.2, origin=[2.0, 0, 0])
    Phi, Gam = prop.matrices(0.004)

    def pair(gap):
        a = Body(500.0, np.diag([120.0, 150.0, 100.0]), np.zeros(3), np.array([0.05, 0, 0]))
        a.set_twist([0.05, 0.0, 0.0, 0.01, -0.02, 0.03])
        return a, Body(800.0, np.diag([200.0, 220.0, 180.0]), np.array([2.0 + gap, 0.0, 0.0]), np.zeros(3))

    U = np.zeros(15)

    def advance(a, b, Wa, Wb, f, ready, meeting):
        return _k.pair_advance_held(geo.tip, geo.face, geo.normal, geo.half_size, a.c, a.v, a.R, a.L, a.inertia_inv,
                                    a.mass, b.c, b.v, b.R, b.L, b.inertia_inv, b.mass, Wa, Wb, f, ready, meeting, 0.002,
                                    Phi, Gam, prop.origin, 0.004, U)

    Wa, Wb, f = np.array([1.0, -2.0, 0.5, 0.1, 0.0, -0.1]), np.array([-3.0, 0.5, 0.0, 0.0, 0.2, 0.0]), 40.0
    for ready in (False, True):
        a, b = pair(0.05)  # 5 cm apart: the model cannot act this tick, ready or not
        ref_a, ref_b = pair(0.05)
        _, _, _, _, _, _, Ua, Ub = geo.state_and_units(ref_a, ref_b)
        ref_a.step(Wa - f * Ua, 0.004, prop)
        ref_b.step(Wb - f * Ub, 0.004, prop)
        c_a = a.c
        assert advance(a, b, Wa, Wb, f, ready, 0.0) == (True, pytest.approx((Wa - f * Ua)[0]),
                                                        pytest.approx((Wb - f * Ub)[0]))
        assert a.c is c_a  # written in place
        for x, y in ((ref_a, a), (ref_b, b)):
            for u, w in zip(x.state(), y.state(), strict=True):
                np.testing.assert_allclose(w, u, rtol=0, atol=1e-15)
    a, b = pair(0.001)  # 1 mm apart, closing at 5 cm/s: within the margin of meeting at d = 0
    before = a.state() + b.state()
    U[:] = np.nan
    assert advance(a, b, Wa, Wb, f, True, 0.0) == (False, 0.0, 0.0)
    for u, w in zip(before, a.state() + b.state(), strict=True):
        np.testing.assert_array_equal(w, u)
    _, _, _, n, _, _, Ua, Ub = geo.state_and_units(a, b)  # the pair's state there, for the caller's sub-steps
    np.testing.assert_array_equal(U, np.r_[Ua, Ub, n])
    assert advance(a, b, Wa, Wb, f, False, 0.0)[0]  # no model yet: stepped


def test_the_loops_step_without_a_model_is_the_held_wrenches_step_in_place():
    """``pair_units`` and ``pair_step_held_into`` (the loop's tick for a method without a contact
    model): the contact's ``d``, ``d'``, ``inside`` and unit wrenches of ``pair_state``, then both
    bodies stepped exactly as :meth:`Body.step` under ``W - f U``, written into their arrays, and
    ``d`` after the step that of ``pair_state`` there (NaN when not asked for)."""
    from rss_pin import _kernels as _k
    from rss_pin.simulator.contact import PairGeometry

    geo = PairGeometry(np.array([1.0, 0.1, -0.05]), np.array([-1.0, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]), 0.4)
    prop = Propagator(0.2, origin=[2.0, 0, 0])
    Phi, Gam = prop.matrices(0.004)

    def pair():
        a = Body(500.0, np.diag([120.0, 150.0, 100.0]), np.zeros(3), np.array([0.05, 0, 0]))
        a.set_twist([0.05, 0.0, 0.0, 0.01, -0.02, 0.03])
        return a, Body(800.0, np.diag([200.0, 220.0, 180.0]), np.array([1.999, 0.0, 0.0]), np.zeros(3))

    Wa, Wb, f = np.array([1.0, -2.0, 0.5, 0.1, 0.0, -0.1]), np.array([-3.0, 0.5, 0.0, 0.0, 0.2, 0.0]), 40.0
    for want_d in (True, False):
        a, b = pair()
        ref_a, ref_b = pair()
        d0, dd0, _, _, _, inside0, Ua, Ub = geo.state_and_units(ref_a, ref_b)
        U = np.zeros(12)
        d, dd, inside = _k.pair_units(geo.tip, geo.face, geo.normal, geo.half_size, a.c, a.R, a.v, a.L, a.inertia_inv,
                                      b.c, b.R, b.v, b.L, b.inertia_inv, U)
        assert (d, dd, inside) == (d0, dd0, inside0) and inside and d > 0  # (1 mm in contact)
        np.testing.assert_array_equal(U, np.r_[Ua, Ub])
        ref_a.step(Wa - f * Ua, 0.004, prop)
        ref_b.step(Wb - f * Ub, 0.004, prop)
        arrays = (a.c, a.v, a.R, a.L, b.c, b.v, b.R, b.L)
        fa, fb, d1 = _k.pair_step_held_into(a.c, a.v, a.R, a.L, a.inertia_inv, a.mass, b.c, b.v, b.R, b.L,
                                            b.inertia_inv, b.mass, Wa, Wb, f, U, Phi, Gam, prop.origin, 0.004,
                                            geo.tip, geo.face, geo.normal, geo.half_size, want_d)
        assert all(x is y for x, y in zip(arrays, (a.c, a.v, a.R, a.L, b.c, b.v, b.R, b.L), strict=True))
        assert (fa, fb) == ((Wa - f * Ua)[0], (Wb - f * Ub)[0])
        for x, y in ((ref_a, a), (ref_b, b)):
            for u, w in zip(x.state(), y.state(), strict=True):
                np.testing.assert_array_equal(w, u)
        if want_d:
            assert d1 == geo.state(ref_a, ref_b).d and d1 != d
        else:
            assert np.isnan(d1)
