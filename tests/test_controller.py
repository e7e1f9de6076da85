"""The control tick: velocity conserved, limits never passed, the paper's experiments reproduced."""

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rss_pin import NonFiniteInputError, UnreachablePoseError, aux_interval, load_platform
from rss_pin.allocation.controller import Controller
from rss_pin.allocation.sim import run
from rss_pin.solvers import STRATEGIES

SOFT_AND_HARD = sorted(STRATEGIES)


def _smooth_command(k, dt, P):
    t = k * dt
    return np.array([0.15 * math.sin(0.7 * t), 0.1 * math.cos(0.5 * t), 0.05 * math.sin(0.9 * t),
                     0.05 * math.sin(0.4 * t), 0.05 * math.cos(0.3 * t), 0.1 * math.sin(0.6 * t)])


@pytest.mark.parametrize("strategy", SOFT_AND_HARD)
def test_payload_twist_equals_the_command_on_unsaturated_ticks(platform, strategy):
    dt = 1e-3
    ctl = Controller(platform, strategy, dt, aux=0.3 * platform.aux.upper)
    unsat = 0
    for k in range(1500):
        p0, R0 = ctl.pw.copy(), ctl.Rw.copy()
        cmd = _smooth_command(k, dt, platform)
        res = ctl.step_twist(cmd)
        if res.saturated:
            continue
        unsat += 1
        assert res.scale == 1.0
        np.testing.assert_allclose((res.ee_position - p0) / dt, cmd[:3], rtol=0, atol=1e-9)
        np.testing.assert_allclose(pin.log3(res.ee_rotation @ R0.T) / dt, cmd[3:], rtol=0, atol=1e-9)
    assert unsat > 1400


def test_impulse_workspace_settles_on_the_equal_ratio_split(slide):
    log = run(slide, "impulse", "workspace", dt=1e-3)
    m = log.metrics
    assert m["drift_position"] <= 1e-4 and m["drift_rotation"] <= 1e-6  # payload held through the transient
    assert m["settling_time"] is not None and m["settling_time"] < 10.0
    t, e = log.column("t"), np.abs(log.column("e"))
    assert (e[t >= m["settling_time"]] <= 0.005).all()
    # analytic split: a + x = 2.0 (payload held) and (x - lo)/(hi - lo) = (a - a_lo)/(a_hi - a_lo),
    # [lo, hi] the hexapod's exact x interval at neutral y, z, R (independent of x)
    iv = aux_interval(slide, slide.neutral_position, slide.neutral_rotation)
    a_lo, a_hi, X = slide.aux.lower, slide.aux.upper, 2.0
    k = (iv.hi - iv.lo) / (a_hi - a_lo)
    a_star = (X - iv.lo + k * a_lo) / (1 + k)
    assert abs(log.column("aux")[-1] - a_star) < 2e-3
    assert abs(log.column("plat_x")[-1] - (X - a_star)) < 2e-3


def test_const_velocity_workspace_reaches_the_combined_range_and_equal_does_not(slide):
    ws = run(slide, "const-velocity", "workspace", dt=2e-3, check_fk=False).metrics
    eq = run(slide, "const-velocity", "equal", dt=2e-3, check_fk=False).metrics
    assert ws["reach_fraction"] >= 0.99
    assert ws["min_leg_margin"] >= 0.005 - 1e-9
    # equal split: the hexapod runs out at its x bound with the aux at the same offset, so the
    # reach is about 2 x_hi of the combined 3.0 + x_hi (the margin takes a little off x_hi)
    iv = aux_interval(slide, slide.neutral_position, slide.neutral_rotation)
    assert eq["reach"] == pytest.approx(2 * iv.hi, abs=0.03)
    assert eq["reach_fraction"] == pytest.approx(2 * iv.hi / (3.0 + iv.hi), abs=0.01)
    assert eq["reach_fraction"] < ws["reach_fraction"] - 0.3


def test_barrier_cost_beats_joint_cost_on_the_sweeps(slide, rotary):
    """Fig. 9, at the paper's 250 Hz. With the strategies imposed as in the paper, joint-cost loses
    reach in y and z and barrier-cost does not. Followed softly, the QP's priority on the command
    already recovers the y reach for every strategy; z still separates them."""
    for P in (slide, rotary):
        for scen in ("sweep-y", "sweep-z"):
            jc = run(P, scen, "joint-cost", dt=4e-3, check_fk=False, impose=True).metrics["reach"]
            bc = run(P, scen, "barrier-cost", dt=4e-3, check_fk=False, impose=True).metrics["reach"]
            assert bc > 1.04 * jc, (P.name, scen, bc, jc)
    jc = run(slide, "sweep-z", "joint-cost", dt=4e-3, check_fk=False).metrics["reach"]
    bc = run(slide, "sweep-z", "barrier-cost", dt=4e-3, check_fk=False).metrics["reach"]
    assert bc > 1.1 * jc
    jc = run(slide, "sweep-y", "joint-cost", dt=4e-3, check_fk=False).metrics["reach"]
    bc = run(slide, "sweep-y", "barrier-cost", dt=4e-3, check_fk=False).metrics["reach"]
    assert bc >= jc - 1e-6


def test_non_finite_command_raises_and_nothing_moves(slide):
    ctl = Controller(slide, "workspace", 1e-3)
    before = (ctl.aux, ctl.pw.copy())
    with pytest.raises(NonFiniteInputError):
        ctl.step_twist([0, np.nan, 0, 0, 0, 0])
    assert ctl.aux == before[0] and (ctl.pw == before[1]).all()


def test_start_out_of_reach_is_refused(slide):
    with pytest.raises(UnreachablePoseError, match="aux position"):
        Controller(slide, "equal", 1e-3, aux=3.5)
    with pytest.raises(UnreachablePoseError):
        Controller(slide, "equal", 1e-3, offset=[0, 0, 1.5, 0, 0, 0])


def test_wrench_drives_the_zero_g_spacecraft(slide):
    ctl = Controller(slide, "workspace", 1e-3)
    m = ctl.spacecraft.mass
    for _ in range(1000):
        res = ctl.step(operator_input=[10.0, 0, 0, 0, 0, 0])
    # 1 s of 10 N on the centre of mass: v = F/m t, x = F/(2m) t^2 (exact ZOH)
    assert res.twist[0] == pytest.approx(10.0 / m, rel=1e-9)
    assert res.ee_position[0] - ctl.platform.carriage_placement.translation[0] == pytest.approx(
        0.5 * 10.0 / m * 1.0 ** 2 + 0.0, rel=1e-6, abs=1e-3)


def test_sensor_wrench_is_moved_to_the_centre_of_mass(slide):
    """A force through the centre of mass pushes without turning; the same force offset turns."""
    ctl = Controller(slide, "workspace", 1e-3, com=(0.0, 0.0, 0.3))
    S = slide.sensor_placement
    # at neutral {S} axes are the world's; the centre of mass is 0.3 - 0.1 = 0.2 m above {S}
    r_com_S = np.array([0.0, 0.0, 0.3]) - S.translation
    f = np.array([5.0, 0.0, 0.0])
    tau_S = np.cross(r_com_S, f)  # the torque about {S} of a force acting through the CoM
    for _ in range(200):
        res = ctl.step(wrench=np.concatenate([f, tau_S]))
    assert np.abs(res.twist[3:]).max() < 1e-12
    assert res.twist[0] == pytest.approx(5.0 / ctl.spacecraft.mass * 0.2, rel=1e-9)
    ctl = Controller(slide, "workspace", 1e-3, com=(0.0, 0.0, 0.3))
    for _ in range(200):
        res = ctl.step(wrench=np.concatenate([f, np.zeros(3)]))  # through {S}: 0.2 m below the CoM
    Iyy = ctl.spacecraft.M[4, 4]
    assert res.twist[4] == pytest.approx(-0.2 * 5.0 / Iyy * 0.2, rel=1e-6)


def test_rigid_body_spacecraft_drives_the_controller(rotary):
    from rss_pin.allocation.spacecraft import RigidBodySpacecraft

    sc = RigidBodySpacecraft(1e-3)
    ctl = Controller(rotary, "barrier-cost", 1e-3, spacecraft=sc)
    for _ in range(500):
        res = ctl.step(operator_input=[0, 0, 0, 0, 0, 20.0])  # a yaw torque
    assert res.twist[5] == pytest.approx(20.0 * 0.5 / sc.inertia[2, 2], rel=1e-9)
    saturated = 0
    for _ in range(3000):
        res = ctl.step(operator_input=[0, 0, 0, 0, 0, 2000.0])  # far past what the platform can follow
        saturated += res.saturated
        assert np.isfinite(res.legs).all() and abs(res.plat_offset[5]) <= rotary.yaw_limit + 1e-12
        if res.saturated:  # an inelastic stop: the spacecraft keeps only what the platform did
            assert sc.omega()[2] == pytest.approx(res.twist[5], abs=1e-9)
    assert saturated > 0


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(strategy=st.sampled_from(SOFT_AND_HARD), rotary=st.booleans(), seed=st.integers(0, 2**31 - 1),
       scale=st.sampled_from([1e-3, 0.1, 1.0, 10.0, 1e6]), edge=st.booleans())
def test_hostile_commands_never_pass_a_limit(slide, rotary_platform, strategy, rotary, seed, scale, edge):
    """400 ticks per example (10^4 in all) of random, huge and reversing commands, from random
    starts anywhere in the workspace (near its edges too)."""
    from conftest import random_reachable

    P = rotary_platform if rotary else slide
    rng = np.random.default_rng(seed)
    # from the edge of the workspace (no margin: the strokes themselves), or from neutral keeping 5 mm
    off = random_reachable(P, 1, seed=seed % 1000, scale=(0.6, 0.6, 0.4, 0.4, 0.4, 0.8))[2][0] if edge else None
    margin = 0.0 if edge else 0.005
    ctl = Controller(P, strategy, 2e-3, aux=rng.uniform(0.9 * P.aux.lower, 0.9 * P.aux.upper), offset=off,
                     margin=margin)
    L_prev = ctl.ctx.lengths.copy()
    for k in range(400):
        cmd = rng.normal(size=6) * scale * (1 if (k // 37) % 2 else -1)
        res = ctl.step_twist(cmd)
        L = res.legs
        assert np.isfinite(L).all() and np.isfinite(res.ee_position).all() and math.isfinite(res.aux)
        assert (L >= P.length_min + margin - 1e-9).all() and (L <= P.length_max - margin + 1e-9).all()
        assert (np.abs(L - L_prev) <= P.leg_velocity * 2e-3 * (1 + 1e-9)).all()
        assert P.aux.lower <= res.aux <= P.aux.upper
        assert abs(res.aux_rate) <= P.aux.velocity
        assert 0.0 <= res.scale <= 1.0
        L_prev = L.copy()


def test_saturated_ticks_at_the_band_take_one_qp_and_the_whole_step(slide):
    """Far beyond reach (the aux at its speed, a leg at its margin band), each tick is one QP whose
    step the exact check takes: the second-order difference of the exact legs from the QP's linear
    ones is predicted from the last ticks, so no tick re-solves or backtracks -- a backtrack would
    halve the scale -- and no leg leaves the band by more than the QP's tolerance."""
    dt = 1e-3
    ctl = Controller(slide, "workspace", dt, aux=-1.0)
    solves = []
    solve = ctl.qp.solve
    ctl.qp.solve = lambda **kw: (solves.append(1), solve(**kw))[1]
    band = slide.length_max - ctl.margin
    scales = []
    for k in range(1200):
        t = k * dt
        res = ctl.step_twist(np.array([50.0, 20.0 * math.sin(t), 0.0, 0.0, 0.0, 5.0]))
        assert res.saturated and (res.legs <= band + 1e-9).all()
        if k >= 100:
            scales.append(res.scale)
    # one QP a tick, but for the first (no difference measured yet) and the few where another leg
    # reaches its band (the scale then drops at once: a wall, not a halving)
    jumps = int((np.abs(np.diff(scales)) > 0.01 * np.asarray(scales[1:])).sum())
    assert len(solves) <= 1200 + 3 and jumps <= 3
    assert (band - res.legs).min() < 1e-6  # at the band
    assert min(scales) > 0.01


@pytest.fixture(scope="module")
def rotary_platform(rotary):
    return rotary


@pytest.mark.parametrize("kw,field", [
    ({"speed_margin": float("nan")}, "speed_margin"), ({"speed_margin": -1.0}, "speed_margin"),
    ({"speed_margin": 10.0}, "speed_margin"), ({"margin": float("nan")}, "margin"),
    ({"margin": 5.0}, "margin"), ({"dt": 0.0}, "dt")])
def test_nonsense_settings_are_refused(kw, field):
    # each of these used to build a controller that silently never moved
    from rss_pin import load_platform
    from rss_pin.errors import OutOfRangeError

    args = {"dt": 1e-3, **kw}
    dt = args.pop("dt")
    with pytest.raises(OutOfRangeError) as err:
        Controller(load_platform("slide"), "workspace", dt, **args)
    assert err.value.field == field


ACCEL = np.r_[1.0, [4.0] * 6]
JERK = np.r_[10.0, [40.0] * 6]


def _rates(ctl, prev):
    return (np.r_[ctl.aux, ctl.ctx.lengths] - prev) / ctl.dt


def test_acceleration_limits_hold_and_the_command_is_met_once_reachable(slide):
    """A step in the command: the payload's twist ramps (scaled, flagged saturated) no faster than
    every axis may accelerate, then equals the command exactly; each tick's rates within a dt of
    the last."""
    dt = 4e-3
    ctl = Controller(slide, "workspace", dt, acceleration=ACCEL, jerk=JERK)
    cmd = np.array([0.1, 0.2, 0.1, 0.0, 0.0, 0.05])
    q = np.r_[ctl.aux, ctl.ctx.lengths]
    v = np.zeros(7)
    scales = []
    for _ in range(150):
        res = ctl.step_twist(cmd)
        v_new = _rates(ctl, q)
        assert (np.abs(v_new - v) <= ACCEL * dt * (1 + 1e-6) + 1e-12).all()
        q, v = np.r_[ctl.aux, ctl.ctx.lengths], v_new
        scales.append(res.scale)
    scales = np.asarray(scales)
    full = int(np.argmax(scales == 1.0))
    assert scales[0] < 0.2 and 5 < full < 60 and (np.diff(scales[: full + 1]) > 0).all()  # a ramp, no jump
    assert (scales[full:] == 1.0).all()
    np.testing.assert_allclose(res.twist, cmd, atol=1e-12)


def test_acceleration_limits_brake_a_leg_before_its_band(slide):
    """Driven up hard, the platform's legs slow down in time: none passes its margin band, none
    decelerates faster than its limit, and they come to rest at the band."""
    dt = 4e-3
    ctl = Controller(slide, "workspace", dt, acceleration=ACCEL, jerk=JERK, aux=-2.9)
    q = np.r_[ctl.aux, ctl.ctx.lengths]
    v = np.zeros(7)
    band = slide.length_max - ctl.margin
    for _ in range(1500):
        ctl.step_twist(np.array([0.0, 0.0, 0.6, 0.0, 0.0, 0.0]))
        v_new = _rates(ctl, q)
        assert (np.abs(v_new - v) <= ACCEL * dt * (1 + 1e-6) + 1e-12).all()
        q, v = np.r_[ctl.aux, ctl.ctx.lengths], v_new
        assert (ctl.ctx.lengths <= band + 1e-9).all()
    assert np.abs(v).max() < 1e-3 and (band - ctl.ctx.lengths).min() < 0.01  # at rest, at the band


def test_acceleration_limits_off_change_nothing(slide):
    a, b = Controller(slide, "workspace", 4e-3), Controller(slide, "workspace", 4e-3, acceleration=ACCEL * 1e9)
    for k in range(200):
        cmd = np.array([0.05 * math.sin(0.02 * k), 0.02, 0.0, 0.0, 0.0, 0.01])
        ra, rb = a.step_twist(cmd), b.step_twist(cmd)
        np.testing.assert_allclose(rb.legs, ra.legs, atol=1e-12)
        assert ra.aux == pytest.approx(rb.aux, abs=1e-12)


@pytest.mark.parametrize("kw", [{"acceleration": [1.0] * 6}, {"acceleration": [0.0] + [1.0] * 6},
                                {"acceleration": [float("nan")] * 7}, {"jerk": [-1.0] * 7}])
def test_bad_acceleration_limits_are_refused(slide, kw):
    from rss_pin.errors import RssPinError

    with pytest.raises(RssPinError):
        Controller(slide, "workspace", 4e-3, **kw)


@pytest.mark.parametrize("name", ["slide", "rotary"])
@pytest.mark.parametrize("dt", [1e-3, 4e-3])
def test_acceleration_limits_hold_under_violent_commands(name, dt):
    """Random commands far beyond the limits, changed abruptly every 150 ticks: every tick's exact
    rates (from the positions) within a dt of the last at the true limits -- the QP's linear rates
    and the exact step's differ at second order, which the bounds and the brake take into account.
    The one exception allowed is a dead stop where even braking would pass a joint's cone or the
    plate's yaw limit (not in the QP, checked exactly): the runtime's gate then holds the lab."""
    P = load_platform(name)
    stops = 0
    for seed in range(2):
        rng = np.random.default_rng(seed)
        ctl = Controller(P, "workspace", dt, acceleration=ACCEL, jerk=JERK)
        q, v = np.r_[ctl.aux, ctl.ctx.lengths], np.zeros(7)
        for k in range(1500):
            if k % 150 == 0:
                cmd = rng.normal(size=6) * np.r_[0.4, 0.4, 0.3, 0.3, 0.3, 0.3]
            ctl.step_twist(cmd)
            r = _rates(ctl, q)
            if not r.any() and v.any():
                stops += 1
            else:
                assert (np.abs(r - v) <= ACCEL * dt * (1 + 1e-9)).all(), (seed, k, np.abs(r - v) / (ACCEL * dt))
            q, v = np.r_[ctl.aux, ctl.ctx.lengths], r
    assert stops <= 1


def test_qp_feasibility_check_agrees_with_an_lp():
    """The allocation QP's feasibility, decided before proxsuite runs, against scipy's HiGHS on
    the same rows (the least uniform violation ``t`` of ``G x <= h + t``): random problems, half
    with rate bounds away from zero as the acceleration limits make them."""
    from scipy.optimize import linprog

    from rss_pin import _kernels as _k
    from rss_pin.solvers.qp import AllocationQP

    rng = np.random.default_rng(5)
    agree = 0
    for trial in range(400):
        hard = trial % 4 == 0
        qp = AllocationQP(hard)
        w, u = rng.normal(size=6) * 0.3, rng.normal(size=6) * 0.5
        centre = rng.normal(size=7) * (0.3 if trial % 2 else 0.0)
        half = rng.uniform(0.002, 0.5, 7)
        qp.set(w, u, rng.normal() * 0.3, centre - half, centre + half, (0.1, 0.2, -0.3, 0.3))
        G, h = [], []
        G += [[1, 0], [-1, 0]]
        h += [qp.ub[0], -qp.lb[0]]
        for i in range(6):
            row = [-qp.A[i, 0], -qp.A[i, 7]]
            G += [row, [-row[0], -row[1]]]
            h += [qp.ub[1 + i], -qp.lb[1 + i]]
        G += [[0, 1], [0, -1], [qp.C[0, 0], qp.C[0, 7]], [-qp.C[0, 0], -qp.C[0, 7]]]
        h += [1.0, 0.0, qp.u[0], -qp.l[0]]
        eq = dict(A_eq=[[qp.A[6, 0], qp.A[6, 7], 0.0]], b_eq=[0.0]) if hard else {}  # a' = rate s, exactly
        G, h = np.array(G, float), np.array(h, float)
        lp = linprog([0, 0, 1], A_ub=np.c_[G, -np.ones(len(h))], b_ub=h, bounds=[(None, None)] * 3, method="highs",
                     **eq)
        t = lp.x[2]
        ours = _k.qp_feasible(qp.A, qp.lb, qp.ub, qp.C, qp.l[0], qp.u[0], hard, 1e-9)
        if t <= -1e-7 or t >= 1e-5:  # clear either way (the check's tolerance is relative)
            assert ours == (t < 0), (trial, t)
            agree += 1
        # and the QP itself: refused at once when infeasible, solved (DAQP agreeing) when not
        z = qp.solve()
        if t >= 1e-5:
            assert z is None
        elif t <= -1e-4:
            zr = qp.solve_reference()
            assert z is not None and zr is not None and abs(z[7] - zr[7]) < 1e-6
    assert agree > 300


def test_the_state_is_read_only_and_its_arrays_live(slide):
    """The state a controller shows is its own: ``aux``, ``pw``, ``Rw``, ``p``, ``R`` cannot be
    assigned, nor their arrays written (a change there would not reach its tick); the arrays are
    live views -- the next tick moves them -- while a TickResult keeps its tick's copies."""
    ctl = Controller(slide, "workspace", 1e-3, aux=-1.0)
    for name in ("aux", "pw", "Rw", "p", "R"):
        with pytest.raises(AttributeError):
            setattr(ctl, name, getattr(ctl, name))
    with pytest.raises(ValueError, match="read-only"):
        ctl.pw[0] = 1.0
    view = ctl.pw
    res = ctl.step_twist(np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0]))
    kept = res.ee_position.copy()
    ctl.step_twist(np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0]))
    assert view is ctl.pw and view[0] == pytest.approx(kept[0] + 0.1e-3, abs=1e-12)
    np.testing.assert_array_equal(res.ee_position, kept)
    np.testing.assert_array_equal(ctl.joints, np.r_[ctl.aux, ctl.ctx.lengths])
