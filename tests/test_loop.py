"""The simulator loop: restitution against the continuous ideal, conservation, orbit, logs.

Short runs: a 2 cm gap closes in 0.4 s and the contact is over before 0.7 s.
"""

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pyarrow.parquet as pq
import pytest

from rss_pin.errors import PreparationError
from rss_pin.platform.kinematics import forward_kinematics, leg_vectors
from rss_pin.platform.loads import plate_inertia
from rss_pin.simulator.config import dock_config
from rss_pin.simulator.contact import pair_geometry, restitution_1dof
from rss_pin.simulator.loop import COL, COLUMNS, Docking, dock
from rss_pin.simulator.orbit import cw_closed_form
from rss_pin.simulator.summary import simulated_penetration

SHORT = {"duration": 1.2, "contact": {"gap": 0.02}}
CASES = {1e5: (600.0, 0.02), 1e6: (3000.0, 0.05)}  # stiffness: (damping, allowed |e - e_ideal|)
_runs = {}


def _run(method, k, delay, **extra):
    key = (method, k, delay, json.dumps(extra, sort_keys=True))
    if key not in _runs:
        c = {**SHORT, **extra, "compensation": method, "delay": delay}
        c["contact"] = {**SHORT["contact"], "stiffness": k, "damping": CASES[k][0], **extra.get("contact", {})}
        _runs[key] = dock(c)
    return _runs[key]


def _measured_restitution(log):
    """e from the log's own columns: relative x velocity before the first and after the last tick of
    contact (the lab's, or what the spacecraft received)."""
    vrel = log.column("chaser_vx") - log.column("target_vx")
    active = np.flatnonzero((log.column("contact_force") > 0) | (np.abs(log.column("applied_contact")) > 1.0))
    return -vrel[active[-1] + 3] / vrel[max(0, active[0] - 2)]


@pytest.mark.parametrize("k", sorted(CASES))
@pytest.mark.parametrize("delay", [0.0, 0.004, 0.008])
def test_default_compensation_meets_the_continuous_ideal(k, delay):
    log = _run("model", k, delay)
    s = log.summary
    e_ideal = restitution_1dof(k, CASES[k][0], 500.0, 800.0)
    assert s["restitution_ideal"] == pytest.approx(e_ideal, abs=1e-3)
    e = _measured_restitution(log)
    assert e == pytest.approx(s["restitution"], abs=1e-12)
    assert abs(e - e_ideal) <= CASES[k][1]
    assert abs(e - e_ideal) <= 0.01  # the aim, met
    assert e <= 1.0
    assert s["momentum_after"] == pytest.approx(s["momentum_before"], rel=0.005)
    assert s["peak_force"] > 0 and s["contact_duration"] > 0 and s["saturated_ticks"] == 0


@pytest.mark.parametrize("k", sorted(CASES))
def test_without_compensation_the_loop_gains_energy(k):
    errors = [_run("none", k, d).summary["restitution"] - _run("model", k, d).summary["restitution_ideal"]
              for d in (0.0, 0.004, 0.008)]
    # sampling alone already adds energy, the delay more: the bodies part faster than they met
    assert 0.03 < errors[0] < errors[1] < errors[2]
    assert _run("none", k, 0.008).summary["restitution"] > 1.0


def test_passivity_keeps_restitution_at_most_one():
    for k in CASES:
        # the port is held passive; what the sensors read below the contact threshold (2 N at the
        # contact's first and last tick, and their quantisation) passes untouched: 1e-5 of e
        assert _run("passivity", k, 0.008).summary["restitution"] <= 1.0 + 1e-4


@pytest.mark.parametrize("gap", [0.02, 0.0201])
def test_virtual_damping_cancels_the_sampling(gap):
    # the first contact a tick's sample (0.02 m at 5 cm/s, 250 Hz) and half a tick after one: a
    # method of the first order in the sampling keeps a share of its error that depends on the phase
    damped = _run("damping", 1e5, 0.0, contact={"gap": gap}).summary
    raw = _run("none", 1e5, 0.0, contact={"gap": gap}).summary
    assert abs(damped["restitution"] - damped["restitution_ideal"]) < 0.01
    assert abs(damped["restitution"] - damped["restitution_ideal"]) < 0.2 * (raw["restitution"] -
                                                                           raw["restitution_ideal"])


def test_noisy_lab_with_identified_hardware():
    log = _run("model", 1e5, 0.004, noise=True, payload="identified")
    s = log.summary
    assert abs(s["restitution"] - s["restitution_ideal"]) <= 0.05
    for side, hw in s["identification"].items():
        assert hw["mass"] == pytest.approx(hw["mass_true"], rel=0.01), side
        assert hw["com_error"] < 0.005, side
    assert s["momentum_after"] == pytest.approx(s["momentum_before"], rel=0.005)


def test_calibration_touch_finds_the_contact():
    d = Docking({"contact": {"stiffness": 3e5, "damping": 1000.0}})
    cal = d.calibration
    assert cal["stiffness"] == pytest.approx(3e5, rel=1e-3)
    assert cal["damping"] == pytest.approx(1000.0, rel=0.02)
    assert abs(cal["meeting"]) < 1e-5


def test_the_touch_meets_the_face_once_at_its_press_speed_and_never_presses_on():
    # the emulated lab's truth: how many times the probe met the face, and how fast; a 1e7 N/m face
    # behind a 6 ms delay and a 5 ms lag on every axis
    d = Docking({**SHORT, "delay": 0.006, "servo_lag": 0.005, "contact": {**SHORT["contact"], "stiffness": 1e7,
                                                                        "damping": 6000.0}})
    truth = d.calibration["truth"]
    assert truth["contacts"] == 1 and truth["onset_speed"] <= 0.003
    assert d.calibration["failure"] is None


def test_a_touch_that_finds_no_face_stops_within_its_travel_and_says_so(monkeypatch):
    # a target not mounted: the lab's sensors read no contact; the touch goes at most 10 mm past the
    # nominal contact (and its braking), backs off and stops the preparation, saying why
    from rss_pin.simulator.emulator import EmulatedLab

    real_sample, real_measure = EmulatedLab.sample, Docking._measure
    reached = []

    def measure(self, runs, smp, t):
        out = real_measure(self, runs, smp, t)
        reached.append(out[0])
        return out

    monkeypatch.setattr(EmulatedLab, "sample", lambda self, t, contact=True: real_sample(self, t, contact=False))
    monkeypatch.setattr(Docking, "_measure", measure)
    with pytest.raises(PreparationError, match=r"calibration: no contact found within 10 mm past the nominal"):
        Docking(SHORT)
    assert 0.010 < max(reached) < 0.0101  # (2 mm/s: a tick's travel past the bound)
    assert reached[-1] < -0.005  # backed off to before the nominal contact


@pytest.mark.parametrize("seed", [0, 2])
def test_the_touch_finds_a_stiff_contact_through_the_encoders_noise(seed):
    # pressed to its force, a 1e7 N/m contact moves microns: the encoders' noise differenced over one
    # tick would swamp its rate (the damping came out 2000 or -60 for 6000, and e 0.09-0.14 high);
    # the touch's penetration is smoothed before its rate is taken
    c = {**SHORT, "noise": True, "seed": seed, "delay": 0.0054, "servo_lag": 0.0051,
         "contact": {**SHORT["contact"], "stiffness": 1e7, "damping": 6000.0}}
    d = Docking(c)
    assert d.calibration["stiffness"] == pytest.approx(1e7, rel=0.03)
    assert d.calibration["damping"] == pytest.approx(6000.0, rel=0.2)
    e = d.run().summary["restitution"]
    assert e == pytest.approx(d.ideal_restitution(), abs=0.05)  # the bound with the sensors' noise


# time-scaled orbits; on R-bar the chaser starts 3.7 m down the radial, where 3 n^2 x pulls it away
# faster than the slide's 1 m/s could follow at n = 0.5
@pytest.mark.parametrize("approach, n", [("vbar", 0.5), ("rbar", 0.1)])
def test_free_drift_in_orbit_is_clohessy_wiltshire(approach, n):
    v_c = [0.0, 0.01, -0.01, 0.0, 0.0, 0.0]
    d = Docking({"duration": 3.0, "orbit": {"mean_motion": n, "approach": approach}, "chaser": {"velocity": v_c},
                 "target": {"velocity": [0.004, 0.0, 0.006, 0, 0, 0]}}, calibrate=False)
    log = d.run()
    origin = d.B0["target"].translation
    t = log.column("t")
    for side, v0 in (("chaser", v_c), ("target", [0.004, 0.0, 0.006])):
        r0 = d.B0[side].translation - origin
        pos = np.column_stack([log.column(f"{side}_{a}") for a in "xyz"])
        vel = np.column_stack([log.column(f"{side}_v{a}") for a in "xyz"])
        # the sensors' residue (the encoders' 10 nm counts, differenced twice) moves the spacecraft
        # by micrometres; the orbit bends the paths by centimetres
        for i in range(0, len(t), 50):
            r, v = cw_closed_form(r0, np.asarray(v0[:3], float), n, t[i], approach)
            np.testing.assert_allclose(pos[i] - origin, r, atol=2e-5)
            np.testing.assert_allclose(vel[i], v, atol=2e-5)
        r_free = r0 + np.asarray(v0[:3]) * t[-1]
        assert np.abs(pos[-1] - origin - r_free).max() > 5e-3
    assert log.summary["restitution"] is None  # no contact
    assert log.column("saturated").sum() == 0 and log.summary["valid"]


def test_the_log_carries_each_leg_s_force_and_the_summary_its_peak():
    # gliding free, no contact: each platform's legs hold up its plate and hardware
    d = Docking({"duration": 0.6, "contact": {"gap": 1.0}}, calibrate=False)
    for side in (d.lab.chaser, d.lab.target):
        side.platform = replace(side.platform, leg_effort=np.full(6, 1000.0))
    log = d.run()
    for side in (d.lab.chaser, d.lab.target):
        P = side.platform
        f = np.column_stack([log.column(f"{P.name}_f{i}") for i in range(1, 7)])
        assert np.isfinite(f).all()
        lengths = np.column_stack([log.column(f"{P.name}_l{i}") for i in range(1, 7)])
        for i in (10, 100):
            p, R = forward_kinematics(P, lengths[i])
            n = leg_vectors(P, p, R)
            n /= np.linalg.norm(n, axis=1)[:, None]
            weight = (plate_inertia(P).mass + side.hardware.mass) * 9.81
            assert f[i] @ n[:, 2] == pytest.approx(weight, rel=2e-3)
        assert log.summary["leg_force_peak"][P.name] == pytest.approx(np.abs(f).max())
    # a 1000 N effort is passed: the summary names the leg, when and by how much
    over = log.summary["leg_overload"]
    assert over is not None and "beyond its effort of 1000 N" in over
    assert dock({"duration": 0.3, "contact": {"gap": 1.0}}).summary["leg_overload"] is None


def test_commands_stay_within_limits_when_the_platform_cannot_follow():
    # a 2.8 m/s chaser: the aux (1 m/s) and the hexapod (2.1 m/s along x) carry it at first, until
    # the legs' stroke runs out
    log = dock({"duration": 1.0, "compensation": "none", "chaser": {"velocity": [2.8, 0, 0, 0, 0, 0]},
                "contact": {"gap": 1.5}})
    d = Docking({"contact": {"gap": 1.5}}, calibrate=False)
    for side, name in (("chaser", "slide"), ("target", "rotary")):
        P = d.lab.side(side).platform
        L = np.column_stack([log.column(f"{name}_l{i}") for i in range(1, 7)])
        aux = log.column(f"{name}_aux")
        assert np.isfinite(L).all() and np.isfinite(aux).all()
        assert (L >= P.length_min - 1e-12).all() and (L <= P.length_max + 1e-12).all()
        assert (aux >= P.aux.lower).all() and (aux <= P.aux.upper).all()
        assert np.abs(np.diff(L, axis=0)).max() <= P.leg_velocity.max() * 0.004 * (1 + 1e-6)
    # the first tick saturates; the spacecraft then does what the platform did (an inelastic stop)
    assert log.summary["saturated_ticks"] >= 1
    assert log.column("chaser_vx")[-1] < 2.0
    # and the run says it is no physics, from when
    assert log.summary["valid"] is False
    first = log.column("t")[np.flatnonzero(log.column("saturated"))[0]]
    assert f"on {log.summary['saturated_ticks']} ticks from t = {first:.3f} s" in log.summary["invalid_reason"]


def test_a_velocity_no_platform_can_follow_is_refused_before_anything_runs(tmp_path):
    # the slide where the run starts (the workspace strategy's rest, its hexapod 0.59 m along x):
    # its aux at 1 m/s and its hexapod at 1.59 m/s along x (the legs' 0.8 m/s through the inverse
    # Jacobian there), together 2.59 m/s; at neutral it would be 3.11
    from rss_pin.errors import ConfigError
    from rss_pin.platform.kinematics import fastest_scale, inverse_jacobian
    from rss_pin.platform.model import load_platform

    P = load_platform("slide")
    aux, offset = Docking({}, calibrate=False, prepare=False).run_start["chaser"]
    assert offset[0] == pytest.approx(0.59, abs=0.01) and np.allclose(offset[1:], 0.0, atol=1e-9)
    p, R = P.pose_from_offset(offset)
    J = inverse_jacobian(P, p, R)
    hexapod = P.leg_velocity.max() / np.abs(J[:, 0]).max()
    assert fastest_scale(P, aux, p, R, [1, 0, 0, 0, 0, 0]) == pytest.approx(P.aux.velocity + hexapod, rel=1e-9)
    assert P.aux.velocity + hexapod == pytest.approx(2.59, abs=0.01)
    cfg = tmp_path / "fast.yaml"
    cfg.write_text("chaser:\n  velocity: [5.0, 0, 0, 0, 0, 0]\n")
    with pytest.raises(ConfigError) as err:
        Docking(dock_config(cfg), source=cfg, calibrate=False)
    assert err.value.path == str(cfg) and err.value.key == "chaser.velocity"
    assert f"at most {P.aux.velocity + hexapod:.3g} m/s" in str(err.value) and "its aux at 1 m/s" in str(err.value)
    Docking({"chaser": {"velocity": [2.5, 0, 0, 0, 0, 0]}}, calibrate=False, prepare=False)  # followable


def test_logs_round_trip(tmp_path):
    log = _run("model", 1e5, 0.004)
    log.save(tmp_path / "run.csv")
    log.save(tmp_path / "run.parquet")
    csv = np.genfromtxt(tmp_path / "run.csv", delimiter=",", names=True)
    assert list(csv.dtype.names) == COLUMNS
    np.testing.assert_allclose(csv["contact_force"], log.column("contact_force"), rtol=1e-9)
    table = pq.read_table(tmp_path / "run.parquet")
    assert table.column_names == COLUMNS
    meta = json.loads(table.schema.metadata[b"rss_pin"])
    assert meta["kind"] == "dock" and meta["summary"]["restitution"] == log.summary["restitution"]
    # the energy column is the simulated spacecraft's kinetic energy
    m_c, m_t = 500.0, 800.0
    E = 0.5 * m_c * sum(log.column(f"chaser_v{a}") ** 2 for a in "xyz") + 0.5 * m_t * sum(
        log.column(f"target_v{a}") ** 2 for a in "xyz")
    np.testing.assert_allclose(log.column("energy"), E, rtol=1e-9, atol=1e-8)  # (and the spin its noise gives)


def test_cli_dock(tmp_path):
    cfg = tmp_path / "dock.yaml"
    cfg.write_text("duration: 1.0\ncontact: {gap: 0.02}\n")
    out = subprocess.run([sys.executable, "-m", "rss_pin.cli", "dock", str(cfg), "--out", str(tmp_path / "d.parquet"),
                          "--json", str(tmp_path / "s.json")], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    s = json.loads((tmp_path / "s.json").read_text())
    assert abs(s["restitution"] - s["restitution_ideal"]) < 0.01
    assert s["valid"] is True and s["invalid_reason"] is None and "warning" not in out.stderr
    # a slip of units the platforms cannot follow at all: refused before anything runs, the file named
    fast = tmp_path / "fast.yaml"
    fast.write_text("duration: 0.5\ncompensation: none\nchaser: {velocity: [5, 0, 0, 0, 0, 0]}\ncontact: {gap: 1.5}\n")
    out = subprocess.run([sys.executable, "-m", "rss_pin.cli", "dock", str(fast), "--out", str(tmp_path / "f.csv")],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 2 and f"{fast}: chaser.velocity: the slide platform can follow at most" in out.stderr
    assert not (tmp_path / "f.csv").exists()
    # one they follow until their legs' stroke runs out: a warning, and with --strict exit status 3
    fast.write_text("duration: 0.5\ncompensation: none\nchaser: {velocity: [2.8, 0, 0, 0, 0, 0]}\n"
                    "contact: {gap: 1.5}\n")
    for strict, code in ((False, 0), (True, 3)):
        out = subprocess.run([sys.executable, "-m", "rss_pin.cli", "dock", str(fast), "--out", str(tmp_path / "f.csv"),
                              *(["--strict"] if strict else [])], capture_output=True, text=True, timeout=300)
        assert out.returncode == code, out.stderr
        assert "rss-pin: warning: not physics: a platform could not follow its spacecraft" in out.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("chaser: {mass: -5}\n")
    out = subprocess.run([sys.executable, "-m", "rss_pin.cli", "dock", str(bad), "--out", str(tmp_path / "x.csv")],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "chaser.mass" in out.stderr and "-5" in out.stderr
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("rate,delay", [(250.0, 0.3), (1000.0, 0.1)])
def test_long_delays_and_fast_loops(rate, delay):
    # a delay of 75 or 100 ticks: the lab's and the loop's histories must reach that far back (the
    # delay told: its search over a 1 kHz probe of 28 axis fits is what test_response holds)
    log = dock({"rate": rate, "delay": delay, "delay_known": delay, "duration": 1.6, "contact": {"gap": 0.02}})
    s = log.summary
    assert abs(s["restitution"] - s["restitution_ideal"]) <= 0.01
    assert s["momentum_after"] == pytest.approx(s["momentum_before"], rel=0.005)
    # before the contact the compensated sensors read only the drives' 10 nm target steps, differenced
    # twice (87.5 kg x 1e-8 m / T^2: 0.06 N a step at 250 Hz, 0.9 N at 1 kHz): 2 % of the contact's peak
    before = log.column("t") < 0.3
    assert np.abs(log.column("chaser_fx")[before]).max() < 0.02 * s["peak_force"]


class _FaultyLab:
    """Wraps an emulated lab: at the given ticks (250 Hz, t >= 0) one reading is corrupted (NaN
    wrench, inf counts, counts off the axes' range)."""

    def __init__(self, lab, faults):
        self.lab, self.faults = lab, faults

    def sample(self, t):
        smp = self.lab.sample(t)
        fault = self.faults.get(round(t * 250)) if t >= 0 else None
        if fault == "nan wrench":
            smp.wrench["chaser"] = np.full(6, np.nan)
        elif fault == "inf counts":
            smp.feedback["target"] = np.where(np.arange(7) == 3, np.inf, smp.feedback["target"])
        elif fault == "counts off range":
            fb = np.array(smp.feedback["chaser"], float)
            fb[0] += 1e10  # 100 m of aux at 1e8 counts/m
            smp.feedback["chaser"] = fb
        return smp

    def __getattr__(self, name):
        return getattr(self.lab, name)


def test_corrupt_samples_are_dropped_held_and_counted_never_commanded():
    """Issue 12: in the loop a bad sample is dropped with the previous reading held and a flag
    raised; the run goes on, its commands finite and within the limits, its physics unchanged."""
    faults = {120: "nan wrench", 121: "nan wrench", 160: "inf counts", 170: "counts off range"}  # in contact

    class Faulty(Docking):
        def emulated_lab(self, seed_offset=0):
            return _FaultyLab(super().emulated_lab(seed_offset), faults if seed_offset == 0 else {})

    c = {**SHORT, "compensation": "model", "delay": 0.004}
    clean = dock(c)
    log = Faulty(c).run()
    assert log.summary["dropped_samples"] == 4
    np.testing.assert_array_equal(np.flatnonzero(log.column("dropped")), sorted(faults))
    assert np.isfinite(log.data).all()
    for name in ("slide", "rotary"):
        from rss_pin import load_platform

        P = load_platform(name)
        legs = np.column_stack([log.column(f"{name}_l{i}") for i in range(1, 7)])
        assert (legs >= P.length_min - 1e-9).all() and (legs <= P.length_max + 1e-9).all()
    # one held reading in the contact changes the restitution by little
    assert log.summary["restitution"] == pytest.approx(clean.summary["restitution"], abs=0.02)
    assert clean.summary["dropped_samples"] == 0


def test_commanded_history_is_the_poses_body_twist_and_its_change():
    """The loop's history of commanded plate poses (one flat array, grown when full): at a time
    between two ticks, the body twist of the tick that ends there (pin.log6 of the relative pose,
    over the tick) and its change over a tick, interpolated linearly between ticks -- through
    pushes far past the first capacity, with the queries lagging the pushes."""
    import pinocchio as pin

    from rss_pin import _kernels as K
    from rss_pin.simulator.loop import _Commanded

    rng = np.random.default_rng(3)
    dt, lag = 0.004, 45  # (the first queries reach back past the last growth)
    cmd = _Commanded(capacity=16)
    poses, times, out = [], [], np.empty(K.MOTION_SIZE)
    T = pin.SE3.Identity()
    for k in range(300):
        T = T * pin.exp6(pin.Motion(rng.normal(scale=0.02, size=6)))
        poses.append(T)
        times.append(k * dt)
        cmd.push(times[-1], T, np.zeros(7))
        if k > 100 and k % 3 == 0:  # (the first 100 pushes, unqueried, grow the history from 16)
            j = k - lag
            s = rng.uniform(0.0, 1.0)
            v = [pin.log6(poses[i - 1].inverse() * poses[i]).vector / dt for i in (j - 1, j, j + 1)]
            a = [(v[1] - v[0]) / dt, (v[2] - v[1]) / dt]
            K.cmd_motion(cmd.buf, times[j] + s * dt, dt, out)
            np.testing.assert_allclose(out[:6], v[1] + s * (v[2] - v[1]), rtol=0, atol=1e-9)
            np.testing.assert_allclose(out[6:12], a[0] + s * (a[1] - a[0]), rtol=0, atol=1e-6)
    assert cmd.buf.size == K.M_T + (1 + K.M_W) * 128  # grown for the first 100; the queries keep it from growing


def _first_tick_sensed():
    """A short docking's loop in the emulated lab (no calibration), its first sample sensed:
    ``(docking, lab, loop, row)``."""
    from rss_pin.simulator.loop import RunLoop

    d = Docking({"duration": 0.1}, calibrate=False)
    lab = d.emulated_lab(0)
    loop = RunLoop(d, d.new_bodies(True))
    d._prefill(lab, loop.runs, loop.prop)
    row = np.zeros(len(COLUMNS))
    loop.sense(lab.sample(0.0), 0.0, row)
    return d, lab, loop, row


def test_the_sense_in_one_call_equals_the_sense_call_by_call():
    """A lab's sample of int64 counts and float wrenches is screened, sensed and logged in one
    compiled call (sense_log_pair); the same sample as float counts takes the calls one by one (the
    screen, sense_pair, log_pair): the same row and wrenches, bit for bit, tick after tick; a wrench
    that is not finite is dropped on the first path as on the second (the last sample stands in)."""
    from rss_pin import _kernels as K

    runs = [_first_tick_sensed() for _ in range(2)]
    fused = K.sense_log_pair
    calls = []
    K.sense_log_pair = lambda *a: (calls.append(1), fused(*a))[1]
    try:
        for k in range(1, 40):
            out = []
            for j, (d, lab, loop, row) in enumerate(runs):
                smp = lab.sample(k * d.dt)
                if j:  # the call-by-call path: other types
                    smp.feedback = {s: c.astype(float) for s, c in smp.feedback.items()}
                if k % 10 == 0:
                    smp.wrench["chaser"] = np.full(6, np.nan)
                row[:] = 0.0
                W = loop.sense(smp, k * d.dt, row)
                out.append((row.copy(), {s: w.copy() for s, w in W.items()}))
                loop.advance(W, row)
                loop.allocate((k + 1) * d.dt, row)
                for s, counts in loop.counts.items():
                    lab.command(s, (k + 1) * d.dt, counts)
            (r0, w0), (r1, w1) = out
            np.testing.assert_array_equal(r0, r1)
            assert r0[COL["dropped"]] == float(k % 10 == 0)
            for s in w0:
                np.testing.assert_array_equal(w0[s], w1[s])
    finally:
        K.sense_log_pair = fused
    assert len(calls) == 39  # (the first path's every tick; the second's never)


def test_joint_feedback_without_a_pose_stops_the_tick_naming_the_side():
    """Encoder counts within every axis' range whose leg lengths no pose of the plate has (three
    legs at their shortest, three at their longest): the loop's forward kinematics cannot place
    the plate, and the tick raises, naming the platform and the joints, before any estimate moves."""
    from rss_pin.errors import ConvergenceError

    d, lab, loop, row = _first_tick_sensed()
    P = d.lab.target.platform
    smp = lab.sample(d.dt)
    smp.feedback["target"] = d.lab.target.counts(np.r_[0.0, [P.length_min[0]] * 3 + [P.length_max[0]] * 3])
    n_before = d.estimator.n
    with pytest.raises(ConvergenceError, match=r"forward kinematics of the joint feedback.*rotary joints \[0\.0, "):
        loop.sense(smp, d.dt, row)
    assert d.estimator.n == n_before


def test_the_gate_refuses_a_command_past_a_limit_or_nan_naming_it():
    """The last gate before the lab: a controller's joint that is NaN or past its limit (a defect
    upstream: the controller never makes one) raises, naming the side and the entry, and its encoder
    counts are not written (the last tick's stay), so nothing of it can be sent."""
    from rss_pin import _kernels as K
    from rss_pin.errors import OutOfRangeError

    d, lab, loop, row = _first_tick_sensed()
    loop.advance({s: np.zeros(6) for s in ("chaser", "target")}, row)
    loop.allocate(d.dt, row)
    before = {s: c.copy() for s, c in loop.counts.items()}
    ctl = loop.runs["target"].ctl
    P = d.lab.target.platform
    tick = ctl.tick
    for k, value, match in ((3, float("nan"), r"target command \[aux, l1..l6\]\[3\] is nan"),
                            (1, P.length_max[0] + 1e-3, r"target command \[aux, l1..l6\]\[1\] is 3\.45")):
        def bad(twist, k=k, value=value):
            out = tick(twist)
            ctl._X[K.X_Q + k] = value
            return out
        ctl.tick = bad
        with pytest.raises(OutOfRangeError, match=match):
            loop.allocate(2 * d.dt, row)
        np.testing.assert_array_equal(loop.counts["target"], before["target"])


# a lab that is not what the compensation assumes (issue 26): the loop measures the drives' delay and
# servo itself, and learns the contact's law; it is told neither
LAB_TRUTHS = [
    ({"delay": 0.004, "servo_lag": 0.005}, {}),
    ({"delay": 0.008, "servo_lag": 0.002}, {}),
    ({"delay": 0.004, "servo_bandwidth": 15.0}, {"stiffness": 1e6, "damping": 3000.0}),
    ({"delay": 0.008, "servo_lag": 0.003, "servo_bandwidth": 20.0}, {}),
    ({"delay": 0.004, "servo_lag": 0.005}, {"law": "hunt-crossley", "stiffness": 1e7, "damping": 3e7}),
    ({"delay": 0.008}, {"law": "power", "exponent": 2.0, "stiffness": 1e8, "damping": 1e8}),
]


@pytest.mark.parametrize("truth,law", LAB_TRUTHS)
def test_the_default_compensation_holds_through_servo_dynamics_and_unknown_laws(truth, law):
    c = {**SHORT, **truth, "contact": {**SHORT["contact"], **law}}
    d = Docking(c)
    log = d.run()
    e, e_ideal = log.summary["restitution"], d.ideal_restitution()
    assert abs(e - e_ideal) <= 0.01  # the aim (the bound: 0.02)
    assert log.summary["impulse_apart"] <= 0.02  # no phantom force
    assert abs(d.response.delay - truth["delay"]) < 5e-4  # measured, not told
    if law.get("law", "linear") != "linear":
        assert d.calibration["law"] == "power"
        assert d.estimator.exponent == pytest.approx(law.get("exponent", 1.5), abs=0.05)


def test_each_axis_its_own_servo_the_aux_slowest():
    # the aux a 5 ms lag and a 15 Hz mode, each leg a lag of its own: measured axis by axis, each
    # axis's commands delayed to reach the plan with the slowest, the workspace strategy's aux
    # running against the legs leaves no residual force, and the pair's momentum is kept
    lags = [0.005, 0.0, 0.001, 0.002, 0.003, 0.004, 0.0005]
    bws = [15.0, 35.0, None, 30.0, None, 25.0, None]
    c = {**SHORT, "delay": 0.006, "servo_lag": lags, "servo_bandwidth": bws}
    d = Docking(c)
    r = d.responses["chaser"]
    assert r.lag == pytest.approx(tuple(lags), abs=2e-4)
    eff = r.effective_delays
    np.testing.assert_allclose(d.alignment["chaser"], eff.max() - eff, atol=1e-12)
    assert d.alignment["chaser"][0] == 0.0 and d.motion_delay == pytest.approx(eff.max())
    log = d.run()
    s = log.summary
    # before the contact the lab's probe trails the simulated one by the approach speed times the
    # slowest axis's delay, steadily (unaligned, it wandered from 0 to 3 mm ahead)
    sim = simulated_penetration(log, pair_geometry(d.lab, d.tip_offset))
    free = (sim < -0.001) & (log.column("t") > 0.04) & (log.column("t") < 0.35)
    np.testing.assert_allclose(log.column("penetration")[free] - sim[free], -0.05 * d.motion_delay, atol=5e-5)
    assert abs(s["restitution"] - d.ideal_restitution()) <= 0.002
    assert s["impulse_apart"] <= 0.002
    assert s["momentum_after"] == pytest.approx(s["momentum_before"], rel=1e-4)


def test_a_noisy_lab_with_identified_hardware_a_hertzian_contact_and_servo_lag():
    c = {**SHORT, "noise": True, "payload": "identified", "servo_lag": 0.003,
         "contact": {**SHORT["contact"], "law": "hunt-crossley", "stiffness": 1e7, "damping": 3e7}}
    log = dock(c)
    assert abs(log.summary["restitution"] - log.summary["restitution_ideal"]) <= 0.05


def test_the_log_carries_the_spacecraft_s_attitude_and_angular_velocity():
    c = {**SHORT, "chaser": {"velocity": [0.05, 0, 0, 0.01, -0.02, 0.03]}}
    d = Docking(c)
    log = d.run()
    q = np.column_stack([log.column(f"chaser_q{k}") for k in "wxyz"])
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    w = np.column_stack([log.column(f"chaser_w{k}") for k in "xyz"])
    np.testing.assert_allclose(w[0], [0.01, -0.02, 0.03], atol=1e-12)
    # before contact the attitude advances by the angular velocity: q(t + dt) = exp(w dt) q(t)
    import pinocchio as pin

    R0 = pin.Quaternion(*q[0]).toRotationMatrix()  # (pin takes w, x, y, z in its constructor)
    R1 = pin.Quaternion(*q[1]).toRotationMatrix()
    np.testing.assert_allclose(pin.log3(R1 @ R0.T) / d.dt, w[0], atol=5e-4)


def test_thrusters_press_the_spacecraft_and_their_wrench_is_refused_when_not_six_numbers():
    from rss_pin.errors import ConfigError

    c = {**SHORT, "duration": 0.4, "chaser": {"velocity": [0, 0, 0, 0, 0, 0], "wrench": [5.0, 0, 0, 0, 0, 0]}}
    log = dock(c)
    v = log.column("chaser_vx")
    t = log.column("t")
    # free flight under 5 N on 500 kg: v = a t exactly until the gap closes
    np.testing.assert_allclose(v[t < 0.3], 5.0 / 500.0 * t[t < 0.3], atol=2e-5)
    with pytest.raises(ConfigError, match="chaser.wrench"):
        dock({"chaser": {"wrench": [1.0, 2.0]}})


def test_the_ideal_of_a_central_impact_is_the_closed_form():
    r = Docking({**SHORT}, prepare=False).ideal()
    e = restitution_1dof(1e5, 600.0, 500.0, 800.0)
    assert r["restitution"] == pytest.approx(e, abs=2e-4)
    assert r["restitution_normal"] == pytest.approx(e, abs=2e-4)
    np.testing.assert_allclose(r["normal"], [1.0, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("offset", [[0.15, 0.0], [0.0, -0.12], [0.1, 0.1]])
def test_the_ideal_s_normal_restitution_is_the_1dof_one_at_the_effective_mass(offset):
    # 1/m_eff = 1/m1 + 1/m2 + (r1 x n)^T I1^-1 (r1 x n) + (r2 x n)^T I2^-1 (r2 x n), rotations small
    d = Docking({**SHORT, "contact": {**SHORT["contact"], "offset": offset}}, prepare=False)
    r = d.ideal()
    n = np.array(r["normal"])
    inv = 0.0
    for side, lever in (("chaser", r["lever_chaser"]), ("target", r["lever_target"])):
        b = d.new_bodies(True)[side]
        I_L = b.R @ b.inertia @ b.R.T
        rn = np.cross(lever, n)
        inv += 1.0 / b.mass + rn @ np.linalg.solve(I_L, rn)
    m_eff = 1.0 / inv
    # (to first order: the bodies turn by a few mrad during the contact)
    assert r["restitution_normal"] == pytest.approx(restitution_1dof(1e5, 600.0, 2 * m_eff, 2 * m_eff), abs=4e-3)
    assert r["restitution"] < r["restitution_normal"] - 0.05  # the centres' x rate is another quantity


@pytest.mark.parametrize("offset,truth,friction", [
    ([0.15, 0.0], {}, 0.0),
    ([0.1, -0.2], {"delay": 0.008, "servo_lag": 0.004}, 0.0),
    # Coulomb friction, which the loop learns from the sensed tangential force and runs in its
    # model (the lab's, delayed and held over the tick, leaves the chaser's spin over 10 % off)
    ([0.1, -0.2], {"delay": 0.008, "servo_lag": 0.004}, 0.3),
])
def test_an_off_centre_impact_follows_the_6dof_ideal(offset, truth, friction):
    log = dock({**SHORT, **truth, "contact": {**SHORT["contact"], "offset": offset, "friction": friction}})
    s = log.summary
    assert abs(s["restitution"] - s["restitution_ideal"]) <= 0.01
    assert abs(s["restitution_normal"] - s["restitution_normal_ideal"]) <= 0.01
    d = Docking({**SHORT, "contact": {**SHORT["contact"], "offset": offset}}, prepare=False)
    for side in ("chaser", "target"):
        got, want = np.array(s["after"][side]), np.array(s["ideal_after"][side])
        assert np.abs(got[:3] - want[:3]).max() <= 0.02 * 0.05  # of the approach speed
        b = d.new_bodies(True)[side]
        I_L = b.R @ b.inertia @ b.R.T  # (the rotation over the run is small: the momentum's error dominates)
        L_got, L_want = I_L @ got[3:], I_L @ want[3:]
        assert np.linalg.norm(L_got - L_want) <= 0.05 * np.linalg.norm(L_want)


def test_each_force_is_paired_with_the_penetration_of_its_own_time():
    # a network lab's feedback is read a period before the force it meets: the penetration's rate is
    # taken over the drives' stamps, and the penetration carried at it to the force's time
    d = Docking(SHORT, prepare=False)
    d._d_prev, d._dd_last = None, 0.0
    v = 0.05  # m/s, the penetration's rate
    out = []
    for k, stamp in enumerate([0.0, 0.0037, 0.0081, 0.0081, 0.0119]):  # jittered, one repeated
        d._m[0] = v * stamp
        out.append(d._measured(0.004 * (k + 1), stamp, 0.004 * (k + 1) - 0.002))
    assert out[0][1] == 0.0  # no rate from one reading
    for k in (1, 2, 4):
        dd = out[k][1]
        assert dd == pytest.approx(v, rel=1e-9)
        assert out[k][0] == pytest.approx(v * (0.004 * (k + 1) - 0.002), rel=1e-9)
    assert out[3][1] == out[2][1]  # the same feedback again: the last rate, not zero
    # in the emulated lab each reading is of its tick's own time: the penetration as it was read
    d._d_prev = None
    d._m[0] = 0.001
    assert d._measured(0.1)[0] == 0.001


# (10 s: pressed end to end through a point on a frictionless face, the pair buckles in yaw -- the
# tip's lever turns the push into a torque of 40 N m/rad on the chaser, an e-folding of about 1.5 s --
# and the loop's rounding seeds that from 1e-7 rad: it stays below 1e-4 rad here, as in the ideal)
SUSTAINED = {"duration": 10.0, "delay": 0.008, "servo_lag": 0.005, "contact": {"gap": 0.002},
             "chaser": {"velocity": [0, 0, 0, 0, 0, 0], "wrench": [20.0, 0, 0, 0, 0, 0]},
             "target": {"velocity": [0, 0, 0, 0, 0, 0], "wrench": [-20.0, 0, 0, 0, 0, 0]}}


def test_sustained_contact_settles_on_the_thrusters_push():
    # thrusters press the two together with 20 N (zero total momentum): the contact force settles on
    # the push, through 8 ms of delay and 5 ms of servo lag; without compensation the bodies part
    log = dock(SUSTAINED)
    t, f = log.column("t"), log.column("contact_force")
    last = t > t[-1] - 4.0
    assert f[last].mean() == pytest.approx(20.0, rel=0.02)
    assert f[last].std() <= 1.0
    none = dock({**SUSTAINED, "compensation": "none", "duration": 6.0})
    tn, fn = none.column("t"), none.column("contact_force")
    assert fn[tn > 3.0].std() > 10.0 or none.column("penetration")[-1] < -0.005  # rings, or parts


@pytest.mark.parametrize("delay,servo", [(0.010, (0.005, 0.0, 0.7)), (0.0065, (0.003, 2 * np.pi * 20.0, 0.6))])
def test_the_commanded_motion_through_the_servo_model_is_what_the_emulated_axes_reach(delay, servo):
    # the loop's model of each joint's motion (cmd_motion: the commanded rate plus the measured
    # servo's deviation, at any fraction of a tick) against the emulated axes' own: the mean rate over
    # each sample interval and its change -- each axis its own servo (here the aux's, the legs none)
    import pinocchio as pin

    from rss_pin import _kernels as K
    from rss_pin.simulator.emulator import _Axes
    from rss_pin.simulator.loop import _Commanded

    dt = 0.004
    times = np.arange(-20, 200) * dt
    x = 0.01 * np.sin(7.0 * times) + 0.02 * np.maximum(times - 0.3, 0.0) ** 2  # a sway, then a push
    servos = np.zeros((7, 3))
    servos[0] = servo
    cmd = _Commanded()
    cmd.buf[K.M_SV:K.M_SV + K.SERVO_AXES] = servos.ravel()
    axes = _Axes(delay, servos)
    for t, xi in zip(times, x, strict=True):
        q = np.r_[xi, np.full(6, 0.5 * xi)]
        cmd.push(t, pin.SE3(np.eye(3), np.array([xi, 0.0, 0.0])), q)
        axes.push(t, q)
    # both servos start in the steady state of the first motion, long before the samples compared
    grid = np.arange(-18, 190) * dt
    reached = np.array([axes.reached(t) for t in grid])
    v_true = np.diff(reached, axis=0) / dt  # over each interval ending at grid[1:]
    a_true = np.diff(v_true, axis=0) / dt  # ... at grid[2:]
    samples = grid[30:]
    out = np.empty(K.MOTION_SIZE)
    for i, t in enumerate(samples):
        K.cmd_motion(cmd.buf, t - delay, dt, out)
        # the plate's commanded twist (x only) plus the aux's servo deviation's rate is the aux's reached rate
        assert out[0] + out[12] == pytest.approx(v_true[29 + i, 0], abs=1e-9)
        assert out[6] + out[19] == pytest.approx(a_true[28 + i, 0], abs=1e-6)
        assert out[13:19] == pytest.approx(np.zeros(6), abs=1e-15)  # the legs have no servo


def test_an_aux_slower_than_its_legs_under_jitter_leaves_the_contact_its_own():
    # each command datagram +-0.5 ms late or early, the aux a 15 Hz servo behind a 4 ms lag and
    # the legs 40 Hz: an aux that ran 0.3 m/s against its legs from the start (the workspace
    # strategy from the hexapod at neutral) made each datagram's jitter a jolt of the hardware's
    # inertia that the contact received (e 0.886 for 0.8485, 8.9 % of the impulse while apart);
    # from where its allocation rests the aux moves at the payload's pace
    aux_slow = {"chaser": [15.0] + [40.0] * 6, "target": [15.0] + [40.0] * 6}
    lag = {"chaser": [0.004] + [0.0] * 6, "target": [0.004] + [0.0] * 6}
    d = Docking({**SHORT, "delay": 0.004, "jitter": 0.0005, "servo_bandwidth": aux_slow, "servo_lag": lag})
    log = d.run()
    s = log.summary
    assert abs(s["restitution"] - d.ideal_restitution()) < 0.005
    assert s["impulse_apart"] < 0.02
    assert np.abs(np.diff(log.column("slide_aux"))).max() / d.dt < 0.05


def test_the_move_between_the_splits_keeps_the_plate_still_within_the_drives_limits():
    # lab run's way from the set-up's split (the hexapod at neutral) to the run's: a jerk-limited
    # aux, the legs following it by the inverse kinematics of the plate where it is
    from rss_pin.simulator.emulator import PlateFK

    d = Docking({"rate": 250.0}, calibrate=False, prepare=False)
    v, a, j = np.array([0.5] + [0.4] * 6), np.array([0.5] + [2.0] * 6), np.array([5.0] + [20.0] * 6)
    path = d.split_path("chaser", d.dt, v, a, j)
    side = d.lab.chaser
    assert len(path) > 100
    np.testing.assert_allclose(path[-1], d.start_joints("chaser"), atol=1e-12)
    fk = PlateFK(side.platform)
    for q in path[::25]:
        B = side.T_L0 * fk(q) * side.T_PB
        np.testing.assert_allclose(B.translation, d.B0["chaser"].translation, atol=1e-9)
        np.testing.assert_allclose(B.rotation, d.B0["chaser"].rotation, atol=1e-9)
    full = np.vstack([d.start_joints("chaser", run=False), path])
    rate = np.diff(full, axis=0) / d.dt
    assert (np.abs(rate) <= v * (1 + 1e-6)).all()
    assert (np.abs(np.diff(rate, axis=0)) / d.dt <= a * 1.05).all()
    assert np.abs(rate[-1]).max() < 1e-3  # (at rest at its end)
    assert len(d.split_path("target", d.dt, v, a, j)) == 0  # (the target's aux mid-track: no way to go)
