"""rss_pin.hardware.spacemouse: a SpaceMouse as operator input -- its dead band and scales, the
dead-man button, and failing safe when the device stops answering. No device is plugged in here:
a stand-in for the ``pyspacemouse`` module (its ``open()``, a device's ``read()`` and ``close()``)
plays it, in this process and, on ``PYTHONPATH``, in a lab run's.
"""

import json
import os
import sys
import textwrap
import time
from collections import namedtuple

import numpy as np
import pytest

from rss_pin.errors import ConfigError, LabFault
from rss_pin.hardware.config import defaults, lab_config
from rss_pin.hardware.emulator import RUN_ON
from rss_pin.hardware.spacemouse import SpaceMouseInput, shape

#: keeps real time: run alone, after the tests that share the cores (make test)
pytestmark = pytest.mark.serial

State = namedtuple("State", "t x y z roll pitch yaw buttons")


class FakeDevice:
    def __init__(self):
        self.axes = [0.0] * 6
        self.buttons = [0, 0]
        self.fail = False
        self.block = False
        self.closed = False

    def read(self):
        while self.block:
            time.sleep(0.01)
        if self.fail:
            raise OSError("device unplugged")
        return State(time.monotonic(), *self.axes, list(self.buttons))

    def close(self):
        self.closed = True


class FakeModule:
    def __init__(self, device):
        self.device = device

    def open(self):
        return self.device


def config(**over):
    m = dict(defaults()["operator"]["spacemouse"], side="chaser", max_force=100.0, max_torque=30.0,
             deadband=0.1, timeout=0.2, deadman=False)
    m.update(over)
    return m


def settle():
    time.sleep(0.05)  # a few of the reading thread's periods


def test_shape_closed_form():
    a = np.array([0.05, -0.05, 0.1, 0.55, -1.0, 1.5])
    assert np.allclose(shape(a, 0.1), [0.0, 0.0, 0.0, 0.5, -1.0, 1.0])
    assert np.allclose(shape(a, 0.0), np.clip(a, -1, 1))


def test_wrench_from_deflection():
    dev = FakeDevice()
    mouse = SpaceMouseInput(config(), FakeModule(dev))
    try:
        dev.axes = [0.55, -1.0, 0.0, 0.1, 0.0, -0.55]
        settle()
        w, why = mouse.wrench()
        assert why is None
        assert np.allclose(w, [50.0, -100.0, 0.0, 0.0, 0.0, -15.0])
    finally:
        mouse.close()
    assert dev.closed


def test_deadman_button():
    dev = FakeDevice()
    mouse = SpaceMouseInput(config(deadman=True), FakeModule(dev))
    try:
        dev.axes = [1.0, 0, 0, 0, 0, 0]
        settle()
        assert np.all(mouse.wrench()[0] == 0)
        dev.buttons = [0, 1]
        settle()
        assert np.allclose(mouse.wrench()[0], [100.0, 0, 0, 0, 0, 0])
    finally:
        mouse.close()


def test_fails_safe():
    dev = FakeDevice()
    mouse = SpaceMouseInput(config(), FakeModule(dev))
    try:
        dev.axes = [1.0, 0, 0, 0, 0, 0]
        settle()
        dev.block = True  # a HID read that never returns
        time.sleep(0.35)
        w, why = mouse.wrench()
        assert "no reading for" in why and np.all(w == 0)
        dev.block, dev.fail = False, True  # then the device is gone
        settle()
        w, why = mouse.wrench()
        assert why == "SpaceMouse: read failed: device unplugged" and np.all(w == 0)
    finally:
        mouse.close()


def test_no_device():
    class Nothing:  # pyspacemouse 1.x: None
        @staticmethod
        def open():
            return None

    class Raises:  # pyspacemouse 2: RuntimeError; and it is asked for a right-handed z-up frame
        class AxisConvention:
            HID_Z_UP = "z-up"

        @staticmethod
        def open(axis_convention=None):
            assert axis_convention == "z-up"
            raise RuntimeError("No connected or supported devices found.")

    with pytest.raises(LabFault, match="no device found"):
        SpaceMouseInput(config(), Nothing())
    with pytest.raises(LabFault, match="cannot open the device: No connected or supported devices found"):
        SpaceMouseInput(config(), Raises())


def test_disconnected_device_is_a_fault():
    dev = FakeDevice()
    mouse = SpaceMouseInput(config(), FakeModule(dev))
    try:
        settle()
        assert mouse.wrench()[1] is None
        dev.connected = False  # pyspacemouse 2's read() would go on returning the last state
        settle()
        assert mouse.wrench()[1] == "SpaceMouse: read failed: the device is disconnected"
    finally:
        mouse.close()


@pytest.mark.parametrize("key, value, match", [
    ("side", "both", "operator.spacemouse.side.*chaser, target or null"),
    ("max_force", 600.0, "must not exceed operator.max_force"),
    ("max_torque", -1.0, "must be positive"),
    ("deadband", 1.0, "must be below 1"),
    ("timeout", 0, "must be positive"),
    ("deadman", "yes", "must be true or false"),
])
def test_config_checks(tmp_path, key, value, match):
    p = tmp_path / "lab.yaml"
    p.write_text(json.dumps({"operator": {"spacemouse": {key: value}}}))
    with pytest.raises(ConfigError, match=match):
        lab_config(p)


FAKE = textwrap.dedent('''
    """A stand-in for pyspacemouse in a lab run's process: deflects y by 0.55 for the whole run;
    once the file RSS_FAKE_UNPLUG names exists (when set), its reads fail."""
    import os, time
    from collections import namedtuple
    State = namedtuple("State", "t x y z roll pitch yaw buttons")

    class Device:
        def read(self):
            unplug = os.environ.get("RSS_FAKE_UNPLUG")
            if unplug and os.path.exists(unplug):
                raise OSError("device unplugged")
            return State(time.monotonic(), 0.0, 0.55, 0.0, 0.0, 0.0, 0.0, [0, 0])

        def close(self):
            pass

    def open():
        return Device()
''')


@pytest.fixture
def fake_module_path(tmp_path, monkeypatch):
    d = tmp_path / "fake"
    d.mkdir()
    (d / "pyspacemouse.py").write_text(FAKE)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(d), *sys.path]))
    return d


@pytest.mark.realtime
def test_lab_run_pushes_the_spacecraft_then_holds_when_unplugged(tmp_path, fake_module_path, monkeypatch):
    """A lab run with the stand-in on the chaser: 0.55 of y deflection (dead band 0.1) is 50 N
    along lab y, so the chaser's y velocity grows at 50 N / its mass; unplugged, the run holds."""
    from test_runtime import Proc, write_config

    from rss_pin.hardware.runlog import read_run_log

    # unplugged by this test 4 s into the run (the tare's line), whatever the warm-up and the tare
    # took before it: 6 s after the process' start left no run at all on CI's loaded machine
    unplug = tmp_path / "unplugged"
    monkeypatch.setenv("RSS_FAKE_UNPLUG", str(unplug))
    # (the watchdogs wait 50 ticks here: a stall of this shared machine is not what this test is about)
    cfg = write_config(tmp_path, **{"operator.spacemouse.side": "chaser", "operator.spacemouse.deadband": 0.1,
                                    "watchdog_ticks": 50})
    em = Proc([sys.executable, "-m", "rss_pin.cli", "lab", "emulate", str(cfg), "--duration", "60"], tmp_path)
    rt = None
    try:
        em.wait_line("emulating the lab")
        log = tmp_path / "run.parquet"
        # (a run of 10 s: unplugged 4 s after the tare, it stays held from then to its end)
        rt = Proc([sys.executable, "-m", "rss_pin.cli", "lab", "run", str(cfg), "--log", str(log), "--duration",
                   "10"], tmp_path)
        i = rt.wait_line("operator input chaser: SpaceMouse")
        rt.wait_line("] tared: ", start=i + 1)
        time.sleep(4.0)
        unplug.touch()
        assert rt.wait(60) == 3, "\n".join(rt.lines)  # ended in a fault's hold
        cols, meta, events, summary = read_run_log(log)
        assert summary["fault"].startswith("operator input chaser: SpaceMouse: read failed: device unplugged")
        run = cols["mode"] == 2
        assert np.allclose(cols["op_chaser_fy"][run], 50.0) and np.all(cols["op_target_fy"] == 0)
        m = meta["config"]["docking"]["chaser"]["mass"]
        t, vy, sat = cols["t"][run], cols["chaser_vy"][run], cols["saturated"][run]
        # the slope in each half second of the run that kept time -- no tick later than the
        # drives' RUN_ON periods of running on, none saturated (a saturated tick sets the spacecraft to
        # what its platform did) --, and their median: a stall of this shared machine beyond them
        # makes the drives stop hard and catch up, and the sensors read that jolt, which the
        # spacecraft take as a push (tens of ms at 800-2300 N on a loaded day)
        kept = ~((cols["lateness"][run] > RUN_ON / meta["config"]["rate"]) | (sat > 0))
        slopes = [np.polyfit(t[w], vy[w], 1)[0] for a in np.arange(t[0], t[-1] - 0.5, 0.5)
                  if (w := (t >= a) & (t < a + 0.5)).sum() > 50 and kept[w].all()]
        assert len(slopes) >= 4, (len(slopes), int((~kept).sum()))  # (2 s of it)
        slope = float(np.median(slopes))
        assert abs(slope - 50.0 / m) < 0.02 * 50.0 / m, (slope, 50.0 / m, slopes)
    finally:
        for p in (rt, em):
            if p is not None:
                p.close()
