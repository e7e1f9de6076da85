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


@pytest.fixture
def emulator(tmp_path):
    from test_runtime import write_config

    cfg = lab_config(write_config(tmp_path))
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
    """The RDT stream's reading is the window's weighted mean of the samples, each weighted by the
    time its change of speed is over: sampled at intervals of 0.2 to 3 ms while the slide's aux
    oscillates at 20 Hz, it reads the hardware's wrench at the mean acceleration over the window,
    the change of the mean speeds over the time between the intervals' middles."""
    from test_runtime import write_config

    from rss_pin.zerog.payload import FastCompensator

    cfg = lab_config(write_config(tmp_path, **{"emulator.sensor_rate": 2000.0}))
    em = LabEmulator(cfg)
    try:
        side = em.layout.chaser
        axes = em.lab.units["chaser"].axes
        axes.accel_limit = None
        d = em.docking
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
        n = len(em._spans)
        times = [t0 + 0.02]
        for k in range(80):
            em._sample(times[-1])
            if k > n + 2:
                tk = np.array(times[-n - 2:])
                vbar = np.diff(x(tk - em.lab.delay)) / np.diff(tk)  # the last n + 1 intervals' mean speeds
                mid = 0.5 * (tk[1:] + tk[:-1])
                a_mean = (vbar[-1] - vbar[0]) / (mid[-1] - mid[0])
                expected = comp.dynamic_wrench(R0P, np.zeros(6), np.r_[R0P.T @ (P.aux.axis * a_mean), np.zeros(3)])
                reading = em._window["slide"].sum(axis=0) / em._spans.sum()
                np.testing.assert_allclose(reading, expected, rtol=1e-5, atol=0.01)  # (10 us segments)
            times.append(times[-1] + rng.uniform(2e-4, 3e-3))
    finally:
        em.close()
