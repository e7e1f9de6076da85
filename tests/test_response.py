"""The lab's response measured from commands and joint feedback, against the emulated lab's truth."""

import numpy as np
import pytest

from rss_pin.errors import OutOfRangeError
from rss_pin.platform.kinematics import leg_lengths
from rss_pin.simulator.contact import ContactLaw
from rss_pin.simulator.emulator import EmulatedLab
from rss_pin.simulator.lab import load_lab
from rss_pin.simulator.response import Response, fit_response, probe_motion, replay


@pytest.fixture(scope="module")
def lab():
    return load_lab()


def _probe(lab, rate=250.0, **truth):
    """The chaser's probe in an emulated lab of ``truth``: commands and feedback, as the loop has them."""
    em = EmulatedLab(lab, ContactLaw(1e5, 600.0), seed=5, **truth)
    side = lab.chaser
    P = side.platform
    q0 = np.concatenate([[0.5], leg_lengths(P, P.neutral_position, P.neutral_rotation)])
    qt = np.concatenate([[0.0], leg_lengths(lab.target.platform, lab.target.platform.neutral_position,
                                            lab.target.platform.neutral_rotation)])
    dt = 1.0 / rate
    t, s = probe_motion(rate)
    rest = [-4 * dt, -3 * dt, -2 * dt, -dt]
    em.start("chaser", rest, [q0] * 4)
    em.start("target", rest, [qt] * 4)
    cmd_t, cmd_q, fb = list(rest), [q0] * 4, []
    for k in range(len(t)):
        fb.append(side.joints(em.sample(t[k], contact=False).feedback["chaser"]))
        if k + 1 < len(t):
            q = side.joints(side.counts(q0 + s[k + 1]))
            em.command("chaser", t[k + 1], side.counts(q))
            em.command("target", t[k + 1], lab.target.counts(qt))
            cmd_t.append(t[k + 1])
            cmd_q.append(q)
    return np.array(cmd_t), np.array(cmd_q), t, np.array(fb)


@pytest.mark.parametrize("truth,model", [({"delay": 0.004}, "delay"),
                                         ({"delay": 0.006, "servo_lag": 0.005}, "lag"),
                                         ({"delay": 0.003, "servo_bandwidth": 15.0}, "second-order"),
                                         ({"delay": 0.004, "servo_lag": 0.003, "servo_bandwidth": 20.0},
                                          "lag+second-order")])
def test_a_noise_free_lab_s_response_is_recovered_exactly(lab, truth, model):
    r = fit_response(*_probe(lab, **truth))
    assert r.model == model
    assert r.delay == pytest.approx(truth["delay"], abs=2e-6)
    np.testing.assert_allclose(r.lag, truth.get("servo_lag", 0.0), atol=2e-6)
    if "servo_bandwidth" in truth:
        np.testing.assert_allclose(r.bandwidth, truth["servo_bandwidth"], rtol=1e-4)
        np.testing.assert_allclose(r.damping_ratio, 0.7, rtol=1e-4)
    assert r.rms < 3e-8  # a few times the counts' rounding (1e-8 m)
    assert r.problems(250.0) == []


@pytest.mark.parametrize("truth", [{"delay": 0.004, "servo_lag": 0.005}, {"delay": 0.008, "servo_lag": 0.002},
                                   {"delay": 0.0, "servo_lag": 0.01}, {"delay": 0.005}])
def test_the_delay_is_measured_to_half_a_millisecond_through_encoder_noise(lab, truth):
    r = fit_response(*_probe(lab, noise=True, **truth))
    assert abs(r.delay - truth["delay"]) < 5e-4
    assert np.abs(np.asarray(r.lag) - truth.get("servo_lag", 0.0)).max() < 5e-4
    assert r.rms == pytest.approx(1e-6, rel=0.2)  # the encoders' noise, no more: the model explains the rest


def test_a_known_delay_is_kept_and_only_the_servo_fitted(lab):
    r = fit_response(*_probe(lab, delay=0.004, servo_lag=0.005), delay_known=0.004)
    assert r.delay == 0.004
    np.testing.assert_allclose(r.lag, 0.005, atol=2e-6)


def test_replay_is_the_emulated_lab(lab):
    cmd_t, cmd_q, t, fb = _probe(lab, delay=0.0045, servo_lag=0.004, servo_bandwidth=18.0)
    y = replay(Response(0.0045, 0.004, 18.0), cmd_t, cmd_q, t)
    np.testing.assert_allclose(y, fb, atol=2e-8)


def test_the_effective_delay_adds_the_lag_and_the_second_order_s():
    assert Response(0.004, 0.005).effective_delay == pytest.approx(0.009)
    assert Response(0.0, 0.0, 10.0, 0.5).effective_delay == pytest.approx(2 * 0.5 / (2 * np.pi * 10.0))


def test_a_probe_without_motion_is_refused():
    t = np.arange(10) * 0.004
    with pytest.raises(OutOfRangeError, match="commanded motion"):
        fit_response(t, np.zeros((10, 7)), t, np.zeros((10, 7)))
    with pytest.raises(OutOfRangeError, match="probe duration"):
        probe_motion(250.0, 0.1)


def test_the_probe_is_small_and_starts_and_ends_at_rest():
    t, s = probe_motion(250.0)
    assert abs(s).max() < 3e-3 and s[0] == 0.0 and abs(s[-1]) < 1e-12
    a = np.diff(s, 2) * 250.0 ** 2
    assert abs(a).max() < 4.0  # m/s^2: the hardware's inertia stays a few hundred N at most


def test_each_axis_s_own_servo_is_recovered(lab):
    """The aux slower than the legs, each leg its own: every axis' model and values, noise-free."""
    lags = [0.005, 0.0, 0.002, 0.0, 0.001, 0.003, 0.0]
    bws = [15.0, 30.0, None, 40.0, 25.0, None, None]
    zetas = [0.5, 0.7, 0.7, 0.4, 0.8, 0.7, 0.7]
    r = fit_response(*_probe(lab, delay=0.004, servo_lag=lags, servo_bandwidth=bws, servo_damping_ratio=zetas))
    models = ["lag+second-order", "second-order", "lag", "second-order", "lag+second-order", "lag", "delay"]
    assert list(r.model) == models
    assert r.delay == pytest.approx(0.004, abs=2e-6)
    np.testing.assert_allclose(r.lag, lags, atol=2e-6)
    for k, bw in enumerate(bws):
        if bw is not None:
            assert r.bandwidth[k] == pytest.approx(bw, rel=1e-4)
            assert r.damping_ratio[k] == pytest.approx(zetas[k], rel=1e-4)
        else:
            assert r.bandwidth[k] is None


def test_through_jitter_and_noise_the_fit_predicts_each_axis(lab):
    """A third-order servo (a 3 ms lag and a 25 Hz mode) behind 6 ms, each command's delay varying
    by +-0.3 ms, the encoders noisy: whatever model the data support, it replays the jitter-free
    lab's motion to within 1 % of it (the jitter's own part), and the delay it amounts to at low
    frequency is the lab's within 0.3 ms."""
    truth = {"delay": 0.006, "servo_lag": 0.003, "servo_bandwidth": 25.0, "servo_damping_ratio": 0.7}
    r = fit_response(*_probe(lab, noise=True, jitter=3e-4, **truth))
    cmd_t, cmd_q, t, fb = _probe(lab, **truth)  # the same lab, without jitter or noise
    err = replay(r, cmd_t, cmd_q, t) - fb
    assert np.sqrt(np.mean(err ** 2)) < 0.01 * np.std(cmd_q[:, 0])
    want = 0.006 + 0.003 + 2 * 0.7 / (2 * np.pi * 25.0)
    np.testing.assert_allclose(r.effective_delays, want, atol=3e-4)
    assert r.problems(250.0) == []


def test_a_miswired_axis_is_named(lab):
    """Leg 3's feedback is leg 4's (swapped encoders): the fit explains too little of leg 3's motion,
    and the problems name it and the share."""
    cmd_t, cmd_q, t, fb = _probe(lab, delay=0.004)
    fb[:, 3] = fb[:, 4][::-1]
    r = fit_response(cmd_t, cmd_q, t, fb)
    problems = r.problems(250.0)
    assert len(problems) == 1 and problems[0].startswith("l3: the fit's residual is")


def test_a_mode_faster_than_the_loop_can_see_is_left_out(lab):
    # a 400 Hz mode behind a 250 Hz loop (under a tenth of a millisecond of effective delay): no fit
    # of it stands, and the model without it explains the motion, so nothing stops the run
    cmd_t, cmd_q, t, fb = _probe(lab, delay=0.004, servo_bandwidth=400.0)
    r = fit_response(cmd_t, cmd_q, t, fb)
    assert all(bw is None or bw <= 125.0 for bw in (r.bandwidth if isinstance(r.bandwidth, tuple) else [r.bandwidth]))
    assert r.problems(250.0) == []
    assert r.effective_delay == pytest.approx(0.004 + 2 * 0.7 / (2 * np.pi * 400.0), abs=2e-4)


def test_the_same_samples_are_fitted_once_and_any_other_sample_fitted_anew(lab, monkeypatch):
    """The fit is remembered by its data's bytes: the same probe returns the fit it gave, and a probe
    that differs in one sample (or in what the call fixes) is fitted again, to its own answer."""
    import rss_pin.simulator.response as response

    monkeypatch.setattr(response, "_FITS", response.OrderedDict())
    calls = []
    real = response._fit_response
    monkeypatch.setattr(response, "_fit_response", lambda *a: calls.append(1) or real(*a))
    data = _probe(lab, delay=0.006, servo_lag=0.005)
    first = fit_response(*data)
    assert fit_response(*[x.copy() for x in data]) is first and len(calls) == 1
    moved = data[3].copy()
    moved[400:, 0] += 1e-4  # the aux's feedback a tenth of a millimetre off from the middle on
    other = fit_response(*data[:3], moved)
    assert len(calls) == 2 and other != first
    assert fit_response(*data, delay_known=0.006).delay == 0.006 and len(calls) == 3
    fit_response(*data)  # (remembered, and now the last used: the moved probe's is the oldest)
    assert len(calls) == 3
    for k in range(response.FIT_MEMORY - 3):  # others, up to the memory's size
        response._FITS[bytes([k % 256, k // 256])] = first
    fit_response(*data[:3], moved + 1e-4)  # one more: the least recently used forgotten
    assert len(calls) == 4 and len(response._FITS) == response.FIT_MEMORY
    assert fit_response(*data[:3], moved) == other and len(calls) == 5
    assert fit_response(*data) is first and len(calls) == 5


def test_a_start_that_replays_the_feedback_to_its_rounding_ends_the_search(lab, monkeypatch):
    """A start whose fit replays the feedback to the counts' rounding skips the model's other
    starts (no start can do better), and the answer is the one every start gives; through the
    encoders' noise no fit is that close, and every start is tried."""
    import scipy.optimize

    from rss_pin.simulator import response

    monkeypatch.setattr(response, "_FITS", response.OrderedDict())  # (fitted here, not remembered)
    real, calls = scipy.optimize.least_squares, []
    monkeypatch.setattr(scipy.optimize, "least_squares", lambda *a, **k: calls.append(1) or real(*a, **k))
    truth = {"delay": 0.006, "servo_lag": 0.005}
    clean = fit_response(*_probe(lab, **truth))
    n_clean = len(calls)
    monkeypatch.setattr(response, "EXACT_FIT", 0.0)  # every start, always
    response._FITS.clear()
    every = fit_response(*_probe(lab, **truth))
    n_every = len(calls) - n_clean
    assert n_clean < 0.8 * n_every
    assert clean.model == every.model == "lag"
    assert clean.delay == pytest.approx(every.delay, abs=1e-9)
    np.testing.assert_allclose(clean.lag, every.lag, atol=1e-9)
    monkeypatch.setattr(response, "EXACT_FIT", 2e-4)
    before = len(calls)
    fit_response(*_probe(lab, noise=True, **truth))
    assert len(calls) - before == n_every  # (noisy: no fit is exact, every start is tried)
