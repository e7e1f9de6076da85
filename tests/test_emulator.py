"""The emulated lab against analytic cases: weight, contact law, delay."""

import numpy as np
import pinocchio as pin
import pytest

from rss_pin.errors import OutOfRangeError
from rss_pin.platform.kinematics import leg_lengths
from rss_pin.simulator.contact import ContactLaw
from rss_pin.simulator.emulator import EmulatedLab
from rss_pin.simulator.lab import load_lab
from rss_pin.zerog.payload import GRAVITY

LAW = ContactLaw(1e5, 600.0)


@pytest.fixture(scope="module")
def lab():
    return load_lab()


def _joints(side, aux, dx=0.0, rpy=(0.0, 0.0, 0.0)):
    P = side.platform
    p, R = P.pose_from_offset([dx, 0, 0, *rpy])
    return np.concatenate([[aux], leg_lengths(P, p, R)])


def _at_rest(em, lab, aux_chaser, rpy=(0.0, 0.0, 0.0)):
    for s, aux in (("chaser", aux_chaser), ("target", 0.0)):
        q = _joints(lab.side(s), aux, rpy=rpy)
        em.start(s, [-0.008, -0.004, 0.0], [q] * 3)
    em.sample(-0.004)


@pytest.mark.parametrize("rpy", [(0.0, 0.0, 0.0), (0.3, -0.2, 0.4)])
def test_a_static_payload_reads_its_weight(lab, rpy):
    em = EmulatedLab(lab, LAW)
    _at_rest(em, lab, 0.0, rpy)
    smp = em.sample(0.0)
    for s in ("chaser", "target"):
        side = lab.side(s)
        T_LS = smp.truth["poses"][s] * side.platform.sensor_placement
        hw = side.hardware
        f = hw.mass * T_LS.rotation.T @ GRAVITY  # Eq. 15, no bias
        np.testing.assert_allclose(smp.wrench[s][:3], f, atol=1e-8)
        np.testing.assert_allclose(smp.wrench[s][3:], np.cross(hw.com, f), atol=1e-8)
    assert smp.truth["contact_force"] == 0.0


def test_contact_force_is_the_law_at_the_reached_poses(lab):
    em = EmulatedLab(lab, LAW)
    # the chaser's aux 1 mm past first contact (tip at lab x = aux, face at 1.80), then moving in at 20 mm/s
    aux0 = 1.8 + 1e-3
    v = 0.02
    q0 = _joints(lab.chaser, aux0)
    history = {"chaser": [q0 - np.r_[2 * 0.004 * v, np.zeros(6)], q0 - np.r_[0.004 * v, np.zeros(6)], q0],
               "target": [_joints(lab.target, 0.0)] * 3}
    for s in history:
        em.start(s, [-0.008, -0.004, 0.0], history[s])
    em.sample(-0.004)
    smp = em.sample(0.0)
    assert smp.truth["penetration"] == pytest.approx(1e-3, abs=1e-9)
    assert smp.truth["contact_force"] == pytest.approx(1e5 * 1e-3 + 600.0 * v, rel=1e-6)
    # equal and opposite along lab x, read by both sensors (their {S} axes: slide as {L}, rotary turned 180 deg)
    em0 = EmulatedLab(lab, LAW)
    for s in ("chaser", "target"):
        em0.start(s, [-0.008, -0.004, 0.0], history[s])
    em0.sample(-0.004)
    free = em0.sample(0.0, contact=False)
    dF_c = smp.wrench["chaser"] - free.wrench["chaser"]
    dF_t = smp.wrench["target"] - free.wrench["target"]
    assert dF_c[0] == pytest.approx(-smp.truth["contact_force"], rel=1e-9)
    assert dF_t[0] == pytest.approx(-smp.truth["contact_force"], rel=1e-9)  # the target's {S} x is lab -x


def test_a_moving_payload_reads_pinocchios_rnea_at_the_reached_motion(lab):
    """Turning and sliding, each sensor reads its hardware's RNEA (Pinocchio, on the one-body model)
    at the plate's motion that the reached poses show: the body twist over the last sample
    (``pin.log6``) and its change."""
    from rss_pin.zerog.payload import Compensator

    em = EmulatedLab(lab, LAW)
    dt = 0.004
    t = np.arange(-3, 60) * dt
    for s in ("chaser", "target"):
        aux = (lambda tt: 0.3 * np.sin(2 * tt)) if s == "chaser" else (lambda tt: 0.8 * tt)
        q = [_joints(lab.side(s), aux(tt), dx=0.03 * np.sin(4 * tt), rpy=(0.1 * np.sin(3 * tt), 0.05, 0.2 * tt))
             for tt in t]
        em.start(s, t, q)
    prev, moving = {}, 0
    for k in range(40):
        smp = em.sample(k * dt)
        for s in ("chaser", "target"):
            side = lab.side(s)
            T = side.T_L0.inverse() * smp.truth["poses"][s]  # T_0P
            if s in prev:
                T0, v0 = prev[s]
                v = pin.log6(T0.actInv(T)).vector / dt
                if k >= 2:
                    comp = Compensator(side.hardware, side.platform.sensor_placement)
                    F = comp.dynamic_wrench(T.rotation, v, (v - v0) / dt)  # pin.rnea
                    np.testing.assert_allclose(smp.wrench[s], F, atol=1e-8)
                    moving += np.abs(v).max() > 0.05
                prev[s] = (T, v)
            else:
                prev[s] = (T, np.zeros(6))
    assert moving > 60


def test_a_sensor_sampled_at_irregular_times_reads_the_true_acceleration(lab):
    """The network lab samples when its clock says, not on a grid: the hardware's inertia at a
    constant acceleration of the slide's aux reads m a whatever the intervals (1 to 6 ms here),
    where the twists' change over the last interval alone would read up to 3.5x."""
    from rss_pin.zerog.payload import FastCompensator

    em = EmulatedLab(lab, LAW)
    acc = 0.8  # m/s^2 along the track
    knots = np.arange(-20, 3000) * 1e-4
    side = lab.chaser
    em.start("chaser", knots, [_joints(side, 0.5 * acc * max(tt, 0.0) ** 2 - 0.5) for tt in knots])
    em.start("target", [0.0], [_joints(lab.target, 0.0)])
    rng = np.random.default_rng(7)
    t = 0.005
    comp = FastCompensator(side.hardware, side.platform.sensor_placement)
    P = side.platform
    a_0 = np.r_[P.aux.axis * acc, np.zeros(3)]  # the plate's acceleration in {0}
    for k in range(40):
        smp = em.sample(t)
        R = (side.T_L0.inverse() * smp.truth["poses"]["chaser"]).rotation
        if k >= 2:
            a_body = np.r_[R.T @ a_0[:3], np.zeros(3)]
            np.testing.assert_allclose(smp.wrench["chaser"], comp.dynamic_wrench(R, np.zeros(6), a_body), atol=2e-6)
        t += rng.choice([1e-3, 6e-3])


def test_a_delay_shifts_the_reached_motion_by_exactly_itself(lab):
    dt, delay = 0.004, 0.010  # not a multiple of the tick
    labs = [EmulatedLab(lab, LAW, delay=0.0), EmulatedLab(lab, LAW, delay=delay)]
    t = np.arange(-10, 200) * dt
    q = np.array([_joints(lab.chaser, 0.1 * np.sin(3 * tt), dx=0.05 * np.sin(5 * tt)) for tt in t])
    for em in labs:
        em.start("chaser", t, q)
        em.start("target", [0.0], [_joints(lab.target, 0.0)])
    for tt in np.linspace(0.02, 0.6, 37):
        a = labs[0].units["chaser"].axes.reached(tt - delay)
        b = labs[1].units["chaser"].axes.reached(tt)
        np.testing.assert_allclose(b, a, atol=1e-12)


def test_servo_lag_is_the_exact_first_order_response(lab):
    em = EmulatedLab(lab, LAW, servo_lag=0.05)
    ax = em.units["chaser"].axes
    q0 = _joints(lab.chaser, 0.0)
    ax.push(-1.0, q0)
    ax.push(0.0, q0)
    q1 = q0 + np.r_[0.01, np.zeros(6)]
    ax.push(1e-9, q1)  # a step
    ax.push(10.0, q1)
    ax.reached(0.0)
    for tt in (0.02, 0.05, 0.2):
        y = ax.reached(tt)
        assert y[0] == pytest.approx(0.01 * (1 - np.exp(-tt / 0.05)), abs=1e-9)


def test_noise_reads_biased_and_quantised(lab):
    em = EmulatedLab(lab, LAW, noise=True, seed=4)
    _at_rest(em, lab, 0.0)
    F = np.array([em.sample(k * 0.004).wrench["chaser"] for k in range(400)])
    clean = EmulatedLab(lab, LAW)
    _at_rest(clean, lab, 0.0)
    F0 = clean.sample(0.0).wrench["chaser"]
    np.testing.assert_allclose(F.mean(axis=0) - F0, em.bias["chaser"], atol=0.06)
    assert np.allclose(F[:, 0] / 0.0625, np.round(F[:, 0] / 0.0625))
    assert 0.2 < (F[:, 0] - F[:, 0].mean()).std() < 0.45


def test_a_starved_drive_extrapolates_its_last_segment_for_a_bounded_time():
    """(the network lab's drives) Past the last target the stream goes on along the last segment
    for ``extrapolate`` seconds, then holds; without it, it holds at once."""
    from rss_pin.simulator.emulator import _Axes

    ax = _Axes(0.0, 0.0)
    ax.push(0.0, np.zeros(7))
    ax.push(1.0, np.ones(7))
    assert ax.stream(1.5)[0][0] == 1.0
    ax.extrapolate = 0.25
    u, r = ax.stream(1.1)
    np.testing.assert_allclose(u, 1.1)
    np.testing.assert_allclose(r, 1.0)  # its slope goes on too ...
    u, r = ax.stream(2.0)
    np.testing.assert_allclose(u, 1.25)
    assert not r.any()  # ... and is none once it holds
    ax.push(2.0, 2 * np.ones(7))
    np.testing.assert_allclose(ax.stream(1.5)[0], 1.5)  # interpolating again


@pytest.mark.parametrize("lag", [0.0, 0.003])
def test_a_drive_behind_its_stream_closes_the_gap_within_its_acceleration_and_never_overshoots(lag):
    """(the network lab's drives) A drive's own profile, limited to ``acc``: handed a step of 5 cm
    it closes the gap at the limit and brakes at half of it -- never past the target, never faster
    in acceleration than ``acc``, there in the time that takes (0.39 s; 0.5 s allowed) and then
    exactly on it. Following a stream that accelerates at a quarter of its limit, starved of
    targets for 24 ms (the loop late: it extrapolates, then the owed ones come at once), it is back
    on the stream exactly within 0.2 s. (A law that only aims to reach the target in one step
    overshoots the step by its whole size and rings at the full acceleration for ever.)"""
    from rss_pin.simulator.emulator import _Axes

    acc, h = 2.0, 1e-3

    def pair(delay, extrapolate):  # the drive and its stream through the lag alone (no profile), fed alike
        ax, free = _Axes(delay, lag), _Axes(delay, lag)
        ax.accel_limit = np.full(7, acc)
        ax.extrapolate = free.extrapolate = extrapolate
        return ax, free

    ax, free = pair(0.0, 0.0)
    for a in (ax, free):  # at rest until 0, the step's target due 1 ms on
        a.push(-1.0, np.zeros(7))
        a.push(0.0, np.zeros(7))
        a.push(h, np.full(7, 0.05))
    t = np.arange(-10, 1200) * h
    q, y = (np.array([a.reached(x)[0] for x in t]) for a in (ax, free))
    assert q.max() <= 0.05 + 1e-12  # no overshoot
    assert np.all(np.diff(q) >= -1e-15)  # nor any turning back
    assert np.abs(np.diff(q, 2)).max() <= acc * h * h * (1 + 1e-9)
    settled = t[np.flatnonzero(np.abs(q - y) > 1e-9)[-1]] + h
    assert 0.3 < settled < 0.5, settled

    ax, free = pair(0.002, 0.02)
    dt, a_ref, gap = 0.004, 0.25 * acc, (0.3, 0.324)

    def x(tt):
        return np.full(7, 0.5 * a_ref * tt**2)

    for a in (ax, free):
        a.push(-dt, x(0.0))
        a.push(0.0, x(0.0))
    k, q, y = 1, [], []
    for tt in np.arange(1, 800) * h:
        # the tick at (k - 1) dt sends the target due at k dt; none in the gap, the owed ones after it
        while (k - 1) * dt <= tt + 1e-12 and not gap[0] <= tt < gap[1]:
            for a in (ax, free):
                a.push(k * dt, x(k * dt))
            k += 1
        q.append(ax.reached(tt)[0])
        y.append(free.reached(tt)[0])
    err = np.abs(np.subtract(q, y))
    assert np.abs(np.diff(q, 2)).max() <= acc * h * h * (1 + 1e-9)
    assert err[int(0.1 / h):int(gap[0] / h)].max() < 1e-12  # on the stream before the gap ...
    assert err[int(gap[0] / h):].max() > 1e-5  # ... off it after (the owed targets' jump) ...
    assert err[int((gap[1] + 0.2) / h):].max() < 1e-12  # ... and on it again within 0.2 s


def test_a_sample_not_after_the_last_is_refused_by_name(lab):
    """The motion's rates are over the interval since the last sample: a sample at the same time
    (or earlier, or NaN) is refused, naming both times, and the lab is left as it was."""
    em = EmulatedLab(lab, LAW)
    _at_rest(em, lab, 0.0)
    first = em.sample(0.004).wrench["chaser"].copy()
    for t in (0.004, 0.002, float("nan")):
        with pytest.raises(OutOfRangeError, match=r"sample time t \[s\] \(after the last sample's\) is .*"
                                                  r", outside \(0\.004, inf\)"):
            em.sample(t)
    np.testing.assert_array_equal(em.sample(0.008).wrench["chaser"], first)  # at rest: the same reading


@pytest.mark.parametrize("failing", ["chaser", "target"])
def test_axes_at_lengths_no_plate_pose_has_are_refused_naming_the_platform(lab, failing):
    """Axes commanded to leg lengths that no pose of the plate has (three at their shortest, three
    at their longest): the emulated lab cannot place that plate, and its sample raises, naming the
    platform and the joints the axes reached."""
    from rss_pin.errors import ConvergenceError

    em = EmulatedLab(lab, LAW)
    _at_rest(em, lab, 0.0)
    P = lab.side(failing).platform
    em.start(failing, [0.004], [np.r_[0.0, [P.length_min[0]] * 3 + [P.length_max[0]] * 3]])
    with pytest.raises(ConvergenceError, match=rf"reached joints.*{P.name} joints \[0\.0, "):
        em.sample(0.004)


def _step_lab(lab, **servo):
    """An axes stream that steps the chaser's aux by 1 cm at t = 0 (and holds), through ``servo``."""
    em = EmulatedLab(lab, LAW, **servo)
    ax = em.units["chaser"].axes
    q0 = _joints(lab.chaser, 0.0)
    q1 = q0 + np.r_[0.01, np.zeros(6)]
    for t, q in ((-1.0, q0), (0.0, q0), (1e-9, q1), (10.0, q1)):
        ax.push(t, q)
    ax.reached(0.0)
    return ax


def _second_order_step(t, wn, z):
    """The unit step response of ``wn^2 / (s^2 + 2 z wn s + wn^2)`` (under-damped)."""
    wd = wn * np.sqrt(1 - z * z)
    return 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z * wn / wd * np.sin(wd * t))


@pytest.mark.parametrize("bandwidth,zeta", [(10.0, 0.7), (25.0, 0.3)])
def test_second_order_servo_is_the_closed_form_step_response(lab, bandwidth, zeta):
    ax = _step_lab(lab, servo_bandwidth=bandwidth, servo_damping_ratio=zeta)
    wn = 2 * np.pi * bandwidth
    for tt in (0.004, 0.013, 0.05, 0.2):
        assert ax.reached(tt)[0] == pytest.approx(0.01 * _second_order_step(tt, wn, zeta), abs=1e-9)


def test_lag_and_second_order_in_series_is_their_convolution(lab):
    # the step response of 1 / (1 + T s) x wn^2 / (s^2 + 2 z wn s + wn^2): the lag's output
    # 1 - e^(-t/T) convolved with the second order's impulse response, the step response's derivative
    T, f, z = 0.01, 15.0, 0.5
    wn = 2 * np.pi * f
    wd = wn * np.sqrt(1 - z * z)

    def series(t, n=200001):
        s = np.linspace(0.0, t, n)
        g = wn * wn / wd * np.exp(-z * wn * s) * np.sin(wd * s)  # the second order's impulse response
        return np.trapezoid(g * (1 - np.exp(-(t - s) / T)), s)

    ax = _step_lab(lab, servo_lag=T, servo_bandwidth=f, servo_damping_ratio=z)
    for tt in (0.004, 0.02, 0.06, 0.15):
        assert ax.reached(tt)[0] == pytest.approx(0.01 * series(tt), abs=1e-9)


@pytest.mark.parametrize("servo,behind", [({"servo_lag": 0.008}, 0.008),
                                          ({"servo_bandwidth": 12.0, "servo_damping_ratio": 0.6},
                                           2 * 0.6 / (2 * np.pi * 12.0)),
                                          ({"servo_lag": 0.004, "servo_bandwidth": 20.0, "servo_damping_ratio": 0.7},
                                           0.004 + 2 * 0.7 / (2 * np.pi * 20.0))])
def test_a_servo_on_a_ramp_follows_in_steady_state_from_the_first_sample(lab, servo, behind):
    # a ramp from long before the first sample: the servo starts in its steady state, the ramp's
    # slope times its lag (T, or 2 zeta / wn, or their sum) behind, and stays there
    em = EmulatedLab(lab, LAW, **servo)
    ax = em.units["chaser"].axes
    q0 = _joints(lab.chaser, 0.0)
    rate = 0.05
    for k in range(-50, 400):
        ax.push(k * 0.004, q0 + np.r_[rate * k * 0.004, np.zeros(6)])
    for tt in (0.0, 0.004, 0.1, 0.5):
        assert ax.reached(tt)[0] == pytest.approx(q0[0] + rate * (tt - behind), abs=1e-10)


def test_a_power_law_s_force_is_d_to_the_n_times_k_plus_c_rate():
    for n in (1.0, 1.5, 2.0, 2.5):
        law = ContactLaw(1e6, 2e5, "power", exponent=n)
        assert law.normal_force(2e-3, 0.01) == pytest.approx(2e-3 ** n * (1e6 + 2e5 * 0.01), rel=1e-12)
        assert law.normal_force(2e-3, -10.0) == 0.0  # never pulls
        assert law.normal_force(-1e-6, 1.0) == 0.0
    hc = ContactLaw(1e6, 2e5, "hunt-crossley", exponent=2.0)  # hunt-crossley fixes n = 1.5
    assert hc.normal_force(2e-3, 0.01) == pytest.approx(2e-3 ** 1.5 * (1e6 + 2e5 * 0.01), rel=1e-12)


def test_a_stiffening_law_and_flores_law_are_their_formulas():
    stiff = ContactLaw(1e5, 600.0, "stiffening", depth=2e-3)
    for d, dd in ((1e-3, 0.01), (4e-3, -0.02), (3e-3, 0.0)):
        assert stiff.normal_force(d, dd) == pytest.approx(max(0.0, 1e5 * d * (1 + (d / 2e-3) ** 2) + 600 * dd),
                                                          rel=1e-12)
    assert stiff.normal_force(-1e-4, 1.0) == 0.0
    flores = ContactLaw(1e7, 0.0, "flores", restitution=0.7)
    v0 = 0.05
    for d, dd in ((1e-4, 0.03), (2e-4, -0.02)):
        want = 1e7 * d ** 1.5 * (1 + 8 * (1 - 0.7) / (5 * 0.7) * dd / v0)
        assert flores.normal_force(d, dd, v0) == pytest.approx(max(0.0, want), rel=1e-12)
    # below the onset floor the damping stops growing: a touch at rest is damped as one at 1 cm/s
    assert flores.normal_force(1e-4, 0.001, 1e-5) == flores.normal_force(1e-4, 0.001, 0.01)


def test_each_axis_follows_its_own_servo(lab):
    """Per-axis servos, each side its own: every axis' step response is its own closed form."""
    lags = [0.002, 0.004, 0.0, 0.001, 0.003, 0.005, 0.0015]
    bws = [15.0, None, 40.0, 25.0, None, 30.0, 20.0]
    zetas = [0.5, 0.7, 0.4, 0.8, 0.7, 0.6, 0.7]
    em = EmulatedLab(lab, LAW, servo_lag={"chaser": lags, "target": 0.01}, servo_bandwidth={"chaser": bws,
                     "target": None}, servo_damping_ratio={"chaser": zetas, "target": 0.7})
    for s in ("chaser", "target"):
        ax = em.units[s].axes
        q0 = _joints(lab.side(s), 0.0)
        q1 = q0 + 0.01
        for t, q in ((-1.0, q0), (0.0, q0), (1e-9, q1), (10.0, q1)):
            ax.push(t, q)
        ax.reached(0.0)
        for tt in (0.004, 0.013, 0.05):
            got = (ax.reached(tt) - q0) / 0.01
            for c in range(7):
                lag, bw, z = (lags[c], bws[c], zetas[c]) if s == "chaser" else (0.01, None, 0.7)
                if bw is None:
                    want = 1 - np.exp(-tt / lag) if lag else 1.0
                elif lag == 0:
                    want = _second_order_step(tt, 2 * np.pi * bw, z)
                else:  # their convolution
                    wn = 2 * np.pi * bw
                    wd = wn * np.sqrt(1 - z * z)
                    u = np.linspace(0.0, tt, 40001)
                    g = wn * wn / wd * np.exp(-z * wn * u) * np.sin(wd * u)
                    want = np.trapezoid(g * (1 - np.exp(-(tt - u) / lag)), u)
                assert got[c] == pytest.approx(want, abs=1e-6), (s, c, tt)


def test_a_servo_list_of_the_wrong_length_is_refused(lab):
    with pytest.raises(ValueError, match=r"\(7\) expected"):
        EmulatedLab(lab, LAW, servo_lag=[0.001] * 6)


def test_jitter_moves_each_command_within_its_bound(lab):
    """With jitter J, the drives reach each target up to J early or late: on a ramp the reached
    aux stays within v J of the ramp's, it does leave it, and it does not drift from it on average."""
    dt, v, J, delay = 0.004, 0.2, 4e-4, 0.003
    em = EmulatedLab(lab, LAW, delay=delay, jitter=J, seed=3)
    side = lab.chaser
    q0 = _joints(side, 0.0)
    em.start("chaser", [-0.008, -0.004], [q0 - np.r_[2 * dt * v, np.zeros(6)], q0 - np.r_[dt * v, np.zeros(6)]])
    em.start("target", [0.0], [_joints(lab.target, 0.0)])
    errors = []
    for k in range(400):
        t = k * dt
        smp = em.sample(t)
        if k > 2:
            aux = side.joints(smp.feedback["chaser"])[0]
            errors.append(aux - v * (t - delay))
        em.command("chaser", t + dt, side.counts(q0 + np.r_[v * (t + dt), np.zeros(6)]))
    e = np.array(errors)
    assert np.abs(e).max() <= v * J + 1e-8
    assert np.abs(e).max() > 0.3 * v * J
    assert abs(e.mean()) < 0.1 * v * J


def test_a_filtered_sensor_reads_the_weight_at_rest_and_lags_a_step_of_contact(lab):
    """At rest a filtered sensor reads the hardware's weight as an unfiltered one does; the contact's
    force reaches it through the filter: a first-order low-pass of 100 Hz reads a press that steps
    in between two of its samples as the filter's exact response to that sampled step (the input
    taken linear between samples: a ramp over one sensor period), a sample late -- the sample's
    contact is of the time its inertia stands for, the change of the twists a sample back."""
    from rss_pin.simulator.filters import filter_spec

    spring = ContactLaw(1e5, 0.0)
    rate = 8000.0
    spec = filter_spec(100.0, "sensor_filter", "<test>", 250.0)
    plain = EmulatedLab(lab, spring)
    filt, free = (EmulatedLab(lab, spring, sensor_filter=spec, sensor_rate=rate) for _ in range(2))
    q_t = _joints(lab.target, 0.0)
    aux_out, aux_in = 1.8 - 1e-3, 1.8 + 1e-3  # 1 mm before first contact, then 1 mm in
    for em in (plain, filt, free):
        em.start("chaser", [-1.0, -0.5, 0.0, 1e-6, 5.0], [_joints(lab.chaser, aux_out)] * 3
                 + [_joints(lab.chaser, aux_in)] * 2)
        em.start("target", [-1.0], [q_t])
    for tt in (-0.2, -0.1):
        a, b = plain.sample(tt), filt.sample(tt)
        free.sample(tt, contact=False)
        np.testing.assert_allclose(b.wrench["chaser"], a.wrench["chaser"], atol=1e-9)
    f_in, wc, T = 1e5 * 1e-3, 2 * np.pi * 100.0, 1 / rate
    for tt in (0.002, 0.005, 0.01, 0.03):
        a, b, c = plain.sample(tt), filt.sample(tt), free.sample(tt, contact=False)
        assert a.truth["contact_force"] == pytest.approx(f_in, rel=1e-9)
        # the step's inertia is the same in both filtered labs (a linear filter): the contact's part is left
        sensed = c.wrench["chaser"][0] - b.wrench["chaser"][0]  # (the chaser's {S} x is -n)
        ramp = (np.exp(-wc * (tt - 2 * T)) - np.exp(-wc * (tt - T))) / (wc * T)
        assert sensed == pytest.approx(f_in * (1 - ramp), rel=1e-6)
