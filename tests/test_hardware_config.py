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
    ({"drives": {"slide": {"counts_per_unit": [1e8] * 6}}}, "drives.slide.counts_per_unit"),
    ({"drives": {"slide": {"counts_per_unit": [1e10] * 7}}}, "drives.slide.counts_per_unit"),  # > int32
    ({"drives": {"slide": {"max_velocity": [5.0] * 7}}}, "drives.slide.max_velocity"),  # beyond the URDF
    ({"drives": {"slide": {"max_acceleration": [0.0] * 7}}}, "drives.slide.max_acceleration[0]"),
    ({"docking": {"delay": -1.0}}, "docking.delay"),
    ({"docking": {"rate": 100.0}}, "docking.rate"),
    ({"docking": {"contact": {"stiffnes": 1.0}}}, "docking.contact.stiffnes"),
    ({"log": {"flush": 5.0}}, "log.flush"),
    ({"wait": "busy"}, "wait"),
    ({"emulator": {"faults": {"loss": 1.0}}}, "emulator.faults.loss"),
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
