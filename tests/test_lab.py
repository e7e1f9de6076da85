"""The lab layout: the shipped one, and errors that name the key."""

import numpy as np
import pytest
import yaml

from rss_pin.errors import ConfigError
from rss_pin.simulator.lab import LAB_YAML, load_lab
from rss_pin.zerog.synthetic import ur20_payload


def test_shipped_layout():
    lab = load_lab()
    assert lab.chaser.platform.name == "slide" and lab.target.platform.name == "rotary"
    assert lab.chaser.hardware.mass == pytest.approx(ur20_payload(lab.chaser.platform).mass + 8.0)
    assert lab.target.hardware.mass == pytest.approx(52.0)
    np.testing.assert_allclose(lab.target.normal_S, [1, 0, 0])
    # the rotary faces the slide: its face's normal points along lab -x
    n_L = (lab.target.T_L0 * lab.target.platform.sensor_placement).rotation @ lab.target.normal_S
    np.testing.assert_allclose(n_L, [-1, 0, 0], atol=1e-12)


def test_counts_round_trip():
    side = load_lab().chaser
    q = np.array([1.234567, 2.1, 2.2, 2.3, 2.4, 2.5, 3.4])
    np.testing.assert_allclose(side.joints(side.counts(q)), q, atol=1e-8)


@pytest.mark.parametrize("mutate,key", [
    (lambda d: d["chaser"].update(colour="red"), "chaser.colour"),
    (lambda d: d["target"]["face"].update(normal=[0, 0, 0]), "target.face.normal"),
    (lambda d: d["chaser"]["hardware"][1].update(mass=-8.0), "chaser.hardware[1].mass"),
    (lambda d: d["platforms"]["slide"].update(counts_per_unit=[1.0] * 6), "platforms.slide.counts_per_unit"),
    (lambda d: d["target"].update(platform="slide"), "target.platform"),
    (lambda d: d["chaser"]["hardware"][0].update(shape="cone"), "chaser.hardware[0].shape"),
])
def test_bad_layout_names_the_key(tmp_path, mutate, key):
    doc = yaml.safe_load(LAB_YAML.read_text())
    mutate(doc)
    path = tmp_path / "lab.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError) as err:
        load_lab(path)
    assert err.value.key == key and str(path) in str(err.value)
