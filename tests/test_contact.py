"""Contact laws, kinematics and the closed-form 1-DoF restitution."""

import math
from dataclasses import astuple

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from rss_pin.simulator.bodies import Body
from rss_pin.simulator.contact import ContactLaw, PairGeometry, contact_state, restitution_1dof


def _integrated_restitution(k, c, m1, m2):
    mu = m1 * m2 / (m1 + m2)

    def rhs(t, y):
        d, dd = y
        return [dd, -max(0.0, k * d + c * dd) / mu]

    def parted(t, y):
        return k * y[0] + c * y[1] if t > 1e-9 else 1.0

    parted.terminal, parted.direction = True, -1
    sol = solve_ivp(rhs, (0, 10.0), [0.0, 0.05], events=parted, rtol=1e-12, atol=1e-15, max_step=1e-3)
    return -sol.y_events[0][0][1] / 0.05


@pytest.mark.parametrize("k,c", [(1e5, 600.0), (1e6, 3000.0), (1e5, 2e4), (2e4, 5e4)])
def test_closed_form_restitution_equals_integration(k, c):
    assert restitution_1dof(k, c, 500.0, 800.0) == pytest.approx(_integrated_restitution(k, c, 500.0, 800.0), abs=1e-7)


def test_restitution_figures_of_the_issue():
    # the issue's case: 500 and 800 kg, 1e5 N/m, 600 N s/m -> 0.85 (not the bilateral formula's value)
    e = restitution_1dof(1e5, 600.0, 500.0, 800.0)
    assert e == pytest.approx(0.85, abs=0.005)
    zeta = 600.0 / (2 * math.sqrt(1e5 * 500 * 800 / 1300))
    assert abs(e - math.exp(-zeta * math.pi / math.sqrt(1 - zeta * zeta))) > 0.003
    assert restitution_1dof(1e5, 0.0, 500.0, 800.0) == 1.0


def test_laws_are_unilateral():
    lin = ContactLaw(1e5, 600.0)
    hc = ContactLaw(1e7, 1e7, "hunt-crossley")
    assert lin.normal_force(-1e-3, 1.0) == 0.0
    assert lin.normal_force(1e-3, -10.0) == 0.0  # a fast-parting contact never pulls
    assert lin.normal_force(1e-3, 0.01) == pytest.approx(100.0 + 6.0)
    assert hc.normal_force(0.0, 1.0) == 0.0
    assert hc.normal_force(1e-4, 0.0) == pytest.approx(1e7 * 1e-6)


def test_penetration_rate_is_the_derivative_of_the_penetration():
    rng = np.random.default_rng(3)
    tip, face, normal = np.array([1.0, 0.2, 0.3]), np.array([-0.5, 0.1, 0.0]), np.array([1.0, 0.0, 0.0])

    def state(t, vc, wc, vt, wt, Rc0, Rt0):
        Rc, Rt = pin.exp3(wc * t) @ Rc0, pin.exp3(wt * t) @ Rt0
        return (Rc, vc * t, Rt, np.array([2.0, 0, 0]) + vt * t)

    for _ in range(5):
        vc, wc, vt, wt = (rng.normal(size=3) * 0.3 for _ in range(4))
        Rc0, Rt0 = pin.exp3(rng.normal(size=3)), pin.exp3(rng.normal(size=3))

        def d_at(t, vc=vc, wc=wc, vt=vt, wt=wt, Rc0=Rc0, Rt0=Rt0):
            Rc, cc, Rt, ct = state(t, vc, wc, vt, wt, Rc0, Rt0)
            return contact_state(tip, face, normal, 0.0, cc, Rc, vc, wc, ct, Rt, vt, wt)

        h = 1e-6
        fd = (d_at(h).d - d_at(-h).d) / (2 * h)
        assert d_at(0.0).dd == pytest.approx(fd, abs=1e-7)


def test_wrenches_are_equal_and_opposite():
    geo = PairGeometry(np.array([1.0, 0.1, 0.2]), np.array([-1.0, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]), 0.5)
    a = Body(500.0, np.eye(3) * 100, np.zeros(3), np.array([0.05, 0.02, 0.0]))
    b = Body(800.0, np.eye(3) * 100, np.array([1.999, 0, 0]), np.zeros(3))
    cs = geo.state(a, b)
    assert cs.d > 0 and cs.inside
    law = ContactLaw(1e5, 600.0, friction=0.3)
    Wa, Wb = geo.wrenches(law.normal_force, law.friction)(a, b)
    fn = law.normal_force(cs.d, cs.dd)
    assert Wa[0] == pytest.approx(-fn)  # the normal is lab -x: the chaser is pushed back
    assert Wa[1] < 0  # friction opposes the tip's slip along +y
    assert np.hypot(Wa[1], Wa[2]) == pytest.approx(0.3 * fn)
    np.testing.assert_allclose(Wa[:3], -Wb[:3], atol=1e-12)
    # both torques are of the same force at the same point: about a common point they cancel
    tau_b_about_a = Wb[3:] + np.cross(b.c - a.c, Wb[:3])
    np.testing.assert_allclose(Wa[3:] + tau_b_about_a, 0.0, atol=1e-9)


def test_the_contact_state_is_the_kinematics_written_out():
    """contact_state (compiled) against the formulas of the module docstring written out in NumPy,
    from bodies given by their angular momentum (PairGeometry.state) or velocity; its unit wrenches
    are a unit normal force at the tip."""
    rng = np.random.default_rng(5)
    geo = PairGeometry(np.array([1.0, 0.1, 0.2]), np.array([-1.0, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]), 0.3)
    inside = 0
    for _ in range(40):
        a = Body(500.0, np.diag(rng.uniform(50, 200, 3)), rng.normal(size=3) * 0.1, rng.normal(size=3) * 0.1,
                 pin.exp3(rng.normal(size=3) * 0.3), rng.normal(size=3) * 20)
        b = Body(800.0, np.diag(rng.uniform(50, 200, 3)), np.array([2.0, 0, 0]) + rng.normal(size=3) * 0.1,
                 rng.normal(size=3) * 0.1, pin.exp3(rng.normal(size=3) * 0.3), rng.normal(size=3) * 20)
        wa, wb = a.omega(), b.omega()
        x = a.c + a.R @ geo.tip
        f = b.c + b.R @ geo.face
        n = b.R @ geo.normal
        rel = (b.v + np.cross(wb, x - b.c)) - (a.v + np.cross(wa, x - a.c))
        off = x - f - ((x - f) @ n) * n
        ref = ((f - x) @ n, rel @ n, x, n, -(rel - (rel @ n) * n), bool(np.abs(b.R.T @ off).max() <= geo.half_size))
        inside += ref[5]
        d, dd, xs, ns, slip, ins, Ua, Ub = geo.state_and_units(a, b)
        for got in ((d, dd, xs, ns, slip, ins), astuple(geo.state(a, b)),
                    astuple(contact_state(geo.tip, geo.face, geo.normal, geo.half_size, a.c, a.R, a.v, wa, b.c, b.R,
                                          b.v, wb))):
            assert got[0] == pytest.approx(ref[0], abs=1e-14) and got[1] == pytest.approx(ref[1], abs=1e-14)
            for u, v in zip(got[2:5], ref[2:5], strict=True):
                np.testing.assert_allclose(u, v, atol=1e-14)
            assert got[5] == ref[5]
        np.testing.assert_allclose(Ua, np.r_[n, np.cross(x - a.c, n)], atol=1e-14)
        np.testing.assert_allclose(Ub, -np.r_[n, np.cross(x - b.c, n)], atol=1e-14)
    assert 5 < inside < 35  # both cases seen
