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
