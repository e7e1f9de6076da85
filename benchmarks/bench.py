"""Benchmarks: medians per call, each beside a baseline measured in the same run.

    python benchmarks/bench.py --json bench.json

Writes ``{"NAME": {"median_us", "baseline_us", "baseline", "n", ...}}`` and prints a table.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

import numpy as np
from scipy.optimize import root

from rss_pin import ForwardKinematics, aux_interval, inverse_jacobian, leg_lengths, leg_lengths_batch, load_platform
from rss_pin.platform.kinematics import closed_configuration, inverse_jacobian_pinocchio
from rss_pin.platform.workspace import bisection_interval
from rss_pin.spatial import exp_so3, rpy_to_matrix_batch


def median_us(fn, args_list, repeat: int = 7) -> float:
    """Median over ``repeat`` passes of the mean time per call over ``args_list`` [us]."""
    fn(*args_list[0])  # warm (a path's first call: its lazy imports, its caches)
    per = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for a in args_list:
            fn(*a)
        per.append((time.perf_counter() - t0) / len(args_list) * 1e6)
    return statistics.median(per)


def trajectory(P, n, seed=0):
    """A smooth reachable path of n poses (1 kHz-like steps)."""
    t = np.linspace(0, 2 * np.pi, n)
    off = np.column_stack([0.3 * np.sin(t), 0.2 * np.sin(2 * t), 0.1 * np.cos(t),
                           0.15 * np.sin(3 * t), 0.1 * np.cos(2 * t), 0.2 * np.sin(t)])
    return [P.pose_from_offset(o) for o in off]


def bench_fk(P):
    poses = trajectory(P, 400)
    lengths = [leg_lengths(P, p, R) for p, R in poses]
    fk = ForwardKinematics(P)
    fk.solve(lengths[0])
    ours = median_us(fk.solve, [(L,) for L in lengths])

    state = {"p": poses[0][0].copy(), "R": poses[0][1].copy()}

    def scipy_fk(L):
        p0, R0 = state["p"], state["R"]

        def f(x):
            return leg_lengths(P, p0 + x[:3], exp_so3(x[3:]) @ R0, check=False) - L

        sol = root(f, np.zeros(6), method="hybr", tol=1e-12)
        state["p"], state["R"] = p0 + sol.x[:3], exp_so3(sol.x[3:]) @ R0

    base = median_us(scipy_fk, [(L,) for L in lengths], repeat=3)
    return {"median_us": ours, "baseline_us": base, "n": len(lengths),
            "baseline": "scipy.optimize.root (hybr) on the same leg equations, same warm start"}


def bench_interval(P, n=200):
    poses = trajectory(P, n)
    ours = median_us(lambda p, R: aux_interval(P, p, R), poses)
    base = median_us(lambda p, R: bisection_interval(P, p, R, tol=1e-9), poses[:20], repeat=3)
    return {"median_us": ours, "baseline_us": base, "n": n,
            "baseline": "march + bisection on the exact feasibility test to 1e-9"}


def bench_jacobian(P, n=200):
    poses = trajectory(P, n)
    ours = median_us(lambda p, R: inverse_jacobian(P, p, R), poses)
    qs = [(closed_configuration(P, p, R),) for p, R in poses[:50]]
    base = median_us(lambda q: inverse_jacobian_pinocchio(P, q), qs, repeat=3)
    return {"median_us": ours, "baseline_us": base, "n": n,
            "baseline": "the same 6x6 from Pinocchio's 36x43 constraint Jacobian (solve)"}


def bench_ik(P, n=200_000):
    rng = np.random.default_rng(0)
    off = rng.uniform(-1, 1, (n, 6)) * [0.4, 0.4, 0.25, 0.3, 0.3, 0.3]
    pos = P.neutral_position + off[:, :3]
    rot = rpy_to_matrix_batch(off[:, 3:])
    per = []
    for _ in range(5):
        t0 = time.perf_counter()
        leg_lengths_batch(P, pos, rot)
        per.append(time.perf_counter() - t0)
    t = statistics.median(per)
    loop = median_us(lambda p, R: leg_lengths(P, p, R, check=False), list(zip(pos[:2000], rot[:2000], strict=True)),
                     repeat=3)
    threads = _two_threads(lambda: leg_lengths_batch(P, pos, rot))
    return {"median_us": t / n * 1e6, "baseline_us": loop, "n": n, "poses_per_s": n / t, **threads,
            "baseline": "leg_lengths one pose at a time in a Python loop"}


def _two_threads(fn, repeat: int = 5) -> dict:
    """Whether a call gives up the GIL: the median wall time of two calls in one thread, one after
    the other, against the same two calls in two threads at once (2x: they ran side by side)."""
    import threading

    serial, parallel = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        fn()
        serial.append(time.perf_counter() - t0)
        workers = [threading.Thread(target=fn) for _ in range(2)]
        t0 = time.perf_counter()
        for w in workers:
            w.start()
        for w in workers:
            w.join()
        parallel.append(time.perf_counter() - t0)
    return {"two_calls_serial_s": statistics.median(serial), "two_calls_two_threads_s": statistics.median(parallel),
            "two_threads_speedup": statistics.median(serial) / statistics.median(parallel)}


def bench_controller_tick(P, strategy="workspace", n=3000, saturated=False):
    """A full tick on a smooth command within reach (or, ``saturated``, far beyond it), phase by
    phase, beside one qpsolvers call on the same QP."""
    import math

    import qpsolvers

    from rss_pin import _kernels as K
    from rss_pin.allocation.controller import Controller

    dt = 1e-3
    ctl = Controller(P, strategy, dt, aux=-1.0)

    def cmd(k):
        t = k * dt
        if saturated:
            return np.array([50.0, 20.0 * math.sin(t), 0.0, 0.0, 0.0, 5.0])
        w = 2 * math.pi / (n * dt)  # one period per pass: each timed pass starts where the last began
        return np.array([0.2 * math.cos(w * t), 0.05 * math.sin(w * t), 0.0, 0.0, 0.0, 0.02 * math.cos(w * t)])

    for k in range(200):
        ctl.step_twist(cmd(k))
    cmds = [(cmd(k),) for k in range(n)]
    tick = median_us(ctl.step_twist, cmds)
    c = ctl.ctx
    phases = {
        "context (IK, Jacobian, exact interval, shares)": median_us(
            lambda: K.tick_state(ctl.aux, ctl.pw, ctl.p, ctl.R, ctl._geo), [()] * n),
        "strategy": median_us(lambda: ctl.strategy.rate(c), [()] * n),
        # the tick's own QP set and solved: the command met (closed form, rss_pin._kernels.qp_met),
        # and the same command 50 times over, shrunk (proxsuite, warm-started); a saturated tick's
        # command is shrunk already
        **{name: median_us(
            lambda f=f: (ctl.qp.set(c.aux_share, f * c.twist_share, 0.0, ctl._lb, ctl._ub,
                                    (ctl._yaw[0], 0.0, ctl._yaw[1], ctl._yaw[2])), ctl.qp.solve()), [()] * n)
           for name, f in ((("QP, the command shrunk (proxsuite, warm)", 1.0),) if saturated else
                           (("QP, the command met (closed form)", 1.0),
                            ("QP, the command shrunk (proxsuite, warm)", 50.0)))},
        "exact step + limit check": median_us(
            lambda: K.advance(ctl.aux, ctl.pw, ctl.Rw, cmds[0][0], 1.0, 0.0, c.lengths, ctl._geo), [()] * n),
    }
    qp = ctl.qp
    G, h = np.vstack([qp.C, -qp.C]), np.array([qp.u[0], -qp.l[0]])
    base = median_us(lambda: qpsolvers.solve_qp(qp.H, qp.g, G, h, qp.A, qp.b, qp.lb, qp.ub, solver="proxqp",
                                                eps_abs=1e-10, eps_rel=0.0), [()] * 300, repeat=5)
    return {"median_us": tick, "baseline_us": base, "n": n, "strategy": strategy,
            "baseline": "one qpsolvers.solve_qp(..., solver='proxqp') on the same QP (no tick around it)",
            "phases_us": phases}


def bench_identify():
    """The paper's program at 250 Hz (the first 62,500 samples): estimation + joint fit, beside a
    plain per-sample loop building the same regressor with ``pin.bodyRegressor``."""
    import warnings

    import pinocchio as pin

    from rss_pin.zerog.estimation import offline
    from rss_pin.zerog.identification import IdentifiabilityWarning, identify_log
    from rss_pin.zerog.payload import sensor_motion
    from rss_pin.zerog.synthetic import SensorLog, make_log, paper_program, ur20_payload

    P = load_platform("slide")
    full = make_log(P, ur20_payload(P), paper_program(P))
    n = 62_500
    log = SensorLog(full.t[:n], full.position[:n], full.quaternion[:n], full.wrench[:n])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        ours = median_us(lambda: identify_log(log, P.sensor_placement, "joint"), [()], repeat=5)

    def loop():
        v, a = offline(log.t, log.position, log.quaternion)
        v_S, a_S = sensor_motion(P.sensor_placement, log.rotations, v, a)
        A = np.zeros((6 * n, 16))
        for k in range(n):
            A[6 * k:6 * k + 6, :10] = -pin.bodyRegressor(pin.Motion(v_S[k]), pin.Motion(a_S[k]))
            A[6 * k:6 * k + 6, 10:] = np.eye(6)
        return np.linalg.lstsq(A, log.wrench.reshape(-1), rcond=None)[0]

    base = median_us(loop, [()], repeat=3)
    from rss_pin.zerog.payload import body_regressor_batch

    v, a = offline(log.t, log.position, log.quaternion)
    v_S, a_S = sensor_motion(P.sensor_placement, log.rotations, v, a)
    threads = _two_threads(lambda: body_regressor_batch(v_S, a_S))
    return {"median_us": ours, "baseline_us": base, "n": n, "median_s": ours * 1e-6,
            **{"regressor_" + k: x for k, x in threads.items()},
            "baseline": "the same fit with the regressor built sample by sample (pin.bodyRegressor loop)"}


def bench_compensate():
    """Streaming causal compensation per sample, beside a plain per-sample NumPy loop doing the
    same polynomial fit and ``pin.rnea``."""
    import pinocchio as pin

    from rss_pin.zerog.estimation import causal_weights
    from rss_pin.zerog.payload import Compensator, StreamingCompensator
    from rss_pin.zerog.synthetic import dynamic_program, make_log, ur20_payload

    P = load_platform("slide")
    pl = ur20_payload(P)
    log = make_log(P, pl, dynamic_program(P, duration=12.0), rate=1000.0)
    samples = list(zip(log.position, log.quaternion, log.wrench, strict=True))
    sc = StreamingCompensator(pl, P.sensor_placement, 1e-3)
    ours = median_us(sc.update, samples, repeat=5)
    W = causal_weights(1e-3, 0.16, 3)
    comp = Compensator(pl, P.sensor_placement)
    hist = []

    def plain(p, q, F):
        hist.append(np.concatenate([p, q]))
        if len(hist) < W.shape[1]:
            return F
        d = W @ np.array(hist[-W.shape[1]:])
        qq, q1, q2 = d[0, 3:], d[1, 3:], d[2, 3:]
        w, x = qq[0], qq[1:]
        om = 2 * (w * q1[1:] - q1[0] * x - np.cross(x, q1[1:]))
        al = 2 * (w * q2[1:] - q2[0] * x - np.cross(x, q2[1:]))
        R = pin.Quaternion(q[0], q[1], q[2], q[3]).matrix()
        v = R.T @ d[1, :3]
        a = R.T @ d[2, :3] - np.cross(om, v)
        return comp.external_wrench(F, R, np.r_[v, om], np.r_[a, al])

    base = median_us(plain, samples, repeat=3)
    return {"median_us": ours, "baseline_us": base, "n": len(samples),
            "baseline": "plain per-sample loop: NumPy polynomial fit over the window + pin.rnea"}


def _work(k: int) -> int:
    x = 0
    for i in range(k):
        x += i
    return x


def _work_size(us: float) -> int:
    """The ``k`` of :func:`_work` that takes about ``us`` here and now (scaled twice, on medians)."""
    def took(k):
        ts = []
        for _ in range(21):
            t0 = time.perf_counter()
            _work(k)
            ts.append((time.perf_counter() - t0) * 1e6)
        return statistics.median(ts)

    k = 1000
    while took(k) < 20.0:
        k *= 2
    for _ in range(2):
        k = max(1, int(k * us / took(k)))
    return k


def _fixed_work_us(us: float, n: int) -> np.ndarray:
    """``n`` timings [us] of one fixed piece of pure Python work that takes about ``us``, back to
    back: what the machine alone adds to the tail of a loop of that length (its interrupts, its
    other tenants)."""
    k = _work_size(us)
    out = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        _work(k)
        out[i] = (time.perf_counter() - t0) * 1e6
    return out


def bench_dock_tick(rounds: int = 3):
    """One simulator-loop tick (two sensors, two compensations, two spacecraft, two allocations, the
    emulated lab) over 6 s dockings at 250 Hz with the default compensation: median and 99th
    percentile of every tick of ``rounds`` dockings, beside qpsolvers calls on the chaser's
    allocation QP made between them (the same run, alternated, so that the machine's drift
    reaches both alike)."""
    import qpsolvers

    from rss_pin.allocation.controller import Controller
    from rss_pin.simulator.loop import Docking

    ctl = Docking({"duration": 0.1}, calibrate=False)
    c = Controller(ctl.lab.chaser.platform, "workspace", ctl.dt, aux=ctl.prepare_aux["chaser"])
    for _ in range(50):
        c.step_twist(np.array([0.05, 0, 0, 0, 0, 0]))
    qp = c.qp
    G, h = np.vstack([qp.C, -qp.C]), np.array([qp.u[0], -qp.l[0]])
    ticks, contact, base, walls = [], [], [], []
    for _ in range(rounds):
        d = Docking()
        t0 = time.perf_counter()
        log = d.run()
        walls.append(time.perf_counter() - t0)
        ticks.append(log.tick_times * 1e6)
        contact.append((log.column("contact_force") > 0)[:-1])
        for _ in range(200):
            t1 = time.perf_counter()
            qpsolvers.solve_qp(qp.H, qp.g, G, h, qp.A, qp.b, qp.lb, qp.ub, solver="proxqp", eps_abs=1e-10,
                               eps_rel=0.0)
            base.append((time.perf_counter() - t1) * 1e6)
    ticks, contact = np.concatenate(ticks), np.concatenate(contact)
    fixed = _fixed_work_us(float(np.median(ticks)), len(ticks))
    return {"median_us": float(np.median(ticks)), "p99_us": float(np.percentile(ticks, 99)),
            "fixed_work_median_us": float(np.median(fixed)), "fixed_work_p99_us": float(np.percentile(fixed, 99)),
            "contact_median_us": float(np.median(ticks[contact])), "baseline_us": statistics.median(base),
            "n": len(ticks), "runs": rounds, "run_6s_wall_s": float(np.median(walls)),
            "restitution": log.summary["restitution"],
            "baseline": "one qpsolvers.solve_qp(..., solver='proxqp') on the chaser's allocation QP"}


def bench_controller_hook(n: int = 4000):
    """The user's controller's hook in the loop (:class:`~rss_pin.simulator.gnc.ControlChain`), a
    call a tick on a docking's bodies: the hook alone (a controller that returns zeros), and with a
    navigation model (noise, bias, latency) and pulse-width thrusters, against the bare controller
    called with states made beforehand (the user's own cost, the baseline). Calls alternated, so
    that the machine's drift reaches all three alike."""
    from rss_pin.simulator.gnc import ControlChain, SpacecraftState
    from rss_pin.simulator.loop import Docking, RunLoop

    zero = (np.zeros(6), np.zeros(6))

    def control(t, chaser, target):
        return zero

    nav = {"position_noise": 1e-3, "velocity_noise": 1e-4, "position_bias": [0.01, 0, 0], "latency": 0.008}
    thr = {"max_force": [20.0, 20.0, 20.0], "pwm_period": 0.04, "min_impulse": 0.01}
    d = Docking({"duration": 0.1, "navigation": nav, "thrusters": thr}, controller=control, calibrate=False)
    loop = RunLoop(d, d.new_bodies(True))
    plain = ControlChain(control, "bench", {**d.config, "navigation": None, "thrusters": None}, d.dt)
    full = ControlChain(control, "bench", d.config, d.dt)
    W = {s: np.zeros(6) for s in ("chaser", "target")}
    b = loop.bodies
    states = {s: SpacecraftState(x.c.copy(), np.array([1.0, 0, 0, 0]), x.twist, W[s], x.mass) for s, x in b.items()}
    times = {"bare": [], "hook": [], "full": []}
    clock = time.perf_counter
    for k in range(n):
        t = k * d.dt
        t0 = clock()
        control(t, states["chaser"], states["target"])
        t1 = clock()
        plain(t, b, W, loop.geo, k)
        t2 = clock()
        full(t, b, W, loop.geo, k)
        t3 = clock()
        times["bare"].append(t1 - t0), times["hook"].append(t2 - t1), times["full"].append(t3 - t2)
    med = {k: float(np.median(v)) * 1e6 for k, v in times.items()}
    p99 = {k: float(np.percentile(v, 99)) * 1e6 for k, v in times.items()}
    return {"median_us": med["hook"], "p99_us": p99["hook"], "baseline_us": med["bare"],
            "hook_added_us": med["hook"] - med["bare"], "navigation_thrusters_added_us": med["full"] - med["hook"],
            "full_median_us": med["full"], "full_p99_us": p99["full"], "n": n,
            "baseline": "the bare controller called with its states made beforehand"}


def bench_fmu_controller(n: int = 4000):
    """An FMU controller's call (:class:`~rss_pin.simulator.fmu.FmuController`: the inputs set, a
    co-simulation step, the outputs read) on a unit built here with pythonfmu, against the same law
    as a Python function (the baseline), called alternately with the same states."""
    import subprocess
    import sys
    import tempfile

    from rss_pin.simulator.fmu import FmuController
    from rss_pin.simulator.gnc import Ports, SpacecraftState

    folder = Path(tempfile.mkdtemp())
    (folder / "Brake.py").write_text(
        "from pythonfmu import Fmi2Causality, Fmi2Slave, Real\n\n\nclass Brake(Fmi2Slave):\n"
        "    def __init__(self, **kw):\n        super().__init__(**kw)\n"
        "        self.chaser_vx = self.target_vx = self.chaser_fx = 0.0\n        self.chaser_mass = 500.0\n"
        "        for v in ('chaser_vx', 'target_vx', 'chaser_mass'):\n"
        "            self.register_variable(Real(v, causality=Fmi2Causality.input))\n"
        "        self.register_variable(Real('chaser_fx', causality=Fmi2Causality.output))\n\n"
        "    def do_step(self, t, h):\n"
        "        self.chaser_fx = self.chaser_mass * 2.0 * (0.02 - (self.chaser_vx - self.target_vx))\n"
        "        return True\n")
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(folder / "Brake.py"), "-d", str(folder)],
                   check=True, capture_output=True)
    unit = FmuController(folder / "Brake.fmu")
    ports = Ports(np.zeros(3), np.array([1.0, 0, 0, 0]), 0.1, 0.05, np.array([-1.0, 0, 0]))
    c = SpacecraftState(np.zeros(3), np.array([1.0, 0, 0, 0]), np.array([0.05, 0, 0, 0, 0, 0]), np.zeros(6), 500.0,
                        ports)
    tg = SpacecraftState(np.ones(3), np.array([1.0, 0, 0, 0]), np.zeros(6), np.zeros(6), 800.0, ports)

    def python(t, chaser, target):
        return np.array([chaser.mass * 2.0 * (0.02 - (chaser.twist[0] - target.twist[0])), 0, 0, 0, 0, 0]), np.zeros(6)

    times = {"fmu": [], "python": []}
    clock = time.perf_counter
    for k in range(n):
        t0 = clock()
        unit(k * 0.004, c, tg)
        t1 = clock()
        python(k * 0.004, c, tg)
        t2 = clock()
        times["fmu"].append(t1 - t0), times["python"].append(t2 - t1)
    unit.close()
    med = {k: float(np.median(v)) * 1e6 for k, v in times.items()}
    return {"median_us": med["fmu"], "p99_us": float(np.percentile(times["fmu"], 99)) * 1e6,
            "baseline_us": med["python"], "n": n,
            "baseline": "the same law as a Python controller, called with the same states"}


def bench_dock_tick_paced(rate: float = 250.0, duration: float = 3.0):
    """The simulator loop's tick on a real-time schedule: the same docking's ticks at ``rate`` Hz,
    waiting between them by sleeping or by spinning (as ``rss-pin lab run``'s ``wait``), beside
    the same ticks back to back, in the same run. What a tick costs when the core has idled before
    it -- the lab loop's case -- is not what it costs back to back."""
    from rss_pin.simulator.loop import Docking

    class Pace:  # given each row after its tick is timed (as a live view): waits for the next tick's time
        def __init__(self, wait):
            self.wait, self.due = wait, time.monotonic()

        def push(self, row):
            self.due += 1.0 / rate
            while (left := self.due - time.monotonic()) > 0:
                if self.wait == "sleep":
                    time.sleep(left)

    d = Docking()
    d.run(0.2)
    res = {w or "back_to_back": d.run(duration, view=Pace(w) if w else None).tick_times * 1e6
           for w in (None, "sleep", "spin")}
    med = {k: float(np.median(v)) for k, v in res.items()}
    return {"median_us": med["sleep"], "baseline_us": med["back_to_back"], "n": len(res["sleep"]), "rate_hz": rate,
            "median_by_wait_us": med, "p99_by_wait_us": {k: float(np.percentile(v, 99)) for k, v in res.items()},
            "baseline": "the same ticks back to back in the same run"}


def bench_view():
    """The live view's cost to the loop: 6 s dockings at 250 Hz with and without ``--view``'s
    LiveView (not paced: the ticks back to back, as in dock_tick), alternated three times each,
    every tick's time pooled; ``push`` alone; and what the view's process spends on a frame
    (forward kinematics and the scene's updates of both platforms)."""
    from rss_pin.simulator.loop import COLUMNS, Docking
    from rss_pin.viz.live import LiveView
    from rss_pin.viz.replay import Frames, open_server, read_run, stop_server
    from rss_pin.viz.scene import LabScene

    ticks = {"without": [], "with": []}
    with LiveView("dock", COLUMNS, port=0) as view:
        for _ in range(3):
            for key, v in (("without", None), ("with", view)):
                log = Docking().run(view=v)
                ticks[key].append(log.tick_times * 1e6)
        row = log.data[100].copy()
        push = []
        for _ in range(20000):
            t1 = time.perf_counter()
            view.push(row)
            push.append(time.perf_counter() - t1)
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "d.parquet"
        log.save(path)
        frames = Frames(read_run(path))
    server = open_server(port=0)
    try:
        scene = LabScene(server, frames.run.lab)
        draw = []
        for k in range(len(frames)):
            t1 = time.perf_counter()
            scene.show(frames.configurations(k), frames.arrow(k))
            draw.append(time.perf_counter() - t1)
    finally:
        stop_server(server)
    out = {}
    for key, v in ticks.items():
        a = np.concatenate(v)
        out[key] = {"median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)), "n": len(a)}
    return {"median_us": out["with"]["median_us"], "baseline_us": out["without"]["median_us"],
            "p99_us": out["with"]["p99_us"], "baseline_p99_us": out["without"]["p99_us"], "n": out["with"]["n"],
            "push_median_us": float(np.median(push) * 1e6), "frame_draw_median_ms": float(np.median(draw) * 1e3),
            "baseline": "the same dockings' ticks without the view, alternated in the same run"}


def bench_first_run(duration: float = 2.0):
    """A new user's first docking: the wheel built from a clean folder, installed in a fresh virtual
    environment (its dependencies this environment's, as tests/test_wheel.py does), then ``rss-pin
    dock`` of ``duration`` run twice, each in a new process. With the kernels compiled when the wheel
    is built, the first run costs what the second does."""
    import subprocess
    import sys
    import tempfile

    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                        "-Cbuild-dir=" + str(tmp / "build"), "-w", str(tmp / "dist"), str(root)], check=True,
                       capture_output=True)
        build = time.perf_counter() - t0
        venv = tmp / "venv"
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        py = venv / "bin" / "python"
        wheel = next((tmp / "dist").glob("rss_pin-*.whl"))
        subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)], check=True)
        purelib = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                 check=True, capture_output=True, text=True).stdout.strip()
        deps = [p for p in sys.path if p.startswith(sys.prefix) and Path(p).is_dir()]
        (Path(purelib) / "zz_rss_pin_bench_deps.pth").write_text("\n".join(deps) + "\n")
        (tmp / "dock.yaml").write_text(f"duration: {duration}\n")
        walls = []
        for k in range(2):
            t0 = time.perf_counter()
            subprocess.run([str(venv / "bin" / "rss-pin"), "dock", str(tmp / "dock.yaml"), "--out",
                            str(tmp / f"dock{k}.parquet")], check=True, capture_output=True, cwd=tmp)
            walls.append(time.perf_counter() - t0)
    return {"median_us": walls[0] * 1e6, "baseline_us": walls[1] * 1e6, "n": 1, "first_s": walls[0],
            "second_s": walls[1], "wheel_build_s": build, "duration_s": duration,
            "baseline": "the same command's second run"}


README_ROWS = (
    ("fk_warm", "`fk_warm`", "`scipy.optimize.root` (hybr) on the same equations, same warm start"),
    ("workspace_interval", "`workspace_interval` (slide, x)", "march + bisection on the exact feasibility test"),
    ("workspace_interval_yaw", "`workspace_interval_yaw` (rotary)", "the same for yaw"),
    ("jacobian", "`jacobian`", "the same 6x6 from Pinocchio's constraint Jacobian"),
    ("ik_batch", "`ik_batch`", "`leg_lengths` one pose at a time"),
    ("controller_tick", "`controller_tick` (slide, `workspace`)",
     'one `qpsolvers.solve_qp(..., solver="proxqp")` on the same QP'),
    ("controller_tick_rotary", "`controller_tick_rotary`", "the same"),
    ("controller_tick_saturated", "`controller_tick_saturated` (slide, command far past the limits)", "the same"),
    ("identify_62500", "`identify_62500`",
     "the same fit, the regressor built sample by sample with `pin.bodyRegressor`"),
    ("compensate_sample", "`compensate_sample` (streaming, causal)",
     "a plain per-sample NumPy loop: the same fit + `pin.rnea`"),
    ("dock_tick", "`dock_tick` (simulator loop, both platforms, emulated lab)",
     'one `qpsolvers.solve_qp(..., solver="proxqp")` on the allocation QP'),
    ("first_run", "`first_run` (`rss-pin dock`, 2 s, a fresh install)", "the same command's second run"),
)


def _warm_worker():
    """A worker's first docking imports rss_pin and builds the models: done before timing."""
    from rss_pin.sweep import run_point

    run_point("dock", {"duration": 0.1, "contact": {"gap": 0.02}}, {})


def bench_sweep_scaling(points: int = 12):
    """Sweep throughput: ``points`` dockings (each >= 1 s of work) on warm local clusters of 1 and 2
    workers against the serial loop (warm too), all in this run; the clusters' start-up is timed apart."""
    import tempfile

    from rss_pin.sweep import dask_client, run_sweep

    doc = {"job": "dock", "base": {"duration": 5.0, "contact": {"gap": 0.02}},
           "grid": {"delay": [0.001 * k for k in range(points)]}}
    wall, startup = {}, {}
    _warm_worker()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        assert run_sweep(doc, Path(tmp) / "serial.parquet", workers=0)["computed"] == points
        wall["serial"] = time.perf_counter() - t0
        for workers in (1, 2):
            t0 = time.perf_counter()
            with dask_client(workers=workers) as client:
                client.run(_warm_worker)
                startup[workers] = time.perf_counter() - t0
                t1 = time.perf_counter()
                stats = run_sweep(doc, Path(tmp) / f"{workers}.parquet", scheduler=client.scheduler.address)
                wall[workers] = time.perf_counter() - t1
            assert stats["computed"] == points
    task_s = wall["serial"] / points
    return {"median_us": wall[2] / points * 1e6, "baseline_us": task_s * 1e6, "n": points, "task_s": task_s,
            "wall_s": {"serial": wall["serial"], "1 worker": wall[1], "2 workers": wall[2]},
            "startup_s": {"1 worker": startup[1], "2 workers": startup[2]},
            "speedup_1": wall["serial"] / wall[1], "speedup_2": wall["serial"] / wall[2],
            "baseline": f"the same {points} dockings run serially in one process (per point)"}


def _lab_cpus() -> tuple[list | None, list | None]:
    """As a lab computer runs its loop: the runtime's on a core of its own, spinning between ticks,
    the emulator (and everything else) on the others -- ``(runtime's, emulator's)``, or ``(None,
    None)`` on a machine of one CPU. At normal priority: a SCHED_FIFO thread that spins is throttled
    by the kernel (``sched_rt_runtime_us``, by default 95 % of each second) for 50 ms a second."""
    cpus = sorted(os.sched_getaffinity(0))
    return ([cpus[-1]], cpus[:-1]) if len(cpus) > 1 else (None, None)


def _lab_config(tmp: Path, rate: float, watchdog: int) -> Path:
    """A lab configuration on free ports whose emulated chaser stands at the docking start, the
    runtime's loop on a core of its own (:func:`_lab_cpus`, ``wait: spin``)."""
    import socket

    import yaml

    from rss_pin.hardware.config import PLATFORMS, defaults
    from rss_pin.simulator.lab import load_lab
    from rss_pin.simulator.loop import Docking

    c = defaults()
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(7)]
    for sk in socks:
        sk.bind(("127.0.0.1", 0))
    ports = iter([sk.getsockname()[1] for sk in socks])
    for sk in socks:
        sk.close()
    for p in PLATFORMS:
        c["sensors"][p]["port"], c["drives"][p]["port"] = next(ports), next(ports)
    c["operator"]["chaser"], c["operator"]["target"], c["control"]["port"] = next(ports), next(ports), next(ports)
    c["rate"], c["watchdog_ticks"], c["tare_samples"] = rate, watchdog, 50
    c["lateness_ticks"] = None  # (the bench measures the ticks' lateness: a late one is counted, not held)
    c["cpus"], c["emulator"]["cpus"] = _lab_cpus()
    c["wait"] = "spin" if c["cpus"] else "sleep"
    c["emulator"]["start_aux"]["slide"] = float(Docking({**c["docking"], "rate": rate}, lab=load_lab(),
                                                        prepare=False).prepare_aux["chaser"])
    path = tmp / f"lab_{int(rate)}.yaml"
    path.write_text(yaml.safe_dump(c, sort_keys=False))
    return path


def _emulated(cfg: Path, duration: float, argv: list) -> None:
    """``argv`` (a process) against ``rss-pin lab emulate cfg`` of ``duration`` s and more."""
    import subprocess
    import sys

    em = subprocess.Popen([sys.executable, "-m", "rss_pin.cli", "lab", "emulate", str(cfg), "--duration",
                           str(duration + 40)], stdout=subprocess.PIPE, text=True)
    try:
        em.stdout.readline()  # "emulating the lab: ..."
        subprocess.run(argv, check=False, timeout=duration + 90, stdout=subprocess.DEVNULL)
    finally:
        em.terminate()
        em.wait(10)


FLOOR_PIECES = (0.0, 0.25, 0.5, 0.75)  # of the lab run's compute median: the in-loop floor's fixed work
FLOOR_SIZING = 200  # ticks of each piece, twice, that size it on the loop's CPU and schedule (not reported)


def lab_floor_run(cfg: str, log: str, duration: float, us: list, out: str) -> None:
    """The lab run of ``cfg`` with its docking's tick -- sense, advance, allocate -- replaced by a
    fixed piece of pure Python work (:func:`_work`), the platforms held where the run began: the
    loop's own floor, with everything else as it is (the datagrams in and out, the watchdogs, the
    command gate, the log, the emulator on the other CPU). Pieces of each size in ``us`` (0: none)
    are taken in turn, tick by tick, and sized on the run's own first ticks (work run between waits
    runs at another speed than back to back). Writes to ``out`` each piece's index per run tick
    and the work's own timings [us]."""
    from rss_pin.hardware import runtime as rt
    from rss_pin.hardware.config import lab_config

    ks = [_work_size(x) if x > 0 else 0 for x in us]
    took = [[] for _ in us]
    order = []

    class FixedWork(rt.LabRuntime):
        def _tick(self, t, row, log):
            if self.mode != rt.RUN:
                return super()._tick(t, row, log)
            j = len(order) % len(ks)
            order.append(j)
            t0 = time.perf_counter()
            _work(ks[j])
            took[j].append((time.perf_counter() - t0) * 1e6)
            if len(order) in (len(ks) * FLOOR_SIZING, 2 * len(ks) * FLOOR_SIZING):
                for i, (k, x) in enumerate(zip(ks, us, strict=True)):
                    if k:
                        ks[i] = max(1, int(k * x / statistics.median(took[i][-FLOOR_SIZING:])))
            return self._gated({s: self.axes[s].q.copy() for s in rt.SIDES}, t, log)

    FixedWork(lab_config(cfg), Path(log), duration, None, None).run()
    Path(out).write_text(json.dumps({"order": order, "took": took}))


def _lab_floor(tmp: Path, rate: float, watchdog: int, duration: float, us: list, tries: int = 2) -> dict:
    """:func:`lab_floor_run` against the emulator, a process of its own: for each piece, the work's
    own median, and the loop's compute median and 99th percentile over its ticks after the sizing
    (``None`` with no such tick). A run that holds (a stall of the machine past the watchdogs) before
    a quarter of its duration is run again, up to ``tries`` runs: the figures are of the run with the
    most ticks, its holds and the runs made beside them."""
    import sys

    from rss_pin.hardware.runlog import read_run_log

    best = None
    for attempt in range(1, tries + 1):
        cfg = _lab_config(tmp, rate, watchdog)
        log, out = tmp / f"floor_{int(rate)}_{attempt}.parquet", tmp / f"floor_{int(rate)}_{attempt}.json"
        code = (f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import bench; "
                f"bench.lab_floor_run({str(cfg)!r}, {str(log)!r}, {duration!r}, {list(us)!r}, {str(out)!r})")
        _emulated(cfg, duration, [sys.executable, "-c", code])
        cols, _, _, summary = read_run_log(log)
        comp = cols["compute"][cols["mode"] == 2] * 1e6
        got = json.loads(out.read_text()) if out.exists() else {"order": [], "took": [[] for _ in us]}
        order = np.asarray(got["order"], int)
        # (the first row logged in the run's mode is the tare's last tick, which began the run)
        if not 0 <= len(comp) - len(order) <= 1:
            raise RuntimeError(f"the floor's run logged {len(comp)} run ticks, its tick counted {len(order)}")
        comp = comp[len(comp) - len(order):]
        skip = 2 * len(us) * FLOOR_SIZING
        pieces = []
        for j, x in enumerate(us):
            c = comp[skip:][order[skip:] == j]
            took = np.asarray(got["took"][j][2 * FLOOR_SIZING:])
            pieces.append({"work_us": x, "ticks": int(len(c)),
                           **({"work_median_us": float(np.median(took)), "compute_median_us": float(np.median(c)),
                               "compute_p99_us": float(np.percentile(c, 99))} if len(c) else
                              {"work_median_us": None, "compute_median_us": None, "compute_p99_us": None})})
        if best is None or pieces[0]["ticks"] > best["pieces"][0]["ticks"]:
            best = {"pieces": pieces, "holds": [h["reason"] for h in summary["holds"]]}
        if len(order) >= 0.25 * duration * rate:
            break
    return {**best, "runs": attempt}


def bench_lab_loop(duration: float = 20.0, watchdog: float = 0.04):
    """``rss-pin lab run`` against ``rss-pin lab emulate`` (two processes, UDP on 127.0.0.1) at
    250 Hz and 1 kHz for ``duration`` s of docking each: the tick's compute time and the period's
    error (wake-up against the schedule), median and 99th percentile, over the run's ticks, and
    the deadlines missed (a tick that ended after the next one was due) and the commands that
    reached the drives late (sent after the transport delay had passed since their tick's
    deadline: the drives extrapolate, then catch up). The watchdogs wait ``watchdog`` s at either
    rate (10 ticks at 250 Hz, 40 at 1 kHz): this shared machine stalls a process for tens of ms
    now and then, and ten ticks at 1 kHz held most of its runs there before their docking ended.
    Then the 1 kHz aim's floor, the same run with fixed work in place of the docking's tick
    (:func:`lab_floor_run`)."""
    import sys
    import tempfile

    from rss_pin.hardware.runlog import read_run_log

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rate in (250.0, 1000.0):
            cfg = _lab_config(Path(tmp), rate, int(round(watchdog * rate)))
            log = Path(tmp) / f"run_{int(rate)}.parquet"
            _emulated(cfg, duration, [sys.executable, "-m", "rss_pin.cli", "lab", "run", str(cfg), "--log", str(log),
                                      "--duration", str(duration)])  # (a hold does not extend the duration)
            cols, meta, events, summary = read_run_log(log)
            run = cols["mode"] == 2
            if not run.any():  # held before the run began: the figures of every tick, and say so
                run = np.ones_like(run)
            comp, late = cols["compute"][run] * 1e6, cols["lateness"][run] * 1e6
            out[f"{int(rate)}_hz"] = {
                "ticks": int(run.sum()), "run_ticks": int((cols["mode"] == 2).sum()),
                "compute_median_us": float(np.median(comp)),
                "compute_p99_us": float(np.percentile(comp, 99)), "period_error_median_us": float(np.median(late)),
                "period_error_p99_us": float(np.percentile(late, 99)),
                "missed_deadlines": int(cols["missed"][run].sum()),
                "commands_late_at_drives": int((cols["compute"][run] + cols["lateness"][run]
                                                > meta["config"]["docking"]["delay"] + 1e-12).sum()),
                "holds": [h["reason"] for h in summary["holds"]], "period_us": 1e6 / rate,
                "watchdog_ticks": meta["config"]["watchdog_ticks"],
                "realtime": meta.get("realtime", 0), "cpus": meta.get("cpus"),  # what the runtime got (its log's)
                "wait": meta["config"]["wait"]}
        k = out["1000_hz"]
        # the machine's floor for the 1 kHz aim, in the lab loop itself: the tick's docking replaced by
        # fixed work of none and of a quarter, a half and three quarters of the compute's median (the
        # loop's own work beside it is the rest), what a tick that much cheaper would meet here -- the
        # tail of a noisy machine is not proportional to the work
        k["fixed_work_floor"] = _lab_floor(Path(tmp), 1000.0, int(round(watchdog * 1000.0)), duration,
                                           [x * k["compute_median_us"] for x in FLOOR_PIECES])
    return {"median_us": k["compute_median_us"], "baseline_us": k["period_us"], "n": k["ticks"], **out,
            "watchdog_s": watchdog, "duration_s": duration,
            "baseline": "the 1 kHz period (compute in it)"}


def _fmt_us(x: float) -> str:
    if x >= 1e5:
        return f"{x / 1e6:.2f} s"
    return f"{x:.1f} us" if x < 1000 else f"{x:,.0f} us".replace(",", " ")


def readme_table(results: dict) -> str:
    """The README's speed table (between its ``<!-- bench -->`` markers) from the figures."""
    lines = ["| figure | median | baseline | ratio | baseline is |", "|---|---|---|---|---|"]
    for key, name, what in README_ROWS:
        r = results[key]
        ratio = r["baseline_us"] / r["median_us"]
        if "poses_per_s" in r:
            lines.append(f"| {name} | {r['poses_per_s'] / 1e6:.1f}e6 poses/s | {r['baseline_us']:.1f} us/pose | "
                         f"{ratio:.0f}x | {what} |")
        else:
            med, base = _fmt_us(r["median_us"]), _fmt_us(r["baseline_us"])
            lines.append(f"| {name} | {med} | {base} | {ratio:.1f}x | {what} |")
    return "\n".join(lines)


def details(results: dict) -> str:
    """The run's figures beyond the table (percentiles, the paced and live ticks, the sweep's and the
    lab loop's), for ``docs/benchmarks.md`` between its ``<!-- bench -->`` markers."""
    lines = []
    phases = results["controller_tick"]["phases_us"]
    dk = results["dock_tick"]
    lines.append(f"`dock_tick`: median {dk['median_us']:.0f} us = {dk['median_us'] / dk['baseline_us']:.1f}x the "
                 f"qpsolvers call, 99th percentile {dk['p99_us']:.0f} us = {dk['p99_us'] / dk['baseline_us']:.1f}x, "
                 f"in contact (the model sub-stepped) {dk['contact_median_us']:.0f} us, over the {dk['n']} ticks of "
                 f"{dk['runs']} dockings, the qpsolvers calls made between them; a 6 s docking (1500 ticks) runs in "
                 f"{dk['run_6s_wall_s']:.1f} s. A fixed piece of pure Python work timed as often, median "
                 f"{dk['fixed_work_median_us']:.0f} us: 99th percentile {dk['fixed_work_p99_us']:.0f} us (the "
                 f"machine's own tail).")
    ch = results.get("controller_hook")
    if ch:
        lines.append("")
        lines.append(f"`controller_hook` (the user's controller in the loop, a call a tick): the hook adds "
                     f"{ch['hook_added_us']:.1f} us median to the controller's own {ch['baseline_us']:.1f} us "
                     f"(99th percentile of the hook {ch['p99_us']:.1f} us); a navigation model and pulse-width "
                     f"thrusters add {ch['navigation_thrusters_added_us']:.1f} us more (99th percentile "
                     f"{ch['full_p99_us']:.1f} us all told).")
    fm = results.get("fmu_controller")
    if fm:
        lines.append("")
        lines.append(f"`fmu_controller` (an FMI 2.0 unit built with pythonfmu, stepped with fmpy): "
                     f"{fm['median_us']:.1f} us median a call, 99th percentile {fm['p99_us']:.1f} us, for "
                     f"{fm['baseline_us']:.1f} us of the same law as a Python controller.")
    dp = results.get("dock_tick_paced")
    if dp:
        m, p = dp["median_by_wait_us"], dp["p99_by_wait_us"]
        lines.append("")
        lines.append(f"`dock_tick_paced` (the same ticks on a {dp['rate_hz']:.0f} Hz schedule): median "
                     f"{m['back_to_back']:.0f} us back to back, {m['spin']:.0f} us spinning between ticks, "
                     f"{m['sleep']:.0f} us sleeping ({m['sleep'] / m['back_to_back']:.1f}x); 99th percentile "
                     f"{p['back_to_back']:.0f}, {p['spin']:.0f} and {p['sleep']:.0f} us. A tick after its core "
                     f"idled costs this machine several times more: what the lab loop's compute shows.")
    vw = results.get("view")
    if vw:
        lines.append("")
        lines.append(f"`view` (`--view` beside a docking, ticks back to back): tick median {vw['median_us']:.0f} us "
                     f"with the live view, {vw['baseline_us']:.0f} us without "
                     f"({vw['median_us'] / vw['baseline_us']:.2f}x); 99th percentile {vw['p99_us']:.0f} us and "
                     f"{vw['baseline_p99_us']:.0f} us; `push` {vw['push_median_us']:.1f} us; the view's process "
                     f"draws a frame of both platforms in {vw['frame_draw_median_ms']:.1f} ms.")
    sw = results.get("sweep_scaling")
    if sw:
        lines.append("")
        lines.append(f"`sweep_scaling`: {sw['n']} dockings of {sw['task_s']:.1f} s each: serial "
                     f"{sw['wall_s']['serial']:.1f} s; on a warm local Dask cluster of 1 worker "
                     f"{sw['wall_s']['1 worker']:.1f} s ({sw['speedup_1']:.2f}x), of 2 workers "
                     f"{sw['wall_s']['2 workers']:.1f} s ({sw['speedup_2']:.2f}x); starting and warming the "
                     f"cluster took {sw['startup_s']['2 workers']:.1f} s more.")
    lab = results.get("lab_loop")
    if lab:
        for key, name in (("250_hz", "250 Hz"), ("1000_hz", "1 kHz")):
            r = lab[key]
            lines.append("")
            prio = f", the runtime under SCHED_FIFO {r['realtime']}" if r.get("realtime") else ""
            if r.get("cpus"):
                prio += (f", its loop on CPU {', '.join(map(str, r['cpus']))} ({r['wait']} between ticks), "
                         "the emulator on the others")
            wd = f", the watchdogs at {r['watchdog_ticks']} ticks" if "watchdog_ticks" in r else ""
            lines.append(f"`lab_loop` at {name} ({r.get('run_ticks', r['ticks'])} ticks of docking, runtime and "
                         f"emulator as two "
                         f"processes{prio}{wd}): compute median {r['compute_median_us']:.0f} us, 99th percentile "
                         f"{r['compute_p99_us']:.0f} us "
                         f"({r['compute_p99_us'] / r['period_us']:.0%} of the period); period error median "
                         f"{r['period_error_median_us']:.0f} us, 99th percentile {r['period_error_p99_us']:.0f} us; "
                         f"{r['missed_deadlines']} missed deadlines, "
                         f"{r.get('commands_late_at_drives', 'n/a')} commands past the drives' transport delay; "
                         f"holds: {', '.join(r['holds']) or 'none'}.")
            fw = r.get("fixed_work_floor", {})
            held = [h for h in fw.get("holds", []) if not h.startswith("stop:")]
            floor = [f for f in fw.get("pieces", []) if f["ticks"]]
            if floor:  # (each piece's median as measured: a machine whose speed drifts misses the size aimed at)
                lines[-1] += (" The same loop with fixed pure Python work in place of the docking's tick "
                              "(sense, advance, allocate; the platforms held), this machine's floor beside it: "
                              + "; ".join(f"work {f['work_median_us']:.0f} us, compute median "
                                          f"{f['compute_median_us']:.0f} us "
                                          f"({f['compute_median_us'] / r['compute_median_us']:.2f}x "
                                          f"the tick's), 99th percentile {f['compute_p99_us']:.0f} us "
                                          f"({f['compute_p99_us'] / r['period_us']:.0%})" for f in floor) + ".")
                if held:
                    lines[-1] += f" (That run held: {', '.join(held)}; its figures are of the ticks before.)"
            elif held:
                lines[-1] += f" The floor's run (fixed work in place of the tick) held before it was sized: {held[0]}."
    ik, idf = results.get("ik_batch", {}), results.get("identify_62500", {})
    if "two_threads_speedup" in ik and "regressor_two_threads_speedup" in idf:
        lines.append("")
        lines.append(f"The batch calls give up the GIL: two calls in two threads at once took "
                     f"{1 / ik['two_threads_speedup']:.2f}x the time of one after the other for `leg_lengths_batch` "
                     f"of {ik['n']} poses ({ik['two_calls_two_threads_s'] * 1e3:.0f} ms against "
                     f"{ik['two_calls_serial_s'] * 1e3:.0f} ms), and {1 / idf['regressor_two_threads_speedup']:.2f}x "
                     f"for the identification's regressor of {idf['n']} samples "
                     f"({idf['regressor_two_calls_two_threads_s'] * 1e3:.0f} ms against "
                     f"{idf['regressor_two_calls_serial_s'] * 1e3:.0f} ms).")
    fr = results.get("first_run")
    if fr:
        lines.append("")
        lines.append(f"`first_run` (the wheel built from a clean folder in {fr['wheel_build_s']:.0f} s, installed in "
                     f"a fresh virtual environment, then `rss-pin dock` of {fr['duration_s']:.0f} s twice): the first "
                     f"run {fr['first_s']:.1f} s, the second {fr['second_s']:.1f} s "
                     f"({fr['first_s'] / fr['second_s']:.2f}x).")
    lines.append("")
    lines.append("A tick by phase (slide): " + "; ".join(f"{k} {v:.1f} us" for k, v in phases.items())
                 + "; the rest is the Python around them. A saturated tick is one QP too (the exact step's "
                 "second-order difference is predicted into the bounds), proxsuite's; a new leg reaching its band "
                 "may cost a second.")
    return "\n".join(lines)


def _between_markers(page: Path, block: str) -> None:
    """Rewrite what lies between ``page``'s ``<!-- bench:start -->`` and ``<!-- bench:end -->``."""
    text = page.read_text()
    start, end = text.index("<!-- bench:start -->"), text.index("<!-- bench:end -->")
    page.write_text(text[:start] + "<!-- bench:start -->\n" + block + "\n" + text[end:])


def _record(results: dict, args) -> None:
    """Merge the figures into ``--json`` and rewrite the pages' tables from the merged file."""
    path = Path(args.json)
    merged = json.loads(path.read_text()) if path.exists() else {}
    merged.update(results)
    path.write_text(json.dumps(merged, indent=2) + "\n")
    for page, block in ((args.readme, readme_table), (args.details, details)):
        if page:
            _between_markers(Path(page), block(merged))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default="bench.json", help="file to update with the figures")
    ap.add_argument("--readme", help="README whose table between <!-- bench:start/end --> to rewrite")
    ap.add_argument("--details", help="page whose run details between <!-- bench:start/end --> to rewrite")
    ap.add_argument("--only", help="comma-separated figures to measure (merged into --json); default: all")
    args = ap.parse_args(argv)
    slide, rotary = load_platform("slide"), load_platform("rotary")
    if args.only:  # (each figure's own call, the others kept from the file)
        calls = {"controller_hook": bench_controller_hook, "fmu_controller": bench_fmu_controller,
                 "dock_tick": bench_dock_tick, "first_run": bench_first_run}
        unknown = set(args.only.split(",")) - set(calls)
        if unknown:
            ap.error(f"--only: no figure {', '.join(sorted(unknown))}; one of {', '.join(calls)}")
        results = {k: calls[k]() for k in args.only.split(",")}
        _record(results, args)
        print(json.dumps(results, indent=2))
        return
    results = {
        "fk_warm": bench_fk(slide),
        "workspace_interval": bench_interval(slide),
        "workspace_interval_yaw": bench_interval(rotary),
        "jacobian": bench_jacobian(slide),
        "ik_batch": bench_ik(slide),
        "controller_tick": bench_controller_tick(slide),
        "controller_tick_rotary": bench_controller_tick(rotary),
        "controller_tick_saturated": bench_controller_tick(slide, saturated=True, n=1000),
        "identify_62500": bench_identify(),
        "compensate_sample": bench_compensate(),
        "dock_tick": bench_dock_tick(),
        "dock_tick_paced": bench_dock_tick_paced(),
        "controller_hook": bench_controller_hook(),
        "fmu_controller": bench_fmu_controller(),
        "view": bench_view(),
        "sweep_scaling": bench_sweep_scaling(),
        "lab_loop": bench_lab_loop(),
        "first_run": bench_first_run(),
    }
    _record(results, args)
    print(f"| {'figure':24s} | {'median [us]':>11s} | {'baseline [us]':>13s} | {'ratio':>7s} | baseline |")
    print(f"|{'-' * 26}|{'-' * 13}|{'-' * 15}|{'-' * 9}|----------|")
    for name, r in results.items():
        extra = f" ({r['poses_per_s'] / 1e6:.1f}e6 poses/s)" if "poses_per_s" in r else ""
        print(f"| {name:24s} | {r['median_us']:11.3f} | {r['baseline_us']:13.1f} | "
              f"{r['baseline_us'] / r['median_us']:6.1f}x | {r['baseline']}{extra} |")
        for phase, us in r.get("phases_us", {}).items():
            print(f"|   {phase:46s} | {us:8.2f} us |")


if __name__ == "__main__":
    main()
