"""The lab configuration: the printed defaults read back unchanged, and every bad key named."""

import pytest
import yaml

from rss_pin.errors import ConfigError
from rss_pin.hardware.config import defaults, dump, lab_config


def test_printed_defaults_read_back_to_the_same_configuration(tmp_path):
    path = tmp_path / "lab.yaml"
    path.write_text(dump(defaults()))
    c = lab_config(path)
    assert c == lab_config()
    assert c["sensors"]["slide"]["port"] == 49152 and c["rate"] == 250.0
    assert c["drives"]["rotary"]["counts_per_unit"][0] == pytest.approx(2**27 / (2 * 3.141592653589793), rel=1e-8)
    # every key the issue names is there
    for p in ("slide", "rotary"):
        assert set(c["sensors"][p]) >= {"host", "port", "counts_per_force", "counts_per_torque"}
        assert set(c["drives"][p]) >= {"host", "port", "counts_per_unit", "zero_offset"}
    assert set(c["operator"]) >= {"chaser", "target"}


@pytest.mark.parametrize("user, key", [
    ({"rate": 5000.0}, "rate"),
    ({"rates": 250}, "rates"),
    ({"sensors": {"slide": {"port": 70000}}}, "sensors.slide.port"),
    ({"sensors": {"rotary": {"port": 49152}}}, "sensors.rotary.port"),  # the slide's
    ({"sensors": {"slide": {"range": [1e4] * 6}}}, "sensors.slide.range"),  # 1e4 N x 1e6 counts > int32
    ({"sensors": {"slide": {"filter_delay": -0.001}}}, "sensors.slide.filter_delay"),
    ({"sensors": {"rotary": {"filter_delay": 0.5}}}, "sensors.rotary.filter_delay"),  # no filter that slow
    ({"drives": {"slide": {"counts_per_unit": [1e8] * 6}}}, "drives.slide.counts_per_unit"),
    ({"drives": {"slide": {"counts_per_unit": [1e10] * 7}}}, "drives.slide.counts_per_unit"),  # > int32
    ({"drives": {"slide": {"max_velocity": [5.0] * 7}}}, "drives.slide.max_velocity"),  # beyond the URDF
    ({"drives": {"slide": {"max_acceleration": [0.0] * 7}}}, "drives.slide.max_acceleration[0]"),
    ({"docking": {"delay": -1.0}}, "docking.delay"),
    ({"docking": {"rate": 100.0}}, "docking.rate"),
    ({"docking": {"contact": {"stiffnes": 1.0}}}, "docking.contact.stiffnes"),
    ({"log": {"flush": 5.0}}, "log.flush"),
    ({"wait": "busy"}, "wait"),
    ({"identify_reject": 2.0}, "identify_reject"),
    ({"lateness_ticks": 0}, "lateness_ticks"),
    ({"lateness_ticks": 2.5}, "lateness_ticks"),
    ({"identify_reject": "6"}, "identify_reject"),
    ({"cpus": 1}, "cpus"),
    ({"cpus": []}, "cpus"),
    ({"cpus": [0, 0]}, "cpus"),
    ({"cpus": [0, -1]}, "cpus[1]"),
    ({"emulator": {"cpus": [0.5]}}, "emulator.cpus[0]"),
    ({"emulator": {"faults": {"loss": 1.0}}}, "emulator.faults.loss"),
    ({"emulator": {"poll": -1e-4}}, "emulator.poll"),
    ({"emulator": {"poll": 0.5}}, "emulator.poll"),
    ({"emulator": {"faults": {"events": [{"kind": "meteor", "target": "slide", "at": 1.0}]}}},
     "emulator.faults.events[0].kind"),
    ({"emulator": {"faults": {"events": [{"kind": "drive_silent", "target": "chaser", "at": 1.0}]}}},
     "emulator.faults.events[0].target"),
])
def test_bad_keys_are_named(tmp_path, user, key):
    path = tmp_path / "lab.yaml"
    path.write_text(yaml.safe_dump(user))
    with pytest.raises(ConfigError) as err:
        lab_config(path)
    assert err.value.key == key and str(path) in str(err.value)


def test_affinity_is_set_or_refused_with_a_line():
    """``set_affinity``: the calling thread on the CPUs asked for (the ones it has), the list it
    got back; a CPU the machine does not have is refused with a line, and nothing changes."""
    import os
    import threading

    from rss_pin.hardware.config import set_affinity

    got, lines = {}, []

    def pinned():  # (a thread of its own: the test's affinity stays)
        cpu = max(os.sched_getaffinity(0))
        got["cpus"], got["now"] = set_affinity([cpu], lines.append), sorted(os.sched_getaffinity(0))
        before = os.sched_getaffinity(0)
        got["refused"], got["after"] = set_affinity([4095], lambda *a, **k: lines.append(a[0])), os.sched_getaffinity(0)
        got["kept"] = before
        got["none"] = set_affinity(None)

    t = threading.Thread(target=pinned)
    t.start()
    t.join()
    cpu = max(os.sched_getaffinity(0))
    assert got["cpus"] == got["now"] == [cpu]
    assert got["refused"] is None and got["after"] == got["kept"] and got["none"] is None
    assert len(lines) == 1 and lines[0].startswith("CPUs [4095] refused")
