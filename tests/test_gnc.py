"""The user's controller in the docking loop: the built-ins against their closed forms, the bounds,
and a controller that fails stopping the run with its reason."""

import numpy as np
import pytest

from rss_pin.errors import ConfigError
from rss_pin.simulator.gnc import ControllerError, approach, bounded, load_controller, station
from rss_pin.simulator.loop import Docking, dock

SHORT = {"duration": 1.5, "chaser": {"velocity": [0, 0, 0, 0, 0, 0]}, "contact": {"gap": 0.02}}


def test_approach_closes_at_its_speed_as_the_discrete_loop_says_then_cuts_at_contact():
    speed, gain = 0.03, 2.0
    log = dock({**SHORT, "controller": "approach", "controller_args": {"speed": speed, "gain": gain}})
    v = log.column("chaser_vx") - log.column("target_vx")  # (the controller's: the relative velocity)
    f, fl = log.column("chaser_cmd_fx"), log.column("contact_force")
    dt = 1.0 / 250.0
    touch = int(np.flatnonzero(fl > 0)[0])
    k = np.arange(touch - 5)
    # the force m g (S - v) held over each tick: v_k = S (1 - (1 - g dt)^k), before any contact (to
    # the sensed wrench's residual near the face: the hardware's inertia, compensated, leaves a
    # fraction of a newton, and what the sensors read in common is taken out of both)
    np.testing.assert_allclose(v[k], speed * (1 - (1 - gain * dt) ** k), atol=2e-6)
    np.testing.assert_allclose(f[k], 500.0 * gain * (speed - v[k]), atol=1e-9)
    assert (f[touch + 3:] == 0.0).all()  # cut for good once the sensors felt the contact
    assert log.column("target_cmd_fx").max() == 0.0


def test_station_holds_the_chaser_against_the_orbit_s_drift():
    # a radial rate off a V-bar hold point (which alone is an equilibrium of Clohessy-Wiltshire)
    base = {"duration": 8.0, "orbit": {"mean_motion": 0.2}, "chaser": {"velocity": [0, 0, 0.004, 0, 0, 0]},
            "contact": {"gap": 0.05}}
    free = dock(base)
    d = Docking(base, prepare=False, calibrate=False)
    b = d.new_bodies(False)
    offset = (b["chaser"].c - b["target"].c).tolist()
    held = dock({**base, "controller": "station", "controller_args": {"offset": offset, "frequency": 0.5}})
    rel = {n: np.column_stack([g.column(f"chaser_{c}") - g.column(f"target_{c}") for c in "xyz"])
           for n, g in (("free", free), ("held", held))}
    drift_free = np.linalg.norm(rel["free"][-1] - offset)
    drift_held = np.linalg.norm(rel["held"][-1] - offset)
    assert drift_free > 0.01  # centimetres
    assert drift_held < 0.05 * drift_free


def test_the_ports_are_the_lab_s_geometry_and_station_holds_its_standoff_from_them():
    """The controller sees the range to contact (minus the log's penetration) and the tip's offset
    on the face; ``station`` without an offset holds the tip 5 cm before the face, on its axis,
    against the orbit's drift, and never touches."""
    seen = []
    inner = station(standoff=0.05, frequency=0.5)

    def watch(t, chaser, target):
        seen.append((t, chaser.ports.range, chaser.ports.closing_rate, *chaser.ports.position))
        assert chaser.ports is target.ports
        return inner(t, chaser, target)

    base = {"duration": 8.0, "orbit": {"mean_motion": 0.2}, "chaser": {"velocity": [0.05, 0, 0.004, 0, 0, 0]},
            "contact": {"gap": 0.1, "offset": [0.02, 0.0]}}
    d = Docking(base, controller=watch)
    log = d.run()
    t, rng, rate, px, py, pz = np.array(seen).T
    # the simulated spacecraft's, each tick's row (the lab's own penetration is the platforms', a delay later)
    from rss_pin.simulator.contact import pair_geometry
    from rss_pin.simulator.summary import simulated_penetration

    sim = simulated_penetration(log, pair_geometry(d.lab, d.tip_offset))
    np.testing.assert_allclose(rng, -sim[:len(rng)], atol=1e-9)
    np.testing.assert_allclose(rng[0], 0.1, atol=1e-9)
    np.testing.assert_allclose(rate[1:-1], -np.gradient(rng, t)[1:-1], atol=2e-4)
    assert (log.column("contact_force") == 0).all() and log.summary["contact"] == "none"
    assert abs(rng[-1] - 0.05) < 1e-3  # held at the standoff
    assert np.hypot(py[-1], pz[-1]) < 0.1 * np.hypot(py[0], pz[0])  # and brought onto the face's axis
    assert abs(px[-1] - rng[-1]) < 1e-3  # (the face's normal is the target's x)


def test_bounded_scales_force_and_torque_along_their_direction():
    w = bounded([300.0, 400.0, 0.0, 0.0, 0.0, 10.0], 100.0, 50.0, "chaser", 0.0)
    np.testing.assert_allclose(w, [60.0, 80.0, 0.0, 0.0, 0.0, 10.0])
    w = bounded([0, 0, 0, 0, 60.0, 80.0], 100.0, 50.0, "chaser", 0.0)
    np.testing.assert_allclose(w[3:], [0.0, 30.0, 40.0])
    for bad, why in (([1.0, 2.0], "2 numbers"), ([0, 0, np.nan, 0, 0, 0], "not finite"), ("x", "not six numbers")):
        with pytest.raises(ControllerError, match=why):
            bounded(bad, 100.0, 50.0, "target", 1.25)


@pytest.mark.parametrize("controller,why", [
    (lambda t, c, tg: 1 / 0 if t > 0.2 else (np.zeros(6), np.zeros(6)), "raised ZeroDivisionError"),
    (lambda t, c, tg: np.zeros(6), "not \\(wrench_chaser, wrench_target\\)"),
    (lambda t, c, tg: (np.full(6, np.inf), np.zeros(6)), "the chaser's wrench .* is not finite"),
])
def test_a_failing_controller_stops_the_run_with_its_reason_and_keeps_the_log(controller, why):
    with pytest.raises(ControllerError, match=why) as err:
        Docking({**SHORT, "duration": 0.6}, controller=controller, calibrate=False).run()
    exc = err.value
    # the message names the controller, the tick and its time; the log up to that tick is kept
    assert f"the controller {__name__}:<lambda> at tick {exc.tick}, t = " in str(exc)
    log = exc.log
    assert len(log.data) == exc.tick + 1 and log.data[-1, 0] == pytest.approx(exc.t)
    assert np.isfinite(log.data[:, :13]).all() and log.summary["stopped"] == str(exc)


def test_a_raising_controller_s_traceback_reaches_the_user_s_line(tmp_path):
    """From Python the user's exception is the cause, its traceback to the user's file and line;
    from the shell the exit is 4, with that traceback on stderr and the log kept on disk."""
    import subprocess
    import sys
    import traceback

    (tmp_path / "mygnc.py").write_text("import numpy as np\n\n\ndef brake(t, chaser, target):\n"
                                       "    if t > 0.1:\n        return [1, 2][5], np.zeros(6)\n"
                                       "    return np.zeros(6), np.zeros(6)\n")
    cfg = tmp_path / "dock.yaml"
    cfg.write_text("duration: 0.5\ncontroller: mygnc:brake\n")
    log = tmp_path / "run.parquet"
    with pytest.raises(ControllerError) as err:
        dock(str(cfg), path=log, source=str(cfg))
    frames = traceback.extract_tb(err.value.__cause__.__traceback__)
    assert (frames[-1].filename, frames[-1].lineno) == (str(tmp_path / "mygnc.py"), 6)
    assert isinstance(err.value.__cause__, IndexError) and "mygnc:brake at tick " in str(err.value)
    log.unlink()
    out = subprocess.run([sys.executable, "-m", "rss_pin.cli", "dock", str(cfg), "--out", str(log)],
                         capture_output=True, text=True, timeout=120, cwd="/")
    assert out.returncode == 4, out.stderr
    assert f'File "{tmp_path / "mygnc.py"}", line 6, in brake' in out.stderr
    assert "IndexError: list index out of range" in out.stderr
    import pyarrow.parquet as pq

    t = pq.read_table(log).column("t").to_numpy()
    assert 20 < len(t) < 40 and t[-1] == pytest.approx(err.value.t, abs=1e-9)


def test_a_controller_beside_the_yaml_is_found_and_a_missing_one_says_where_it_looked(tmp_path):
    (tmp_path / "beside.py").write_text("def make(speed):\n    from rss_pin.simulator.gnc import approach\n"
                                        "    return approach(speed)\n")
    cfg = tmp_path / "dock.yaml"
    cfg.write_text("controller: beside:make\ncontroller_args: {speed: 0.01}\n")
    assert callable(load_controller("beside:make", {"speed": 0.01}, str(cfg)))
    with pytest.raises(ConfigError, match=f"looked in the configuration's folder {tmp_path}, then the Python path"):
        load_controller("nowhere_beside:make", None, str(cfg))


def test_controllers_are_named_in_the_configuration_and_checked():
    assert callable(load_controller("rss_pin.simulator.gnc:approach", {"speed": 0.01}))
    assert callable(load_controller("station"))
    for spec, key in (("nowhere.module:thing", "controller"), ("no_colon", "controller"),
                      ("rss_pin.simulator.gnc:CONTACT_FORCE", "controller")):
        with pytest.raises(ConfigError) as err:
            load_controller(spec)
        assert err.value.key == key
    with pytest.raises(ConfigError) as err:
        load_controller("rss_pin.simulator.gnc:approach", {"sped": 0.01})
    assert err.value.key == "controller_args"
    with pytest.raises(ConfigError, match="controller_args"):
        dock({"controller_args": {"speed": 1.0}})
    with pytest.raises(ConfigError, match="gain"):
        approach(gain=-1.0)
    with pytest.raises(ConfigError, match="offset"):
        station(offset=[0.0, 1.0])
    # a built-in's refusal names the file and the key under controller_args
    with pytest.raises(ConfigError) as err:
        load_controller("approach", {"speed": "abc"}, "dock.yaml")
    assert err.value.path == "dock.yaml" and err.value.key == "controller_args.speed"
    with pytest.raises(ConfigError) as err:
        load_controller("station", {"ofset": [1, 0, 0]}, "dock.yaml")
    assert err.value.path == "dock.yaml" and err.value.key == "controller_args" and "ofset" in str(err.value)


def _recording(log_to, wrench=None):
    def control(t, chaser, target):
        log_to.append((t, chaser.position.copy(), chaser.twist.copy(), chaser.ports.range))
        return (np.zeros(6) if wrench is None else wrench(t, chaser)), np.zeros(6)
    return control


FREE = {"duration": 1.0, "contact": {"gap": 0.2}}


def test_navigation_delays_samples_holds_and_corrupts_what_the_controller_is_told():
    """A latency of 5 ticks is the state 5 ticks old; a rate of 50 Hz holds it 5 ticks; noise and
    bias have the statistics they were given (the chaser coasts at 5 cm/s: its truth is known)."""
    truth, seen = [], []
    Docking(FREE, controller=_recording(truth), calibrate=False).run()
    Docking({**FREE, "navigation": {"latency": 0.02, "rate": 50.0}}, controller=_recording(seen),
            calibrate=False).run()
    x_true = np.array([p[0] for _, p, _, _ in truth])
    x_seen = np.array([p[0] for _, p, _, _ in seen])
    for k in range(10, len(seen)):
        sample = k - k % 5  # (held from the latest 50 Hz sample)
        assert x_seen[k] == pytest.approx(x_true[sample - 5], abs=1e-12), k
    noisy = []
    Docking({**FREE, "duration": 4.0, "navigation": {"position_noise": 1e-3, "velocity_noise": 2e-4,
                                                     "position_bias": [0.01, 0, 0], "seed": 3}},
            controller=_recording(noisy), calibrate=False).run()
    truth4 = []
    Docking({**FREE, "duration": 4.0}, controller=_recording(truth4), calibrate=False).run()
    e = np.array([n[1] - t[1] for n, t in zip(noisy, truth4, strict=True)])
    ev = np.array([n[2][:3] - t[2][:3] for n, t in zip(noisy, truth4, strict=True)])
    assert e.mean(0) == pytest.approx([0.01, 0, 0], abs=1e-4)  # (1e-3 / sqrt(1000): 3e-5)
    assert e.std(0) == pytest.approx([1e-3] * 3, rel=0.1) and ev.std(0) == pytest.approx([2e-4] * 3, rel=0.1)
    # the ports are those of what the controller is told: both bodies' errors, the common bias cancelled
    r = np.array([n[3] - t[3] for n, t in zip(noisy, truth4, strict=True)])
    assert abs(r.mean()) < 1e-4 and r.std() == pytest.approx(np.sqrt(2) * 1e-3, rel=0.1)


def test_a_controller_of_its_own_rate_is_called_at_it_and_held_between():
    calls = []
    log = Docking({**FREE, "controller_rate": 25.0}, calibrate=False,
                  controller=_recording(calls, lambda t, c: np.array([10.0 * (1 + t), 0, 0, 0, 0, 0]))).run()
    t = np.array([c[0] for c in calls])
    np.testing.assert_allclose(np.diff(t), 0.04, atol=1e-9)  # every 10 ticks of 4 ms
    f = log.column("chaser_cmd_fx")[:-1]
    held = 10.0 * (1 + np.repeat(t, 10)[:len(f)])
    np.testing.assert_allclose(f, held, atol=1e-9)


def test_thrusters_saturate_drop_the_small_and_pulse_to_the_mean():
    from rss_pin.simulator.gnc import Thrusters

    R = np.eye(3)
    thr = Thrusters(0.004, 1, max_force=[20.0, 20.0, 20.0], min_impulse=0.02)
    np.testing.assert_allclose(thr.apply([50.0, -3.0, 4.0, 0, 0, 1.0], R, 0), [20.0, 0.0, 0.0, 0, 0, 1.0])
    # (4 N for a tick: 0.016 N s, under the bit of 0.02; 3 N likewise)
    R90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # body x along lab y
    np.testing.assert_allclose(thr.apply([0.0, 50.0, 0, 0, 0, 0], R90, 0), [0.0, 20.0, 0, 0, 0, 0], atol=1e-12)
    pwm = Thrusters(0.004, 1, max_force=[20.0, 20.0, 20.0], pwm_period=0.04, min_impulse=0.1)
    out = np.array([pwm.apply([7.0, -1.0, 0, 0, 0, 0], R, k) for k in range(20)])
    assert set(np.unique(out[:, 0])) == {0.0, 20.0}  # on or off
    assert out[:10, 0].mean() == pytest.approx(7.0, abs=20.0 / 10 / 2)  # the mean, to half a tick's pulse
    assert (out[:, 1] == 0).all()  # 1 N: a pulse of one tick, 0.08 N s, under the bit


def test_navigation_thrusters_and_rate_are_checked():
    from rss_pin.simulator.config import dock_config

    for over, key, why in (({"navigation": {"latency": 0.005}}, "navigation.latency", "whole number"),
                           ({"navigation": {"noise": 1.0}}, "navigation.noise", "unknown key"),
                           ({"navigation": {"position_noise": -1.0}}, "navigation.position_noise", ">= 0"),
                           ({"thrusters": {"max_force": [1.0, 0.0, 1.0]}}, "thrusters.max_force", "positive"),
                           ({"thrusters": {"pwm_period": 0.04}}, "thrusters.pwm_period", "give thrusters.max_force"),
                           ({"controller_rate": 100.0}, "controller_rate", "2.5 ticks")):
        with pytest.raises(ConfigError, match=why) as err:
            dock_config(over)
        assert err.value.key == key


def test_a_controller_slower_than_its_period_stops_the_run_with_its_time():
    """Its own CPU time counts (a busy loop of 10 ms at 250 Hz: 2.5 periods), not the machine's
    stalls (a sleep of 10 ms costs no CPU, and the run goes on)."""
    import time

    def slow(t, chaser, target):
        if t > 0.1:
            end = time.thread_time() + 0.01
            while time.thread_time() < end:
                pass
        return np.zeros(6), np.zeros(6)

    with pytest.raises(ControllerError, match=r"at tick 25, t = 0\.1000 s: took 1\d(\.\d+)? ms of CPU, beyond its "
                                              r"period of 4 ms") as err:  # (t: 25 ticks of 4 ms, a hair past 0.1)
        Docking({**SHORT, "duration": 0.3}, controller=slow, calibrate=False).run()
    assert len(err.value.log.data) == 26

    def sleepy(t, chaser, target):
        if 0.1 < t < 0.12:
            time.sleep(0.01)
        return np.zeros(6), np.zeros(6)

    assert len(Docking({**SHORT, "duration": 0.3}, controller=sleepy, calibrate=False).run().data) == 76


def test_navigation_s_attitude_and_rate_noise_have_their_spread():
    """Rotation-vector noise of sigma a component: the angle's mean square is 3 sigma^2; the
    angular rate's error has sigma a component (a body at rest, 4000 samples)."""
    from rss_pin.simulator.bodies import Body
    from rss_pin.simulator.gnc import Navigation

    bodies = {"chaser": Body(500.0, np.diag([120.0, 150.0, 100.0])), "target": Body(800.0, np.diag([200.0] * 3))}
    nav = Navigation(0.004, attitude_noise=2e-3, rate_noise=1e-3, seed=4)
    angles, rates = [], []
    for _ in range(4000):
        est = nav.observe(bodies)["chaser"]
        angles.append(np.arccos(np.clip((np.trace(est.R) - 1.0) / 2.0, -1.0, 1.0)))
        rates.append(est.omega())
    assert np.mean(np.square(angles)) == pytest.approx(3 * 2e-3 ** 2, rel=0.1)
    assert np.std(rates, axis=0) == pytest.approx([1e-3] * 3, rel=0.1)


def test_the_ports_are_the_geometry_s_when_read_in_the_call_and_refused_after_it():
    """The ports are computed when first read (a controller that never reads them pays nothing):
    read in the call they are :func:`ports_of` of that tick's bodies; first read after the call,
    when the bodies have moved on, they are refused with a reason."""
    from rss_pin.simulator.gnc import ControlChain, Ports, ports_of
    from rss_pin.simulator.loop import RunLoop

    kept = []

    def control(t, chaser, target):
        kept.append((chaser, target))
        if len(kept) == 1:
            _ = chaser.ports.range  # (read in the first call only)
        return np.zeros(6), np.zeros(6)

    d = Docking({"duration": 0.1, "chaser": {"velocity": [0.05, 0.01, 0, 0.01, 0.02, 0.03]}}, controller=control,
                calibrate=False, prepare=False)
    loop = RunLoop(d, d.new_bodies(True))
    b, W = loop.bodies, {s: np.zeros(6) for s in ("chaser", "target")}
    chain = ControlChain(control, "test", {**d.config, "navigation": None, "thrusters": None}, d.dt)
    truth = ports_of(loop.geo, b["chaser"], b["target"])
    chain(0.0, b, W, loop.geo, 0)
    first = kept[0][1].ports  # (the target's: the same ports)
    assert isinstance(first, Ports) and first.range == truth.range
    np.testing.assert_array_equal(first.position, truth.position)
    np.testing.assert_array_equal(first.quaternion, truth.quaternion)
    b["chaser"].c[0] += 0.1  # the bodies move on; the second tick's ports are never read in its call
    chain(d.dt, b, W, loop.geo, 1)
    with pytest.raises(RuntimeError, match="the ports' range read after the controller's call"):
        _ = kept[1][0].ports.range
    assert first.range == truth.range  # (what was read stays)


def test_navigation_holds_the_attitude_between_its_samples():
    # 50 Hz at 250 Hz, no latency, no attitude noise: the estimate is the truth of every fifth tick,
    # held; its attitude was a view of the ring's row, which the next tick's truth overwrote
    import pinocchio as pin

    from rss_pin.simulator.bodies import Body
    from rss_pin.simulator.gnc import Navigation

    dt = 0.004
    nav = Navigation(dt, rate=50.0, position_noise=1e-3)
    bodies = {s: Body(500.0, np.diag([120.0, 150.0, 100.0])) for s in ("chaser", "target")}
    sampled = None
    for k in range(12):
        for b in bodies.values():
            b.R[:] = pin.rpy.rpyToMatrix(0.0, 0.0, 0.01 * k)
            b.c[:] = [0.001 * k, 0.0, 0.0]
        est = nav.observe(bodies)
        if k % 5 == 0:
            sampled = pin.rpy.rpyToMatrix(0.0, 0.0, 0.01 * k)
        for s in bodies:
            np.testing.assert_allclose(est[s].R, sampled, atol=1e-12)
            assert abs(est[s].c[0] - 0.001 * (k - k % 5)) < 0.01  # (held too, with its noise)
