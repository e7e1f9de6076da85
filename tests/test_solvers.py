"""The allocation QP and the strategies: closed forms, the qpsolvers path, the paper's formulas."""

import math

import numpy as np
import pytest

from rss_pin import _kernels as _k
from rss_pin.allocation.controller import Controller
from rss_pin.platform.kinematics import payload_jacobian
from rss_pin.solvers import STRATEGIES, AllocationQP, PDIntegrator, make_strategy
from rss_pin.solvers.qp import _EPS, _WA, MET


def _ctx(platform, offset, aux, twist, strategy="workspace"):
    ctl = Controller(platform, strategy, 1e-3, aux=aux, offset=offset)
    ctl.ctx.twist = np.asarray(twist, float)
    ctl.ctx.twist_share = ctl.ctx.J_inv @ np.concatenate([ctl._Rc.T @ twist[:3], ctl._Rc.T @ twist[3:]])
    return ctl


def _cases(platform, n=30, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        off = rng.uniform(-1, 1, 6) * [0.3, 0.3, 0.2, 0.2, 0.2, 0.3]
        aux = rng.uniform(0.8 * platform.aux.lower, 0.8 * platform.aux.upper)
        twist = rng.normal(size=6) * [0.2, 0.2, 0.1, 0.1, 0.1, 0.2]
        yield off, aux, twist, rng.normal() * 0.3


def test_soft_qp_equals_the_closed_form(platform):
    """With the command feasible, the QP is 1-D along the redundancy: a clamped parabola."""
    for off, aux, twist, rate in _cases(platform):
        ctl = _ctx(platform, off, aux, twist)
        c, qp = ctl.ctx, AllocationQP(hard=False)
        w, u = c.aux_share, c.twist_share
        qp.set(w, u, rate, ctl._lb, ctl._ub)
        z = qp.solve()
        # feasible interval of a' with s = 1: lb_i <= u_i - a' w_i <= ub_i, and the aux box
        lo, hi = ctl._lb[0], ctl._ub[0]
        for wi, ui, lbi, ubi in zip(w, u, ctl._lb[1:], ctl._ub[1:], strict=True):
            a, b = (ui - ubi) / wi, (ui - lbi) / wi
            lo, hi = max(lo, min(a, b)), min(hi, max(a, b))
        if lo > hi:
            continue  # saturated: covered elsewhere
        best = (_WA * rate + _EPS * w @ u) / (_WA + _EPS * w @ w)
        assert math.isclose(z[0], min(hi, max(lo, best)), abs_tol=1e-8)
        assert abs(z[7] - 1.0) < 1e-8
        np.testing.assert_allclose(z[1:7], z[7] * u - z[0] * w, atol=1e-9)


def _yaw_row(ctl):
    yaw_s = ctl._g @ (ctl._Rc.T @ ctl.ctx.twist[3:])
    return (ctl._yaw[0], yaw_s, ctl._yaw[1], ctl._yaw[2])


@pytest.mark.parametrize("hard", [False, True])
def test_proxsuite_equals_qpsolvers(platform, hard):
    qp = AllocationQP(hard=hard)
    for off, aux, twist, rate in _cases(platform, n=20, seed=1):
        ctl = _ctx(platform, off, aux, 5.0 * twist)  # large enough to saturate some of them
        qp.set(ctl.ctx.aux_share, ctl.ctx.twist_share, rate, ctl._lb, ctl._ub, _yaw_row(ctl))
        np.testing.assert_allclose(qp.solve(), qp.solve_reference(), atol=1e-8)


def _random_qp(rng, hard):
    """An allocation QP of random shares, bounds, yaw row and rate: each leg's rate bounds
    ``[-b, b']`` around zero, the yaw row wide open in half of them."""
    qp = AllocationQP(hard=hard)
    w, u = rng.normal(size=6) * 0.5, rng.normal(size=6) * 0.12
    lb = -rng.uniform(0.05, 0.6, 7)
    ub = rng.uniform(0.05, 0.6, 7)
    yaw = (rng.normal(), 0.1 * rng.normal(), -rng.uniform(0.01, 0.3), rng.uniform(0.01, 0.3))
    if rng.random() < 0.5:
        yaw = (yaw[0], yaw[1], -1e9, 1e9)
    qp.set(w, u, rng.normal() * (0.3 if hard else 1.0), lb, ub, yaw)
    return qp


def _kkt(qp, x, y, z):
    """Stationarity of proxsuite's Lagrangian at ``x`` and the multipliers' signs and
    complementarity: ``H x + g + A^T y + C^T z[:1] + z[1:] = 0``, a multiplier positive only at its
    upper bound, negative only at its lower."""
    np.testing.assert_allclose(qp.H @ x + qp.g + qp.A.T @ y + qp.C.T @ z[:1] + z[1:], 0.0, atol=1e-12)
    np.testing.assert_allclose(qp.A @ x, 0.0, atol=1e-12)
    for m, v, lo, hi in [(z[0], qp.C[0] @ x, qp.l[0], qp.u[0])] + list(zip(z[1:], x, qp.lb, qp.ub, strict=True)):
        assert lo - 1e-12 <= v <= hi + 1e-12
        assert m <= 0.0 or abs(v - hi) < 1e-9, (m, v, hi)
        assert m >= 0.0 or abs(v - lo) < 1e-9, (m, v, lo)


@pytest.mark.parametrize("hard", [False, True])
def test_a_met_command_is_solved_in_closed_form_as_daqp_solves_it(hard):
    """Every tick the closed form takes is the QP's optimum: its multipliers satisfy the KKT
    conditions, and DAQP (an independent active-set method) finds the same point. The ticks it
    leaves to proxsuite are exactly those whose optimum shrinks the command; the met ones include
    each bound that can clamp the aux rate (its box, a leg, the yaw row)."""
    rng = np.random.default_rng(7)
    met, clamps, left, failed = 0, set(), 0, 0
    for _ in range(600):
        qp = _random_qp(rng, hard)
        x, y, z = np.zeros(8), np.zeros(qp.n_eq), np.zeros(9)
        ok = _k.qp_met(qp.H, qp.g, qp.A, qp.lb, qp.ub, qp.C, qp.l[0], qp.u[0], hard, x, y, z)
        ours, ref = qp.solve(), qp.solve_reference()
        if ref is None:
            assert ours is None and not ok
            continue
        if ours is None:  # proxsuite's, cold-started on a random problem: a few in 600 called infeasible
            assert not ok
            failed += 1
            continue
        np.testing.assert_allclose(ours, ref, atol=1e-8)
        assert (qp.status == MET) == ok
        if ok:
            met += 1
            _kkt(qp, x, y, z)
            np.testing.assert_array_equal(ours, x)
            clamps |= {k for k, m in enumerate(z) if k != 8 and m != 0.0}
        else:
            left += 1
            assert ref[7] < 1.0 - 1e-9  # every optimum that meets the command is the closed form's
    assert met > 150 and left > 50 and failed <= 6, (met, left, failed)
    if not hard:
        assert {0, 1} <= clamps and clamps & set(range(2, 8)), clamps  # yaw row, aux box, a leg


def test_a_met_command_that_a_clamp_makes_worth_shrinking_goes_to_proxsuite():
    """s = 1 is feasible, but the aux rate's target lies far past the bound of a leg whose room
    grows as s shrinks: the optimum gives up some of the command (W_s does not dominate a rate
    error of 1e4), and the closed form must not claim s = 1."""
    qp = AllocationQP(hard=False)
    w = np.array([0.01, 0, 0, 0, 0, 0])
    u = np.array([-0.3, 0.01, 0.01, 0.01, 0.01, 0.01])
    qp.set(w, u, 1e4, np.full(7, -0.5), np.concatenate([[1e3], np.full(6, 0.5)]))
    x, y, z = np.zeros(8), np.zeros(6), np.zeros(9)
    assert not _k.qp_met(qp.H, qp.g, qp.A, qp.lb, qp.ub, qp.C, qp.l[0], qp.u[0], False, x, y, z)
    assert x[7] == 1.0 and x[1] == pytest.approx(-0.5)  # (s = 1 with the leg at its bound was feasible)
    ref = qp.solve_reference()
    assert ref[7] < 0.99
    np.testing.assert_allclose(qp.solve(), ref, atol=1e-7)
    assert qp.status != MET


@pytest.mark.parametrize("strategy", ["workspace", "joint-cost", "pinv"])
def test_a_tick_within_reach_is_the_closed_forms_and_a_tick_beyond_it_proxsuites(platform, strategy):
    """The controller's own ticks: a smooth command within reach is met on every tick (s = 1),
    each QP solved in closed form; a command far past the limits is shrunk on every tick, each QP
    solved by proxsuite."""
    ctl = Controller(platform, strategy, 4e-3)
    statuses = []
    for k in range(300):
        t = k * 4e-3
        twist = np.array([0.1 * math.cos(t), 0.05 * math.sin(t), 0.02 * math.sin(2 * t), 0.0, 0.0, 0.05 * math.cos(t)])
        saturated, s, _ = ctl.tick(twist)
        statuses.append(ctl.qp.status)
        assert not saturated and s == 1.0
    assert set(statuses) == {MET}
    far = Controller(platform, strategy, 4e-3)
    for _ in range(50):
        saturated, s, _ = far.tick(np.array([50.0, 20.0, 0.0, 0.0, 0.0, 5.0]))
        assert saturated and far.qp.status != MET


def test_the_plate_yaw_limit_is_a_qp_constraint(rotary):
    """At the yaw limit, a command to yaw further is refused by the QP itself, not by the check."""
    ctl = Controller(rotary, "workspace", 1e-3, offset=[0, 0, 0, 0, 0, rotary.yaw_limit - 1e-4])
    res = ctl.step_twist([0, 0, 0, 0, 0, 0.5])  # the aux can take it: the plate must not
    assert not res.saturated and abs(res.plat_offset[5]) <= rotary.yaw_limit + 1e-12
    assert res.aux_rate > 0.4


def test_saturated_qp_keeps_the_direction(slide):
    ctl = _ctx(slide, np.zeros(6), 0.0, np.array([50.0, 20.0, 0, 0, 0, 0]))
    qp = AllocationQP(hard=False)
    c = ctl.ctx
    qp.set(c.aux_share, c.twist_share, 0.0, ctl._lb, ctl._ub)
    z = qp.solve()
    assert 0 < z[7] < 1
    np.testing.assert_allclose(z[1:7] + z[0] * c.aux_share, z[7] * c.twist_share, atol=1e-9)
    assert (z[1:7] <= ctl._ub[1:] + 1e-9).all() and (z[1:7] >= ctl._lb[1:] - 1e-9).all()


def test_pinv_is_eq2(platform):
    for off, aux, twist, _ in _cases(platform, n=10, seed=2):
        ctl = _ctx(platform, off, aux, twist, "pinv")
        J7 = payload_jacobian(platform, aux, ctl.p, ctl.R)
        expected = (np.linalg.pinv(J7) @ twist)[0]
        assert math.isclose(ctl.strategy.rate(ctl.ctx), expected, abs_tol=1e-10)
        # weighted: W^-1 J^T (J W^-1 J^T)^-1 t
        ctl.strategy.aux_weight = 4.0
        Winv = np.diag([0.25] + [1.0] * 6)
        expected_w = (Winv @ J7.T @ np.linalg.solve(J7 @ Winv @ J7.T, twist))[0]
        assert math.isclose(ctl.strategy.rate(ctl.ctx), expected_w, abs_tol=1e-10)


def test_equal_takes_half_the_aux_axis_motion(slide, rotary):
    ctl = _ctx(slide, np.zeros(6), 0.0, np.array([0.3, 0.1, 0, 0, 0, 0.2]), "equal")
    assert ctl.strategy.rate(ctl.ctx) == pytest.approx(0.15)
    ctl = _ctx(rotary, np.zeros(6), 0.0, np.array([0.3, 0.1, 0, 0, 0, 0.2]), "equal")
    assert ctl.strategy.rate(ctl.ctx) == pytest.approx(0.1)


def test_joint_cost_gradient_is_eq7_by_finite_differences(slide):
    """e = dC/dx with the aux moving opposite to the hexapod (payload held)."""
    from rss_pin.platform.kinematics import leg_lengths

    ctl = _ctx(slide, [0.2, -0.1, 0.05, 0.05, 0, 0.1], 1.0, np.zeros(6), "joint-cost")
    strat = ctl.strategy
    l0 = strat.l0

    def C(dx):
        L = leg_lengths(slide, ctl.p + [dx, 0, 0], ctl.R)
        return ((L - l0) ** 2).sum() + 0.30 * (ctl.aux - dx) ** 2

    h = 1e-6
    assert math.isclose(strat.gradient(ctl.ctx), (C(h) - C(-h)) / (2 * h), rel_tol=1e-6)


def test_pd_integrator_is_critically_damped():
    pd = PDIntegrator(1000.0, 500.0)
    assert math.isclose(pd.kd, 2 * math.sqrt(1000.0 * 500.0))
    # closed loop e'' = -(Kd e' + Kp e)/M: critically damped, no overshoot
    x, dt = 0.0, 1e-3
    for _ in range(20000):
        v = pd.update(1.0 - x, dt)
        x += v * dt
        assert x < 1.0 + 1e-3
    assert abs(1.0 - x) < 1e-3


def test_strategy_registry():
    assert set(STRATEGIES) == {"equal", "pinv", "workspace", "workspace-approx", "joint-cost", "barrier-cost"}
    with pytest.raises(ValueError, match="unknown strategy 'best'"):
        make_strategy("best")
