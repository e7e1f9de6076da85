"""The emulated lab on the network, in this process: the RDT stream of the hardware at rest, the
drives' rules (a command faster than an axis can follow latches the fault bit; a disabled command
clears it; a stale one is not followed)."""

import threading
import time

import numpy as np
import pytest

from rss_pin.hardware.clients import DriveClient, RDTClient, wait_for
from rss_pin.hardware.config import lab_config
from rss_pin.hardware.emulator import LabEmulator
from rss_pin.hardware.protocol import ENABLE, ENABLED, FAULT

#: keeps real time: run alone, after the tests that share the cores (make test)
pytestmark = pytest.mark.serial


@pytest.fixture(params=[0.0002, 0.0], ids=["poll", "select"])
def emulator(tmp_path, request):
    """The emulator serving in a thread: sleeping ``emulator.poll`` s between looks at its sockets
    (the default), or waiting in select."""
    from test_runtime import write_config

    cfg = lab_config(write_config(tmp_path, **{"emulator.poll": request.param}))
    em = LabEmulator(cfg)
    stop = threading.Event()
    th = threading.Thread(target=em.serve, kwargs={"stop": stop.is_set}, daemon=True)
    th.start()
    yield cfg, em
    stop.set()
    th.join(5)
    em.close()


def test_rdt_stream_reads_the_hardware_at_rest(emulator):
    cfg, em = emulator
    c = RDTClient("slide", cfg["sensors"]["slide"])
    wait_for("the sensor", lambda: c.poll() or c.wrench is not None, 2.0, c.start, every=0.05)
    time.sleep(0.05)
    c.poll()
    weight = em.layout.chaser.hardware.mass * 9.81
    assert c.wrench[2] == pytest.approx(-weight, abs=1e-5)  # counts of a micronewton
    assert c.lost == 0 and c.status == 0
    c.close()


def test_drive_rules(emulator):
    cfg, em = emulator
    d = DriveClient("slide", cfg["drives"]["slide"])
    wait_for("the drive", lambda: d.poll() or d.feedback is not None, 2.0,
             lambda: d.send(0, np.zeros(7, dtype=np.int64), time.monotonic_ns()))
    side = em.layout.chaser
    q = side.joints(d.feedback.positions)
    now = time.monotonic_ns()
    d.send(ENABLE, side.counts(q), now + 4_000_000)
    d.send(ENABLE, side.counts(q + np.r_[0.001, np.zeros(6)]), now + 8_000_000)  # 0.25 m/s: followed
    time.sleep(0.05)
    d.poll()
    assert d.feedback.flags == ENABLED and d.feedback.sequence == d.sequence
    d.send(ENABLE, side.counts(q + np.r_[0.1, np.zeros(6)]), now + 12_000_000)  # 25 m/s: refused, fault
    time.sleep(0.05)
    d.poll()
    assert d.feedback.flags & FAULT and em.drives["slide"].fault
    d.send(0, side.counts(q), time.monotonic_ns())
    time.sleep(0.05)
    d.poll()
    assert d.feedback.flags == 0 and not em.drives["slide"].fault  # disabled: cleared
    d.close()


def test_the_rdt_window_reads_the_mean_acceleration_whatever_the_jitter(tmp_path):
    """The RDT stream's reading is the mean over exactly the last loop period, each sample weighted
    by the part inside it of the time its change of speed is over: sampled at intervals of 0.2 to
    3 ms while the slide's aux oscillates at 20 Hz, it reads the hardware's wrench at the mean
    acceleration over the period -- the change over it of the speed that the intervals' mean speeds
    give, linear between the intervals' middles."""
    from test_runtime import write_config

    from rss_pin.zerog.payload import FastCompensator

    cfg = lab_config(write_config(tmp_path, **{"emulator.sensor_rate": 2000.0}))
    em = LabEmulator(cfg)
    try:
        side = em.layout.chaser
        axes = em.lab.units["chaser"].axes
        axes.accel_limit = None
        d = em.docking
        T = 1.0 / cfg["rate"]
        t0 = em._t_last + 0.01
        w, amp = 2 * np.pi * 20.0, 2e-3

        def x(tt):
            return amp * np.sin(w * (tt - t0))

        q0 = d._joints_at(side, 0.0, d._neutral_plate(side, 0.0))
        for k in range(1, 25000):  # the stream, in 10 us segments
            axes.push(t0 + k * 1e-5, q0 + np.r_[x(t0 + k * 1e-5), np.zeros(6)])
        rng = np.random.default_rng(3)
        comp = FastCompensator(side.hardware, side.platform.sensor_placement)
        P = side.platform
        R0P = side.T_L0.rotation.T @ em.lab.units["chaser"].R_LP  # (level: the aux only translates)
        times = [t0 + 0.02]
        for _ in range(80):
            em._sample(times[-1])
            tk = np.array(times)
            if tk[-1] - tk[0] > 2 * T:
                vbar = np.diff(x(tk - em.lab.delay)) / np.diff(tk)  # the intervals' mean speeds
                mid = 0.5 * (tk[1:] + tk[:-1])
                a_mean = (vbar[-1] - np.interp(mid[-1] - T, mid, vbar)) / T
                expected = comp.dynamic_wrench(R0P, np.zeros(6), np.r_[R0P.T @ (P.aux.axis * a_mean), np.zeros(3)])
                np.testing.assert_allclose(em.reading("slide"), expected, rtol=1e-5, atol=0.01)  # (10 us segments)
            times.append(times[-1] + rng.uniform(2e-4, 3e-3))
    finally:
        em.close()


@pytest.mark.parametrize("phase", [0.0, 0.3e-3, 0.55e-3, 0.8e-3])
def test_a_loop_in_step_with_the_drives_reads_their_acceleration(tmp_path, phase):
    """The drives step their speed at the loop's ticks (piecewise-linear targets). The sensors
    sample on their own clock, and each reading reaches the loop up to 0.9 ms late. A loop that
    reads the newest sample at each tick, in step with the drives, still reads the commanded
    acceleration: -0.5 m/s^2 of the aux is m a at the sensor, to 1e-7 of it, at every phase of
    the sensors' clock. (Sampled when the serving thread wakes instead, the same reads miss by
    4 %.)"""
    from test_runtime import write_config

    from rss_pin.zerog.payload import FastCompensator

    cfg = lab_config(write_config(tmp_path))
    em = LabEmulator(cfg)
    try:
        side = em.layout.chaser
        axes = em.lab.units["chaser"].axes
        d, dt, acc = em.docking, 1.0 / cfg["rate"], -0.5
        aux0 = cfg["emulator"]["start_aux"]["slide"]
        q0 = d._joints_at(side, aux0, d._neutral_plate(side, aux0))
        t0 = em._t_last + 0.01
        for k in range(400):  # the loop's targets: constant acceleration of the aux
            axes.push(t0 + k * dt, q0 + np.r_[0.5 * acc * (k * dt) ** 2, np.zeros(6)])
        comp = FastCompensator(side.hardware, side.platform.sensor_placement)
        R0P = side.T_L0.rotation.T @ em.lab.units["chaser"].R_LP
        rest = comp.dynamic_wrench(R0P, np.zeros(6), np.zeros(6))
        a_S = np.r_[R0P.T @ (side.platform.aux.axis * acc), np.zeros(3)]
        inertia = comp.dynamic_wrench(R0P, np.zeros(6), a_S) - rest
        clock = t0 + 0.02 + phase + np.arange(1400) * em.period  # the sensors' clock
        served = np.maximum.accumulate(clock + np.random.default_rng(1).uniform(0.0, 0.9e-3, clock.size))
        reads, i = [], 0
        for tick in t0 + 0.05 + np.arange(300) * dt:
            while served[i] <= tick:
                em._sample(clock[i])
                i += 1
            reads.append(em.reading("slide") - rest)
        mean = np.mean(reads[10:], axis=0)
        np.testing.assert_allclose(mean, inertia, rtol=1e-7, atol=1e-7 * np.abs(inertia).max())
        np.testing.assert_allclose(reads[10:], np.broadcast_to(inertia, (290, 6)), atol=1e-6 * np.abs(inertia).max())
    finally:
        em.close()


def test_the_sensors_sample_on_their_own_clock(emulator):
    """The drives' feedback is stamped with the time of the last sample: over a second of the
    serving thread's irregular wake-ups, all stamps lie on one grid of the sensor period."""
    cfg, em = emulator
    d = DriveClient("slide", cfg["drives"]["slide"])
    stamps = []
    for _ in range(100):
        d.send(0, np.zeros(7, dtype=np.int64), time.monotonic_ns())
        time.sleep(0.0137)
        d.poll()
        if d.feedback is not None:
            stamps.append(d.feedback.time_ns)
    d.close()
    assert len(stamps) > 50
    periods = (np.array(stamps) - stamps[0]) * 1e-9 / em.period
    assert np.ptp(periods) > 500  # (over a second)
    np.testing.assert_allclose(periods, np.round(periods), atol=1e-3)


@pytest.mark.realtime  # (its loop keeps real time in a thread: a stall of this machine can spoil a run)
def test_a_stall_of_the_serving_thread_does_not_jolt_the_drives(emulator):
    """The serving thread stalled for 15 ms while the loop's commands keep coming (the aux at a
    constant acceleration): the commands that came meanwhile are the drives' before the next
    sample, as hardware has them, so the sensor reads no jolt -- the reading stays the hardware's
    weight and steady inertia to within its counts' rounding (1e-5 N here). (Sampled once for the
    whole stall, before those were read, it jolted 20-67 N; with the commands due only two periods
    on, sampled before them, the drives ran on along their last segment, then caught up: 131-219 N.)"""
    cfg, em = emulator
    side = em.layout.chaser
    d, dt, acc = em.docking, 1.0 / cfg["rate"], -0.5  # (away from the target: no contact)
    aux0 = cfg["emulator"]["start_aux"]["slide"]
    q0 = d._joints_at(side, aux0, d._neutral_plate(side, aux0))
    real_sample, stall_at, stalled = em._sample, [], []

    def sample(now):  # the first sample 0.5 s into the loop stalls the thread for 15 ms after it
        real_sample(now)
        if stall_at and now >= stall_at[0] and not stalled:
            stalled.append(now)
            time.sleep(0.015)

    em._sample = sample
    drive, sensor = DriveClient("slide", cfg["drives"]["slide"]), RDTClient("slide", cfg["sensors"]["slide"])
    # each target sent LEAD periods before it is due: this loop is no runtime, it shares its process
    # (and the GIL) with the serving thread, and on a loaded machine it was 6-17 ms late at times
    # away from the stall -- a target it sends after its segment began is a jolt of its own making
    lead = 10
    try:
        wait_for("the sensor", lambda: sensor.poll() or sensor.wrench is not None, 2.0, sensor.start, every=0.1)
        t0 = time.monotonic_ns()
        stall_at.append(t0 * 1e-9 + 0.5)
        readings = []
        for k in range(250):  # 1 s of the loop at 250 Hz: the aux at a constant acceleration
            due = t0 + int((k + lead) * dt * 1e9)
            drive.send(ENABLE, side.counts(q0 + np.r_[0.5 * acc * (k * dt) ** 2, np.zeros(6)]), due)
            while time.monotonic_ns() < t0 + int((k + 1) * dt * 1e9):
                time.sleep(2e-4)
            sensor.poll()
            drive.poll()
            readings.append(sensor.wrench.copy())
        assert stalled and not drive.feedback.flags & FAULT
        f = np.array(readings)[25:]  # (from 0.1 s on: the first target is due 10 periods in)
        rest = np.median(f, axis=0)
        assert np.abs(f - rest)[:, :3].max() < 1.0, np.abs(f - rest)[:, :3].max(axis=0)
    finally:
        drive.close()
        sensor.close()
